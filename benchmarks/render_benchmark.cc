// Tiles per second of the depth renderers: batches of 100 poses scattered
// around one pose, rendered into S x S RoI tiles and scored with the golden
// energy, as the model fitter does. Uses the shipped default hand
// (models/hands/adult_medium.glb).
//
//   build/bin/render_benchmark [--benchmark_filter=Cpu]
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>

#include "handtrack/geometry/rotation.h"
#include "handtrack/hand/kinematics.h"
#include "handtrack/hand/mesh_simplify.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/data_path.h"
#include "handtrack/render/cpu/cpu_renderer.h"
#ifdef HANDTRACK_WITH_EGL
#include "handtrack/render/gl/gl_renderer.h"
#endif
#include "handtrack/track/roi.h"
#include "handtrack/util/parallel.h"
#include "handtrack/util/random.h"

namespace handtrack {
namespace {

constexpr int kPosesPerBatch = 100;

struct Scene {
  HandModel model;
  PoseBatch batch;
  RenderView view;
};

Scene MakeScene(int tile_size) {
  Scene scene;
  scene.model = LoadHandModel(DataDir() / "models/hands/adult_medium.glb");
  const PoseLayout& layout = scene.model.layout();
  const CameraIntrinsics camera;
  Rng rng(7);
  Eigen::VectorXd base = layout.RestPose();
  PoseLayout::SetRotation(
      Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())),
      &base);
  base.segment<3>(PoseLayout::kTranslation) = Eigen::Vector3d(0.02, 0.0, 0.6);
  Eigen::AlignedBox2d box;
  for (int p = 0; p < kPosesPerBatch; ++p) {
    Eigen::VectorXd theta = base;
    theta.segment<3>(PoseLayout::kTranslation) += Eigen::Vector3d(
        rng.Normal(0, 0.01), rng.Normal(0, 0.01), rng.Normal(0, 0.01));
    const Eigen::Quaterniond q =
        PoseLayout::Rotation(theta) *
        Eigen::Quaterniond(Eigen::AngleAxisd(
            rng.Normal(0, 0.2),
            Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal())
                .normalized()));
    PoseLayout::SetRotation(q, &theta);
    for (int j = 0; j < scene.model.skeleton.NumJoints(); ++j) {
      const int offset = layout.JointOffset(j);
      if (offset >= 0) theta[offset + kDofFlexion] = rng.Uniform(0.0, 1.0);
    }
    const auto frames = ForwardKinematics(scene.model.skeleton, layout, theta);
    scene.batch.Append(SkinningMatrices(scene.model.skeleton, frames));
    if (p == 0) {
      // RoI: 20 cm square around the wrist-to-middle-knuckle centre.
      const Eigen::Vector3d c =
          0.5 * (frames[FindJoint("wrist")].translation() +
                 frames[FindJoint("middle_mcp")].translation());
      const double half = 0.1 * camera.fx / c.z();
      const Eigen::Vector2d uv = camera.Project(c) + Eigen::Vector2d(0.5, 0.5);
      scene.view = {
          camera,
          {uv.x() - half, uv.y() - half, uv.x() + half, uv.y() + half},
          tile_size,
          tile_size};
    }
  }
  return scene;
}

// With `level_of_detail`, the mesh the model fitter renders for the
// tracker's tiles (FitterOptions' defaults: kDefaultLodLevels levels
// kDefaultLodLevelRatio apart, at most kDefaultLodMaxErrorPixels of surface
// error at the tile pixels of the RoI's default box, RoiOptions'
// box_half_size), else the full mesh. The scene's own box is smaller (20
// cm against 24), so its tiles cover more pixels than the tracker's.
void RunBenchmark(benchmark::State& state, DepthRenderer& renderer,
                  bool energies, bool level_of_detail = false) {
  const Scene scene = MakeScene(static_cast<int>(state.range(0)));
  HandMesh mesh = scene.model.mesh;
  if (level_of_detail) {
    MeshLevels levels =
        BuildMeshLevels(mesh, kDefaultLodLevels, kDefaultLodLevelRatio);
    // Metres per tile pixel of the tracker's RoI box: its metric side over
    // the tile's pixels (at any depth).
    const double pixel =
        2.0 * RoiOptions().box_half_size / double(scene.view.width);
    mesh = levels.meshes[ChooseMeshLevel(levels, pixel, 1.0,
                                         kDefaultLodMaxErrorPixels)];
  }
  renderer.SetMesh(mesh);
  std::vector<DepthImage> depths;
  renderer.Render(scene.view, scene.batch, &depths, nullptr);
  const DepthImage observed = depths[0];
  std::vector<float> e;
  for (auto _ : state) {
    if (energies) {
      renderer.Energies(scene.view, scene.batch, observed, &e);
      benchmark::DoNotOptimize(e.data());
    } else {
      renderer.Render(scene.view, scene.batch, &depths, nullptr);
      benchmark::DoNotOptimize(depths.data());
    }
  }
  state.SetItemsProcessed(state.iterations() * kPosesPerBatch);
  state.counters["triangles"] = mesh.NumTriangles();
  if (renderer.Name() == "cpu") {
    state.counters["threads"] = NumThreads(renderer.options().num_threads);
  }
}

void BM_CpuEnergies(benchmark::State& state) {
  RendererOptions options;
  options.num_threads = static_cast<int>(state.range(1));
  auto renderer = CreateCpuRenderer(options);
  RunBenchmark(state, *renderer, true);
}
BENCHMARK(BM_CpuEnergies)
    ->ArgsProduct({{64, 128}, {1, 0}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// As the model fitter scores tiles: the level of detail it picks.
void BM_CpuEnergiesLod(benchmark::State& state) {
  RendererOptions options;
  options.num_threads = static_cast<int>(state.range(1));
  auto renderer = CreateCpuRenderer(options);
  RunBenchmark(state, *renderer, true, true);
}
BENCHMARK(BM_CpuEnergiesLod)
    ->ArgsProduct({{64, 128}, {1, 0}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// One thread per instruction-set path (0 baseline, 1 sse4, 2 avx2;
// CpuSimd), each on the full mesh: what the SIMD paths give.
void BM_CpuEnergiesSimd(benchmark::State& state) {
  const CpuSimd simd =
      static_cast<CpuSimd>(int(CpuSimd::kBaseline) + int(state.range(1)));
  const std::vector<CpuSimd> paths = SupportedCpuSimd();
  if (std::find(paths.begin(), paths.end(), simd) == paths.end()) {
    state.SkipWithError(("no " + CpuSimdName(simd) + " on this CPU").c_str());
    return;
  }
  RendererOptions options;
  options.num_threads = 1;
  auto renderer = CreateCpuRenderer(options, simd);
  state.SetLabel(CpuSimdName(simd));
  RunBenchmark(state, *renderer, true);
}
BENCHMARK(BM_CpuEnergiesSimd)
    ->ArgsProduct({{64}, {0, 1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_CpuRender(benchmark::State& state) {
  RendererOptions options;
  options.num_threads = static_cast<int>(state.range(1));
  auto renderer = CreateCpuRenderer(options);
  RunBenchmark(state, *renderer, false);
}
BENCHMARK(BM_CpuRender)
    ->ArgsProduct({{64, 128}, {0}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The yardstick of issue 17: a plain scalar tile rasterizer, as one would
// first write it, so that speed can be stated as a ratio on any machine.
// Per pose: linear blend skinning of every vertex, pinhole projection, then
// per front-facing triangle its clipped bounding box scanned pixel by pixel
// with edge functions, 1/z interpolated and z-tested; then the golden
// energy. No SIMD, no snapping, no tie rule (so its images differ from the
// renderers' in single edge pixels); only for timing.
class PlainRasterizer {
 public:
  explicit PlainRasterizer(const HandMesh& mesh) : mesh_(mesh) {}

  float Energy(const RenderView& view, const SkinMatrix* matrices,
               const DepthImage& observed, float z_bg, float tau) {
    const CameraIntrinsics c = view.OutputCamera();
    const int w = view.width, h = view.height, m = mesh_.NumVertices();
    u_.resize(m);
    v_.resize(m);
    iz_.resize(m);
    for (int i = 0; i < m; ++i) {
      Eigen::Vector3f p = Eigen::Vector3f::Zero();
      for (int k = 0; k < kMaxInfluences; ++k) {
        const float wk = mesh_.weights(k, i);
        if (wk == 0.0f) continue;
        p += wk * (matrices[mesh_.joints(k, i)] *
                   mesh_.rest_vertices.col(i).homogeneous());
      }
      iz_[i] = p.z() > 1e-6f ? 1.0f / p.z() : 0.0f;
      u_[i] = float(c.fx) * p.x() * iz_[i] + float(c.cx);
      v_[i] = float(c.fy) * p.y() * iz_[i] + float(c.cy);
    }
    depth_.assign(size_t(w) * h, 0.0f);  // 1/z, 0 = empty
    for (const Eigen::Vector3i& t : mesh_.triangles) {
      const int a = t[0], b = t[1], d = t[2];
      if (iz_[a] == 0.0f || iz_[b] == 0.0f || iz_[d] == 0.0f) continue;
      const float area =
          (u_[b] - u_[a]) * (v_[d] - v_[a]) - (v_[b] - v_[a]) * (u_[d] - u_[a]);
      if (!(area < 0.0f)) continue;  // back-facing (y down) or degenerate
      const int x0 =
          std::max(0, int(std::ceil(std::min({u_[a], u_[b], u_[d]}))));
      const int x1 =
          std::min(w - 1, int(std::floor(std::max({u_[a], u_[b], u_[d]}))));
      const int y0 =
          std::max(0, int(std::ceil(std::min({v_[a], v_[b], v_[d]}))));
      const int y1 =
          std::min(h - 1, int(std::floor(std::max({v_[a], v_[b], v_[d]}))));
      // Barycentric edge functions l_k(x, y) = a_k x + b_k y + c_k, stepped
      // along each row.
      const float inv = 1.0f / area;
      const float a0 = -(v_[d] - v_[b]) * inv, b0 = (u_[d] - u_[b]) * inv;
      const float c0 = -(a0 * u_[b] + b0 * v_[b]);
      const float a1 = -(v_[a] - v_[d]) * inv, b1 = (u_[a] - u_[d]) * inv;
      const float c1 = -(a1 * u_[d] + b1 * v_[d]);
      for (int y = y0; y <= y1; ++y) {
        const float py = float(y), px0 = float(x0);  // pixel centres
        float l0 = a0 * px0 + b0 * py + c0, l1 = a1 * px0 + b1 * py + c1;
        float* row = &depth_[size_t(y) * w];
        for (int x = x0; x <= x1; ++x, l0 += a0, l1 += a1) {
          const float l2 = 1.0f - l0 - l1;
          if (l0 < 0.0f || l1 < 0.0f || l2 < 0.0f) continue;
          const float iz = l0 * iz_[a] + l1 * iz_[b] + l2 * iz_[d];
          if (iz > row[x]) row[x] = iz;
        }
      }
    }
    double e = 0.0;
    for (size_t i = 0; i < depth_.size(); ++i) {
      const float r = depth_[i] > 0.0f ? 1.0f / depth_[i] : z_bg;
      e += std::min(std::abs(observed.data()[i] - r), tau);
    }
    return float(e);
  }

 private:
  const HandMesh& mesh_;
  std::vector<float> u_, v_, iz_, depth_;
};

// Golden-energy tiles of the plain rasterizer, one per thread's copy, over
// the same scene as BM_CpuEnergies.
void BM_PlainRasterizerEnergies(benchmark::State& state) {
  const Scene scene = MakeScene(static_cast<int>(state.range(0)));
  const int threads = NumThreads(static_cast<int>(state.range(1)));
  RendererOptions options;
  auto reference = CreateCpuRenderer(options);
  reference->SetMesh(scene.model.mesh);
  std::vector<DepthImage> depths;
  reference->Render(scene.view, scene.batch, &depths, nullptr);
  const DepthImage observed = depths[0];
  std::vector<PlainRasterizer> rasterizers(threads,
                                           PlainRasterizer(scene.model.mesh));
  std::vector<float> e(kPosesPerBatch);
  for (auto _ : state) {
    ParallelFor(0, kPosesPerBatch, threads, [&](long p, int t) {
      e[p] =
          rasterizers[t].Energy(scene.view, scene.batch.Pose(int(p)), observed,
                                options.background_depth, options.truncation);
    });
    benchmark::DoNotOptimize(e.data());
  }
  state.SetItemsProcessed(state.iterations() * kPosesPerBatch);
  state.counters["triangles"] = scene.model.mesh.NumTriangles();
  state.counters["threads"] = threads;
  // It renders the same scene: its energies against the renderer's, as the
  // mean relative difference (edge pixels only).
  std::vector<float> exact;
  reference->Energies(scene.view, scene.batch, observed, &exact);
  double difference = 0.0, total = 0.0;
  for (int p = 0; p < kPosesPerBatch; ++p) {
    difference += std::abs(e[p] - exact[p]);
    total += exact[p];
  }
  state.counters["energy_rel_diff"] = difference / total;
}
BENCHMARK(BM_PlainRasterizerEnergies)
    ->ArgsProduct({{64}, {1, 0}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

#ifdef HANDTRACK_WITH_EGL
// The EGL backend on whatever device EGL offers (llvmpipe here).
void RunEglBenchmark(benchmark::State& state, bool energies) {
  const EglProbe probe = ProbeEgl();
  if (!probe.available) {
    state.SkipWithError(("EGL unavailable: " + probe.description).c_str());
    return;
  }
  auto renderer = CreateEglRenderer({});
  state.SetLabel(probe.description);
  RunBenchmark(state, *renderer, energies);
}

void BM_EglEnergies(benchmark::State& state) { RunEglBenchmark(state, true); }
BENCHMARK(BM_EglEnergies)
    ->Arg(64)
    ->Arg(128)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_EglRender(benchmark::State& state) { RunEglBenchmark(state, false); }
BENCHMARK(BM_EglRender)
    ->Arg(64)
    ->Arg(128)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
#endif  // HANDTRACK_WITH_EGL

}  // namespace
}  // namespace handtrack

BENCHMARK_MAIN();
