#include "handtrack/render/depth_renderer.h"

#include <cmath>

#include "handtrack/render/cpu/cpu_renderer.h"
#ifdef HANDTRACK_WITH_EGL
#include "handtrack/render/gl/gl_renderer.h"
#endif
#include "handtrack/util/error.h"
#include "handtrack/util/logging.h"
#include "handtrack/util/parallel.h"

namespace handtrack {

std::string RenderView::Validate() const {
  const std::string problem = camera.Validate();
  if (!problem.empty()) return "camera: " + problem;
  if (!box.IsValid()) return "render box must have positive size";
  if (width <= 0 || height <= 0) {
    return StrCat("render size must be positive, got ", width, "x", height);
  }
  return "";
}

void PoseBatch::Append(const std::vector<SkinMatrix>& pose_matrices) {
  if (num_poses == 0 && num_joints == 0) {
    num_joints = static_cast<int>(pose_matrices.size());
  }
  HT_CHECK(static_cast<int>(pose_matrices.size()) == num_joints,
           "PoseBatch: pose has ", pose_matrices.size(), " joints, batch has ",
           num_joints);
  matrices.insert(matrices.end(), pose_matrices.begin(), pose_matrices.end());
  ++num_poses;
}

void DepthRenderer::EnergiesOf(const RenderView& view, int num_poses,
                               int num_joints, const PoseMatrices& matrices,
                               const DepthImage& observed,
                               std::vector<float>* energies) {
  HT_CHECK(num_poses >= 0 && num_joints > 0, "EnergiesOf: ", num_poses,
           " poses of ", num_joints, " joints");
  PoseBatch& batch = batch_;
  batch.num_poses = num_poses;
  batch.num_joints = num_joints;
  batch.matrices.resize(size_t(num_poses) * size_t(num_joints));
  ParallelFor(
      0, num_poses, options_.num_threads,
      [&](long p, int) {
        matrices(int(p), batch.matrices.data() + size_t(p) * num_joints);
      },
      8);
  Energies(view, batch, observed, energies);
}

RenderBackend ParseRenderBackend(const std::string& name) {
  if (name == "auto") return RenderBackend::kAuto;
  if (name == "cpu") return RenderBackend::kCpu;
  if (name == "egl") return RenderBackend::kEgl;
  HT_THROW("unknown render backend '", name, "' (expected auto, cpu or egl)");
}

std::string RenderBackendName(RenderBackend backend) {
  switch (backend) {
    case RenderBackend::kAuto:
      return "auto";
    case RenderBackend::kCpu:
      return "cpu";
    case RenderBackend::kEgl:
      return "egl";
  }
  HT_THROW("invalid RenderBackend value ", static_cast<int>(backend));
}

std::string RendererOptions::Validate() const {
  if (!(background_depth > 0) || !std::isfinite(background_depth)) {
    return "background_depth must be positive and finite";
  }
  if (!(truncation > 0)) return "truncation must be positive";
  if (num_threads < 0) return "num_threads must be >= 0";
  return "";
}

std::vector<std::string> AvailableRenderBackends() {
#ifdef HANDTRACK_WITH_EGL
  return {"cpu", "egl"};
#else
  return {"cpu"};
#endif
}

std::unique_ptr<DepthRenderer> CreateDepthRenderer(
    const RendererOptions& options) {
  const std::string problem = options.Validate();
  HT_CHECK(problem.empty(), "renderer options: ", problem);
  switch (options.backend) {
    case RenderBackend::kCpu:
      return CreateCpuRenderer(options);
    case RenderBackend::kEgl:
#ifdef HANDTRACK_WITH_EGL
      return CreateEglRenderer(options);
#else
      HT_THROW(
          "render backend 'egl' requested, but this build has no EGL backend "
          "(configure with -DHANDTRACK_WITH_EGL=ON)");
#endif
    case RenderBackend::kAuto:
      break;
  }
#ifdef HANDTRACK_WITH_EGL
  // auto: the GL path only pays off on a real GPU.
  const EglProbe probe = ProbeEgl();
  if (probe.available && probe.hardware) {
    Log(LogLevel::kDebug, "render backend auto: egl on " + probe.description);
    return CreateEglRenderer(options);
  }
#endif
  return CreateCpuRenderer(options);
}

}  // namespace handtrack
