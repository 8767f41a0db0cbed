#pragma once

#include <memory>
#include <string>
#include <vector>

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
//
// The kernels are compiled for several instruction sets; `simd` picks one
// (kAuto: the widest this CPU runs). Every path performs the same
// operations in the same order per pixel, so all give bit-identical images
// and energies: a run does not depend on the CPU it ran on. Throws if the
// CPU cannot run the path asked for.
enum class CpuSimd {
  kAuto,
  kBaseline,  // SSE2 on x86-64 (the architecture's minimum), else generic
  kSse4,      // SSE4.1 (blends for the selects)
  kAvx2,      // AVX2: VEX encoding, eight pixels at a time in wider boxes
};
std::string CpuSimdName(CpuSimd simd);  // "auto", "baseline", "sse4", "avx2"
// The paths this CPU runs, narrowest first (kBaseline always).
std::vector<CpuSimd> SupportedCpuSimd();
// The path kAuto resolves to on this CPU, or `simd` itself if supported.
CpuSimd ResolveCpuSimd(CpuSimd simd);

std::unique_ptr<DepthRenderer> CreateCpuRenderer(const RendererOptions& options,
                                                 CpuSimd simd = CpuSimd::kAuto);

}  // namespace handtrack
