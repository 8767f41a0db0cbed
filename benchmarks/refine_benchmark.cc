// The refinement's pieces (docs/fitter.md, "ICP surface terms first"): the
// surface terms' residuals, correspondences and chain-rule Jacobian, and one
// whole refinement (ICP alone, the golden-energy LM alone) from a start
// 1.5 cm and 15 degrees of finger flexion off, on the shipped default hand
// (models/hands/adult_medium.glb) at 60 cm in a 64 x 64 tile, one renderer
// thread.
//
//   build/bin/refine_benchmark [--benchmark_filter=Surface]
#include <benchmark/benchmark.h>
#include <malloc.h>

#include "handtrack/hand/kinematics.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/data_path.h"
#include "handtrack/track/model_fitter.h"
#include "handtrack/track/surface_terms.h"

namespace handtrack {
namespace {

struct Scene {
  HandModel model;
  std::unique_ptr<DepthRenderer> renderer;
  FitInputs inputs;
  Eigen::VectorXd truth, start;

  Scene() {
    model = LoadHandModel(DataDir() / "models/hands/adult_medium.glb");
    model.limits = DefaultJointLimits();
    RendererOptions o;
    o.backend = RenderBackend::kCpu;
    o.num_threads = 1;
    renderer = CreateDepthRenderer(o);
    renderer->SetMesh(model.mesh);
    const PoseLayout& layout = model.layout();
    truth = layout.RestPose();
    PoseLayout::SetRotation(
        Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())),
        &truth);
    truth.segment<3>(PoseLayout::kTranslation) = Eigen::Vector3d(0, 0, 0.6);
    for (int j = 0; j < model.skeleton.NumJoints(); ++j) {
      const int offset = layout.JointOffset(j);
      if (offset >= 0 && model.skeleton.joints[j].digit >= 0) {
        truth[offset + kDofFlexion] = 0.3;
      }
    }
    model.limits.Clamp(layout, &truth);
    start = truth;
    start.segment<3>(PoseLayout::kTranslation) +=
        Eigen::Vector3d(0.01, -0.008, 0.006);
    for (int j = 0; j < model.skeleton.NumJoints(); ++j) {
      const int offset = layout.JointOffset(j);
      if (offset >= 0 && model.skeleton.joints[j].digit >= 0) {
        start[offset + kDofFlexion] -= 0.26;
      }
    }
    model.limits.Clamp(layout, &start);
    const auto frames = ForwardKinematics(model.skeleton, layout, truth);
    const Eigen::Vector3d c =
        0.5 * (frames[FindJoint("wrist")].translation() +
               frames[FindJoint("middle_mcp")].translation());
    const CameraIntrinsics camera;
    const double half = 0.12 * camera.fx / c.z();
    const Eigen::Vector2d uv = camera.Project(c);
    inputs.view = {camera,
                   {uv.x() - half, uv.y() - half, uv.x() + half, uv.y() + half},
                   64,
                   64};
    inputs.roi_centre = c;
    PoseBatch batch;
    batch.Append(SkinningMatrices(model.skeleton, frames));
    std::vector<DepthImage> depths;
    renderer->Render(inputs.view, batch, &depths, nullptr);
    inputs.observed = depths[0];
  }

  SurfaceTerms Terms() const {
    SurfaceTerms terms(model, inputs.observed, inputs.view.OutputCamera(),
                       renderer->options().background_depth,
                       SurfaceTermOptions());
    terms.Correspond(start);
    return terms;
  }
};

// The refinement's coordinates (translation, rotation vector, the angles
// the joint limits leave free): the pose of an x, and *x0 at the start.
std::function<Eigen::VectorXd(const Eigen::VectorXd&)> PoseOf(
    const Scene& s, Eigen::VectorXd* x0) {
  std::vector<int> list;
  const PoseLayout& layout = s.model.layout();
  for (int j = 0; j < s.model.skeleton.NumJoints(); ++j) {
    const int offset = layout.JointOffset(j);
    if (offset < 0) continue;
    for (int dof = kDofFlexion; dof <= kDofTwist; ++dof) {
      const auto& range = s.model.limits.ranges[size_t(j)][size_t(dof)];
      if (range.min < range.max) list.push_back(offset + dof);
    }
  }
  *x0 = Eigen::VectorXd::Zero(6 + long(list.size()));
  x0->head<3>() = s.start.segment<3>(PoseLayout::kTranslation);
  for (size_t k = 0; k < list.size(); ++k)
    (*x0)[6 + long(k)] = s.start[list[k]];
  return [&s, &layout, a = list](const Eigen::VectorXd& x) {
    Eigen::VectorXd theta = s.start;
    theta.segment<3>(layout.kTranslation) = x.head<3>();
    const Eigen::Vector3d w = x.segment<3>(3);
    const double n = w.norm();
    const Eigen::Quaterniond dq =
        n > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(n, w / n))
              : Eigen::Quaterniond::Identity();
    layout.SetRotation((layout.Rotation(s.start).normalized() * dq), &theta);
    for (size_t k = 0; k < a.size(); ++k) theta[a[k]] = x[6 + long(k)];
    return theta;
  };
}

void BM_SurfaceCorrespond(benchmark::State& state) {
  const Scene s;
  SurfaceTerms terms = s.Terms();
  for (auto _ : state) terms.Correspond(s.start);
  state.counters["data_points"] = terms.NumDataPoints();
}
BENCHMARK(BM_SurfaceCorrespond)->Unit(benchmark::kMicrosecond);

void BM_SurfaceResiduals(benchmark::State& state) {
  const Scene s;
  const SurfaceTerms terms = s.Terms();
  for (auto _ : state) benchmark::DoNotOptimize(terms.Residuals(s.start));
  state.counters["residuals"] = terms.NumResiduals();
}
BENCHMARK(BM_SurfaceResiduals)->Unit(benchmark::kMicrosecond);

void BM_DifferentiateSkinning(benchmark::State& state) {
  const Scene s;
  Eigen::VectorXd x;
  const auto pose_of = PoseOf(s, &x);
  for (auto _ : state) {
    benchmark::DoNotOptimize(DifferentiateSkinning(s.model, pose_of, x));
  }
  state.counters["coordinates"] = double(x.size());
}
BENCHMARK(BM_DifferentiateSkinning)->Unit(benchmark::kMicrosecond);

void BM_SurfaceJacobian(benchmark::State& state) {
  const Scene s;
  const SurfaceTerms terms = s.Terms();
  Eigen::VectorXd x;
  const auto pose_of = PoseOf(s, &x);
  const SkinningJacobian skinning = DifferentiateSkinning(s.model, pose_of, x);
  for (auto _ : state) benchmark::DoNotOptimize(terms.Jacobian(skinning));
}
BENCHMARK(BM_SurfaceJacobian)->Unit(benchmark::kMicrosecond);

// One refinement from the start: arg 0 = the golden-energy LM (10 steps),
// 1 = ICP alone (3 x 5 steps, analytic Jacobian), 2 = ICP alone with
// forward differences.
void BM_Refine(benchmark::State& state) {
  const Scene s;
  FitterOptions o;
  o.refine = state.range(0) == 0 ? Refinement::kLm : Refinement::kIcp;
  o.icp_golden = false;
  o.icp_analytic_jacobian = state.range(0) != 2;
  ModelFitter fitter(s.model, nullptr, s.renderer.get(), o);
  const double e0 =
      fitter.Energies({&s.start}, s.inputs.view, s.inputs.observed)[0];
  FitSummary r;
  for (auto _ : state) {
    r = FitSummary();
    r.pose = s.start;
    r.energy = e0;
    fitter.Refine(s.inputs, s.start, e0, &r);
  }
  state.counters["steps"] = r.refine_iterations;
  state.counters["energy"] = r.energy;
  state.counters["start_energy"] = e0;
}
BENCHMARK(BM_Refine)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace handtrack

// The tracker's heap stays large (the reinitializer's trees sit on it), so
// its refinement reuses freed pages; a bare benchmark's heap would shrink
// and fault its pages back in on every allocation of a Jacobian, which
// multiplied their times several-fold here. Keep freed memory, as the
// tracker does in effect.
int main(int argc, char** argv) {
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
