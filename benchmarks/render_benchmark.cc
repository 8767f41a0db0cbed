// Tiles per second of the depth renderers: batches of 100 poses scattered
// around one pose, rendered into S x S RoI tiles and scored with the golden
// energy, as the model fitter does. Uses the shipped default hand
// (models/hands/adult_medium.glb).
//
//   build/bin/render_benchmark [--benchmark_filter=Cpu]
#include <benchmark/benchmark.h>

#include <algorithm>

#include "handtrack/geometry/rotation.h"
#include "handtrack/hand/kinematics.h"
#include "handtrack/hand/mesh_simplify.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/data_path.h"
#include "handtrack/render/cpu/cpu_renderer.h"
#ifdef HANDTRACK_WITH_EGL
#include "handtrack/render/gl/gl_renderer.h"
#endif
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

// With `level_of_detail`, the mesh the model fitter renders for this tile
// (FitterOptions' defaults: kDefaultLodLevels levels, at most
// kDefaultLodMaxErrorPixels of surface error), else the full mesh.
void RunBenchmark(benchmark::State& state, DepthRenderer& renderer,
                  bool energies, bool level_of_detail = false) {
  const Scene scene = MakeScene(static_cast<int>(state.range(0)));
  HandMesh mesh = scene.model.mesh;
  if (level_of_detail) {
    MeshLevels levels = BuildMeshLevels(mesh, kDefaultLodLevels);
    // Metres per tile pixel at the RoI's depth (0.6 m).
    const double pixel =
        scene.view.box.Width() / scene.view.width * 0.6 / scene.view.camera.fx;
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
