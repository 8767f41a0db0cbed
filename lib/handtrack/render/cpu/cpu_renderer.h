#pragma once

#include <memory>

#include "handtrack/render/depth_renderer.h"

namespace handtrack {

// The reference backend: a tiled half-space rasterizer with a z-buffer and
// back-face culling, parallel over poses (TBB) with per-thread scratch
// buffers. Always built. Projected vertices snap to a 1/256-pixel grid as in
// hardware rasterizers. Depth is interpolated perspective-correctly (1/z
// linear in screen space); triangles with a vertex at or behind the camera
// plane are dropped, other fragments nearer than camera.min_depth or farther
// than camera.max_depth are discarded. One call at a time per renderer
// (the calls parallelize internally).
std::unique_ptr<DepthRenderer> CreateCpuRenderer(
    const RendererOptions& options);

}  // namespace handtrack
