#pragma once

#include <memory>
#include <string>

#include "handtrack/render/depth_renderer.h"

namespace handtrack {

// What a headless EGL probe found. Never throws.
struct EglProbe {
  bool available = false;   // a context with OpenGL 4.5 core could be made
  bool hardware = false;    // the device is a hardware GPU (not llvmpipe /
                            // softpipe / swrast)
  std::string platform;     // "device" or "surfaceless"
  std::string description;  // GL_VENDOR / GL_RENDERER, or why unavailable
};
EglProbe ProbeEgl();

// The OpenGL 4.5 backend over a headless EGL context (EGL device platform
// first, surfaceless as fallback). Skinning runs in the vertex shader, all
// poses of a batch render into one atlas in one draw, and energies are
// reduced on the GPU so only N floats come back. Throws if no context can be
// created.
std::unique_ptr<DepthRenderer> CreateEglRenderer(
    const RendererOptions& options);

namespace internal {
// For tests: an EGL renderer whose atlas side is capped at max_atlas_size
// pixels, to exercise batches split over several draws.
std::unique_ptr<DepthRenderer> CreateEglRendererWithAtlasLimit(
    const RendererOptions& options, int max_atlas_size);
}  // namespace internal

}  // namespace handtrack
