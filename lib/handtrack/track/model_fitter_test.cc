#include "handtrack/track/model_fitter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "handtrack/hand/kinematics.h"
#include "handtrack/io/config_io.h"
#include "handtrack/mesh/test_hand.h"
#include "handtrack/util/random.h"

namespace handtrack {
namespace {

constexpr double kDeg = M_PI / 180.0;

HandModel TestModel() {
  HandModel m = CoarseTestHand();
  m.limits = DefaultJointLimits();
  return m;
}

std::unique_ptr<DepthRenderer> CpuRenderer(int threads = 0) {
  RendererOptions o;
  o.backend = RenderBackend::kCpu;
  o.num_threads = threads;
  return CreateDepthRenderer(o);
}

// A pose 60 cm in front of the camera, palm turned partly towards it, with
// bent fingers.
Eigen::VectorXd TruePose(const HandModel& m) {
  const PoseLayout& layout = m.layout();
  Eigen::VectorXd theta = layout.RestPose();
  theta.segment<3>(layout.kTranslation) = Eigen::Vector3d(0.03, -0.02, 0.6);
  const Eigen::Quaterniond q =
      Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()) *
      Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY()) *
      Eigen::AngleAxisd(-0.3, Eigen::Vector3d::UnitZ());
  layout.SetRotation(q, &theta);
  const char* bent[] = {"index_pip", "middle_mcp", "middle_pip",
                        "ring_mcp",  "little_pip", "thumb_mcp"};
  for (const char* j : bent) {
    theta[layout.JointOffset(FindJoint(j)) + kDofFlexion] = 20 * kDeg;
  }
  m.limits.Clamp(layout, &theta);
  return theta;
}

// The RoI view of a 24 cm square around the hand's centre.
RenderView ViewAround(const CameraIntrinsics& camera,
                      const Eigen::Vector3d& centre) {
  const Eigen::Vector2d c = camera.Project(centre);
  const double half = 0.12 * camera.fx / centre.z();
  RenderView view;
  view.camera = camera;
  view.box = {c.x() - half, c.y() - half, c.x() + half, c.y() + half};
  view.width = view.height = 64;
  return view;
}

Eigen::Matrix3Xd Keypoints(const HandModel& m, const Eigen::VectorXd& theta) {
  return KeypointPositions(ForwardKinematics(m.skeleton, m.layout(), theta));
}

double MeanJointError(const HandModel& m, const Eigen::VectorXd& a,
                      const Eigen::VectorXd& b) {
  return (Keypoints(m, a) - Keypoints(m, b)).colwise().norm().mean();
}

struct Scene {
  HandModel model = TestModel();
  CameraIntrinsics camera = ResolveCamera("kinect_v2");
  std::unique_ptr<DepthRenderer> renderer = CpuRenderer();
  Eigen::VectorXd truth;
  FitInputs inputs;

  Scene() {
    truth = TruePose(model);
    const Eigen::Vector3d centre = Keypoints(model, truth).rowwise().mean();
    inputs.view = ViewAround(camera, centre);
    inputs.roi_centre = centre;
    renderer->SetMesh(model.mesh);
    PoseBatch batch;
    batch.num_joints = model.skeleton.NumJoints();
    batch.Append(SkinningMatrices(
        model.skeleton,
        ForwardKinematics(model.skeleton, model.layout(), truth)));
    std::vector<DepthImage> depths;
    renderer->Render(inputs.view, batch, &depths, nullptr);
    inputs.observed = depths[0];
  }
};

TEST(ModelFitter, ScoresTheTruePoseZeroOnItsOwnRender) {
  Scene s;
  ModelFitter fitter(s.model, nullptr, s.renderer.get(), FitterOptions());
  Rng rng(3);
  const Eigen::VectorXd start =
      PerturbPose(s.truth, PerturbationOptions(), s.model.limits, rng);
  const std::vector<double> e =
      fitter.Energies({&s.truth, &start}, s.inputs.view, s.inputs.observed);
  EXPECT_LT(e[0], 1e-3);
  EXPECT_GT(e[1], 10.0);
}

TEST(ModelFitter, RecoversAKnownPoseFromANearbyStart) {
  Scene s;
  const FitterOptions fo;
  ModelFitter fitter(s.model, nullptr, s.renderer.get(), fo);
  // The paper's settings (100 particles x 30 generations) from starts
  // 15-30 mm away (PerturbPose's defaults).
  double sum = 0;
  for (int trial = 0; trial < 3; ++trial) {
    Rng rng(10 + trial);
    const Eigen::VectorXd start =
        PerturbPose(s.truth, PerturbationOptions(), s.model.limits, rng);
    FitInputs in = s.inputs;
    in.previous = &start;
    const FitSummary r = fitter.Fit(in, trial);
    const double before = MeanJointError(s.model, start, s.truth);
    const double after = MeanJointError(s.model, r.pose, s.truth);
    std::printf("trial %d: start %.1f mm -> fit %.1f mm, energy %.1f\n", trial,
                before * 1e3, after * 1e3, r.energy);
    sum += after;
    EXPECT_LT(after, 0.7 * before);
    EXPECT_EQ(r.generation_best.size(), 30u);
    EXPECT_EQ(r.evaluations, 100 * 30);
    EXPECT_LE(r.generation_best.back(), r.generation_best.front());
    EXPECT_TRUE(s.model.limits.Contains(s.model.layout(), r.pose, 1e-9));
    EXPECT_NEAR(s.model.layout().Rotation(r.pose).norm(), 1.0, 1e-9);
  }
  EXPECT_LT(sum / 3, 0.010);
}

TEST(ModelFitter, SameSeedSameFitWhateverTheThreadCount) {
  Scene s;
  auto one = CpuRenderer(1), two = CpuRenderer(2);
  FitterOptions o;
  o.pso.particles = 32;
  o.pso.generations = 9;
  ModelFitter a(s.model, nullptr, one.get(), o),
      b(s.model, nullptr, two.get(), o);
  Rng rng(5);
  const Eigen::VectorXd start =
      PerturbPose(s.truth, PerturbationOptions(), s.model.limits, rng);
  FitInputs in = s.inputs;
  in.previous = &start;
  const FitSummary ra = a.Fit(in, 7), rb = b.Fit(in, 7);
  EXPECT_EQ(ra.pose, rb.pose);
  EXPECT_EQ(ra.generation_best, rb.generation_best);
  EXPECT_NE(a.Fit(in, 8).pose, ra.pose);
}

TEST(ModelFitter, FingerAdjustmentMovesOneDigitJointWithinItsStep) {
  Scene s;
  ModelFitter fitter(s.model, nullptr, s.renderer.get(), FitterOptions());
  Rng rng(1);
  int abductions = 0;
  for (int k = 0; k < 400; ++k) {
    Eigen::VectorXd theta = s.truth;
    fitter.AdjustFinger(&theta, rng);
    const Eigen::VectorXd d = theta - s.truth;
    int changed = 0;
    for (int i = 0; i < d.size(); ++i) {
      if (d[i] == 0) continue;
      ++changed;
      const std::string& name = s.model.layout().Name(i);
      const bool abduction = name.find("abduction") != std::string::npos;
      abductions += abduction;
      EXPECT_TRUE(abduction || name.find("flexion") != std::string::npos)
          << name;
      EXPECT_EQ(name.find("wrist"), std::string::npos) << name;
      EXPECT_LE(std::abs(d[i]), (abduction ? 2.5 : 10.0) * kDeg + 1e-12);
    }
    EXPECT_LE(changed, 1);
  }
  // A quarter of the adjustments are abductions.
  EXPECT_NEAR(abductions / 400.0, 0.25, 0.07);
}

TEST(ModelFitter, SpliceTakesGlobalsOrFingersFromTheDonor) {
  Scene s;
  ModelFitter fitter(s.model, nullptr, s.renderer.get(), FitterOptions());
  const PoseLayout& layout = s.model.layout();
  Eigen::VectorXd donor = s.truth;
  donor.segment<3>(layout.kTranslation) += Eigen::Vector3d(0.1, 0, 0);
  const int wrist = layout.JointOffset(FindJoint("wrist")) + kDofFlexion;
  const int index = layout.JointOffset(FindJoint("index_mcp")) + kDofFlexion;
  donor[wrist] += 0.1;
  donor[index] += 0.2;
  Rng rng(2);
  int globals = 0, fingers = 0;
  for (int k = 0; k < 50; ++k) {
    Eigen::VectorXd theta = s.truth;
    fitter.Splice(donor, &theta, rng);
    const bool g = theta[layout.kTranslation] == donor[layout.kTranslation];
    const bool f = theta[index] == donor[index];
    EXPECT_NE(g, f);
    if (g) {
      EXPECT_EQ(theta[wrist], donor[wrist]);
    }
    globals += g;
    fingers += f;
  }
  EXPECT_GT(globals, 10);
  EXPECT_GT(fingers, 10);
}

TEST(ModelFitter, EveryExtensionCanBeSwitchedOff) {
  Scene s;
  FitterOptions o;
  o.pso.particles = 24;
  o.pso.generations = 12;
  o.adjust_fingers = false;
  o.rerandomize = false;
  o.pso.use_ages = false;
  ModelFitter fitter(s.model, nullptr, s.renderer.get(), o);
  Rng rng(4);
  const Eigen::VectorXd start =
      PerturbPose(s.truth, PerturbationOptions(), s.model.limits, rng);
  FitInputs in = s.inputs;
  in.previous = &start;
  const FitSummary r = fitter.Fit(in, 1);
  EXPECT_EQ(r.evaluations, 24 * 12);
  // The start pose itself is a particle, so the fit is never worse.
  const std::vector<double> e =
      fitter.Energies({&start}, s.inputs.view, s.inputs.observed);
  EXPECT_LE(r.energy, e[0]);
}

// The residuals are the golden energy written as least squares:
// 1/2 |r|^2 = E.
TEST(ModelFitterRefine, ResidualsAreTheGoldenEnergy) {
  Scene s;
  ModelFitter fitter(s.model, nullptr, s.renderer.get(), FitterOptions());
  Rng rng(3);
  const Eigen::VectorXd start =
      PerturbPose(s.truth, PerturbationOptions(), s.model.limits, rng);
  const auto r =
      fitter.Residuals({&s.truth, &start}, s.inputs.view, s.inputs.observed);
  const std::vector<double> e =
      fitter.Energies({&s.truth, &start}, s.inputs.view, s.inputs.observed);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[1].size(), 64 * 64);
  EXPECT_NEAR(0.5 * r[0].squaredNorm(), e[0], 1e-3);
  EXPECT_NEAR(0.5 * r[1].squaredNorm(), e[1], 1e-3 * e[1]);
  const float tau = s.renderer->options().truncation;
  EXPECT_LE(r[1].lpNorm<Eigen::Infinity>(), std::sqrt(2 * tau) + 1e-6);
}

// The residuals by hand: moved 2 mm away along the optical axis, every
// pixel the hand covers in both renders is about 2 mm deeper
// (perspective shrinks the silhouette by only 2 / 600 of its size), so
// its residual is sqrt(2 * 0.002).
TEST(ModelFitterRefine, DepthResidualsFollowTheTranslationByHand) {
  Scene s;
  ModelFitter fitter(s.model, nullptr, s.renderer.get(), FitterOptions());
  Eigen::VectorXd moved = s.truth;
  moved[PoseLayout::kTranslation + 2] += 0.002;
  const auto r = fitter.Residuals({&moved}, s.inputs.view, s.inputs.observed);
  std::vector<double> inside;
  for (Eigen::Index i = 0; i < r[0].size(); ++i) {
    if (s.inputs.observed.pixels()[size_t(i)] < 1.0f && r[0][i] > 0 &&
        r[0][i] < 0.2) {
      inside.push_back(r[0][i]);
    }
  }
  ASSERT_GT(inside.size(), 200u);
  std::sort(inside.begin(), inside.end());
  EXPECT_NEAR(inside[inside.size() / 2], std::sqrt(2 * 0.002), 0.002);
}

// From a start 5 mm and a few degrees off, the refinement lowers the
// energy and moves the joints toward the truth; the swarm's pose is kept
// when it cannot.
TEST(ModelFitterRefine, LowersTheEnergyFromAPerturbedStart) {
  Scene s;
  FitterOptions o;
  ModelFitter fitter(s.model, nullptr, s.renderer.get(), o);
  Eigen::VectorXd start = s.truth;
  const PoseLayout& layout = s.model.layout();
  start.segment<3>(layout.kTranslation) +=
      Eigen::Vector3d(0.004, -0.003, 0.002);
  for (const char* j : {"index_pip", "middle_mcp", "ring_mcp", "thumb_mcp"}) {
    start[layout.JointOffset(FindJoint(j)) + kDofFlexion] += 8 * kDeg;
  }
  s.model.limits.Clamp(layout, &start);
  const double e0 =
      fitter.Energies({&start}, s.inputs.view, s.inputs.observed)[0];
  FitSummary r;
  r.pose = start;
  r.energy = e0;
  fitter.Refine(s.inputs, start, e0, &r);
  std::printf("energy %.1f -> %.1f, joints %.1f -> %.1f mm, %d/%d steps\n", e0,
              r.energy, MeanJointError(s.model, start, s.truth) * 1e3,
              MeanJointError(s.model, r.pose, s.truth) * 1e3,
              r.refine_accepted_steps, r.refine_iterations);
  EXPECT_TRUE(r.refined);
  EXPECT_LT(r.energy, 0.2 * e0);
  EXPECT_LT(MeanJointError(s.model, r.pose, s.truth),
            0.4 * MeanJointError(s.model, start, s.truth));
  EXPECT_GT(r.refine_evaluations, long(r.refine_iterations));
  // At the truth there is nothing to gain: the pose stays.
  FitSummary t;
  t.pose = s.truth;
  t.energy = 0;
  fitter.Refine(s.inputs, s.truth, 0.0, &t);
  EXPECT_FALSE(t.refined);
  EXPECT_EQ(t.pose, s.truth);
}

TEST(SurfaceTerms, HuberAndDistanceByHand) {
  EXPECT_DOUBLE_EQ(HuberResidual(0.004, 0.01), 0.004);
  // Beyond delta: r^2 / 2 = delta (d - delta / 2).
  EXPECT_NEAR(0.5 * std::pow(HuberResidual(0.05, 0.01), 2),
              0.01 * (0.05 - 0.005), 1e-12);
  Image<uint8_t> mask(6, 5, 0);
  mask(1, 1) = 1;
  const Image<float> d = DistanceToMask(mask);
  EXPECT_FLOAT_EQ(d(1, 1), 0);
  EXPECT_FLOAT_EQ(d(4, 1), 3);
  EXPECT_FLOAT_EQ(d(1, 4), 3);
  EXPECT_FLOAT_EQ(d(3, 3), 2 * float(M_SQRT2));
  EXPECT_FLOAT_EQ(d(5, 2), 3 + float(M_SQRT2));
}

// With the correspondences fixed, moving the hand by t moves every data
// residual (below the Huber threshold) by exactly t: the skinned vertices
// translate rigidly. The silhouette term is zero where the model projects
// inside the observed silhouette and grows as it leaves it.
TEST(SurfaceTerms, ResidualsFollowATranslationByHand) {
  Scene s;
  SurfaceTermOptions o;
  o.huber = 1.0;  // quadratic throughout
  SurfaceTerms terms(s.model, s.inputs.observed, s.inputs.view.OutputCamera(),
                     s.renderer->options().background_depth, o);
  ASSERT_EQ(terms.NumDataPoints(), o.data_points);
  terms.Correspond(s.truth);
  ASSERT_GT(terms.NumModelPoints(), 100);
  const Eigen::VectorXd r0 = terms.Residuals(s.truth);
  Eigen::VectorXd moved = s.truth;
  const Eigen::Vector3d t(0.003, -0.002, 0.004);
  moved.segment<3>(PoseLayout::kTranslation) += t;
  const Eigen::VectorXd r1 = terms.Residuals(moved);
  const int n = terms.NumDataPoints();
  for (int i = 0; i < n; ++i) {
    EXPECT_LT((r1.segment<3>(3 * i) - r0.segment<3>(3 * i) - t).norm(), 1e-5);
  }
  // At the truth the nearest surface points are the observed points'
  // own (up to the tile's sampling and grazing silhouette edges).
  double sum = 0;
  for (int i = 0; i < n; ++i) sum += r0.segment<3>(3 * i).norm();
  EXPECT_LT(sum / n, 0.0015);
  EXPECT_LT(r0.tail(terms.NumModelPoints()).mean(), 0.001);
  Eigen::VectorXd far = s.truth;
  far[PoseLayout::kTranslation] += 0.05;
  EXPECT_GT(terms.Residuals(far).tail(terms.NumModelPoints()).mean(),
            10 * r0.tail(terms.NumModelPoints()).mean() + 0.005);
}

// The chain-rule Jacobian against central differences of the residuals,
// at a start off the truth (so both Huber branches and the silhouette's
// slopes occur), over the translation, a rotation increment and the
// joint angles, as the refinement's coordinates.
TEST(SurfaceTerms, JacobianMatchesFiniteDifferences) {
  Scene s;
  const PoseLayout& layout = s.model.layout();
  Eigen::VectorXd start = s.truth;
  start.segment<3>(layout.kTranslation) += Eigen::Vector3d(0.01, -0.006, 0.004);
  for (const char* j : {"index_pip", "middle_mcp", "thumb_mcp"}) {
    start[layout.JointOffset(FindJoint(j)) + kDofFlexion] -= 20 * kDeg;
  }
  SurfaceTermOptions o;
  o.huber = 0.006;
  o.silhouette_weight = 2.0;
  SurfaceTerms terms(s.model, s.inputs.observed, s.inputs.view.OutputCamera(),
                     s.renderer->options().background_depth, o);
  terms.Correspond(start);
  std::vector<int> angles;
  for (int j = 0; j < s.model.skeleton.NumJoints(); ++j) {
    const int offset = layout.JointOffset(j);
    if (offset < 0) continue;
    for (int dof = kDofFlexion; dof <= kDofTwist; ++dof) {
      angles.push_back(offset + dof);
    }
  }
  const Eigen::Quaterniond q0 = layout.Rotation(start).normalized();
  auto pose_of = [&](const Eigen::VectorXd& x) {
    Eigen::VectorXd theta = start;
    theta.segment<3>(layout.kTranslation) = x.head<3>();
    const Eigen::Vector3d w = x.segment<3>(3);
    const Eigen::Quaterniond dq(Eigen::AngleAxisd(w.norm(), w.normalized()));
    layout.SetRotation((q0 * dq).normalized(), &theta);
    for (size_t k = 0; k < angles.size(); ++k) {
      theta[angles[k]] = x[6 + Eigen::Index(k)];
    }
    return theta;
  };
  Eigen::VectorXd x(6 + Eigen::Index(angles.size()));
  x.head<3>() = start.segment<3>(layout.kTranslation);
  x.segment<3>(3) = Eigen::Vector3d(0.02, -0.01, 0.03);
  for (size_t k = 0; k < angles.size(); ++k) {
    x[6 + Eigen::Index(k)] = start[angles[k]];
  }
  const Eigen::MatrixXd analytic =
      terms.Jacobian(DifferentiateSkinning(s.model, pose_of, x));
  ASSERT_EQ(analytic.rows(), terms.NumResiduals());
  ASSERT_EQ(analytic.cols(), x.size());
  // The residuals skin in float: steps of 1e-4 keep its rounding small.
  // The silhouette term is only piecewise smooth (the distance
  // transform's bilinear cells; 0 inside the silhouette), so an entry
  // passes when it matches the forward or the backward difference: a
  // step that crosses a cell's edge spoils only the difference on its
  // side. The data term is smooth away from its Huber threshold: central
  // differences there.
  const double h = 1e-4;
  const Eigen::VectorXd r0 = terms.Residuals(pose_of(x));
  Eigen::MatrixXd forward(analytic.rows(), analytic.cols());
  Eigen::MatrixXd backward = forward;
  for (Eigen::Index k = 0; k < x.size(); ++k) {
    Eigen::VectorXd up = x, down = x;
    up[k] += h;
    down[k] -= h;
    forward.col(k) = (terms.Residuals(pose_of(up)) - r0) / h;
    backward.col(k) = (r0 - terms.Residuals(pose_of(down))) / h;
  }
  const Eigen::MatrixXd central = (forward + backward) / 2;
  const Eigen::MatrixXd error = (analytic - forward)
                                    .cwiseAbs()
                                    .cwiseMin((analytic - backward).cwiseAbs());
  const Eigen::Index data_rows = 3 * terms.NumDataPoints();
  const Eigen::Index model_rows = terms.NumModelPoints();
  const double data_error = (analytic - central).topRows(data_rows).norm() /
                            central.topRows(data_rows).norm();
  const double model_error = error.bottomRows(model_rows).norm() /
                             forward.bottomRows(model_rows).norm();
  std::printf("relative Jacobian error: data %.2g, silhouette %.2g\n",
              data_error, model_error);
  EXPECT_LT(data_error, 1e-3);
  EXPECT_LT(model_error, 1e-2);
  // The silhouette term is not all zero: some vertices are outside.
  EXPECT_GT(forward.bottomRows(model_rows).norm(), 0.1);
  // Another digit's angle does not move the index finger's joints.
  const SkinningJacobian skinning = DifferentiateSkinning(s.model, pose_of, x);
  const int index_tip = FindJoint("index_tip");
  const int thumb_flexion =
      int(std::find(angles.begin(), angles.end(),
                    layout.JointOffset(FindJoint("thumb_mcp")) + kDofFlexion) -
          angles.begin());
  for (const auto& [k, d] : skinning.derivatives[size_t(index_tip)]) {
    EXPECT_NE(k, 6 + thumb_flexion);
  }
  EXPECT_GE(skinning.derivatives[size_t(index_tip)].size(), 6u);
}

// From a start far outside the golden residuals' basin (fingers 25
// degrees off, the hand 1.5 cm away), ICP brings the joints much closer
// than the golden refinement alone.
TEST(ModelFitterRefine, IcpReachesFartherThanTheGoldenRefinement) {
  Scene s;
  const PoseLayout& layout = s.model.layout();
  Eigen::VectorXd start = s.truth;
  start.segment<3>(layout.kTranslation) +=
      Eigen::Vector3d(0.012, -0.008, 0.006);
  for (const char* j :
       {"index_pip", "middle_mcp", "ring_mcp", "little_pip", "thumb_mcp"}) {
    start[layout.JointOffset(FindJoint(j)) + kDofFlexion] -= 25 * kDeg;
  }
  s.model.limits.Clamp(layout, &start);
  std::vector<double> errors;
  for (Refinement refine : {Refinement::kLm, Refinement::kIcp}) {
    FitterOptions o;
    o.refine = refine;
    ModelFitter fitter(s.model, nullptr, s.renderer.get(), o);
    const double e0 =
        fitter.Energies({&start}, s.inputs.view, s.inputs.observed)[0];
    FitSummary r;
    r.pose = start;
    r.energy = e0;
    fitter.Refine(s.inputs, start, e0, &r);
    errors.push_back(MeanJointError(s.model, r.pose, s.truth));
    std::printf(
        "%s: energy %.1f -> %.1f, joints %.1f -> %.1f mm, %d steps "
        "(%d ICP)\n",
        RefinementName(refine).c_str(), e0, r.energy,
        MeanJointError(s.model, start, s.truth) * 1e3, errors.back() * 1e3,
        r.refine_iterations, r.icp_iterations);
    EXPECT_TRUE(r.refined);
    EXPECT_LT(r.energy, e0);
    EXPECT_EQ(r.icp_iterations > 0, refine == Refinement::kIcp);
  }
  EXPECT_LT(errors[1], 0.5 * errors[0]);
  EXPECT_LT(errors[1], 0.005);
}

// The coupling prior pulls each finger's DIP flexion toward
// icp_coupling_ratio times its PIP flexion: from a start whose DIPs are
// 30 degrees off the ratio, the ICP stage alone leaves them closer to it
// with the prior than without.
TEST(ModelFitterRefine, CouplingPriorPullsTheDipTowardItsPip) {
  Scene s;
  const PoseLayout& layout = s.model.layout();
  Eigen::VectorXd start = s.truth;
  auto flexion = [&](const Eigen::VectorXd& pose, const std::string& joint) {
    return pose[layout.JointOffset(FindJoint(joint)) + kDofFlexion];
  };
  const char* fingers[] = {"index", "middle", "ring", "little"};
  for (const char* f : fingers) {
    start[layout.JointOffset(FindJoint(std::string(f) + "_dip")) +
          kDofFlexion] += 30 * kDeg;
  }
  s.model.limits.Clamp(layout, &start);
  std::vector<double> gaps;
  for (double weight : {0.0, 0.3}) {
    FitterOptions o;
    o.refine = Refinement::kIcp;
    o.icp_golden = false;
    o.icp_coupling_weight = weight;
    ModelFitter fitter(s.model, nullptr, s.renderer.get(), o);
    FitSummary r;
    // A start energy every pose beats: the ICP pose comes back as it is.
    fitter.Refine(s.inputs, start, 1e9, &r);
    double gap = 0;
    for (const char* f : fingers) {
      gap += std::abs(flexion(r.pose, std::string(f) + "_dip") -
                      o.icp_coupling_ratio *
                          flexion(r.pose, std::string(f) + "_pip"));
    }
    gaps.push_back(gap / 4);
  }
  std::printf("DIP - ratio x PIP: %.1f deg without the prior, %.1f with\n",
              gaps[0] / kDeg, gaps[1] / kDeg);
  EXPECT_LT(gaps[1], 0.7 * gaps[0]);
  FitterOptions bad;
  bad.icp_coupling_weight = -1;
  EXPECT_FALSE(bad.Validate().empty());
}

// Fits of the scene from the same perturbed start with options `o`, with
// a 1- and a 2-thread renderer.
std::vector<FitSummary> FitsWithOneAndTwoThreads(const FitterOptions& o) {
  std::vector<FitSummary> fits;
  for (int threads : {1, 2}) {
    Scene s;
    s.renderer = CpuRenderer(threads);
    s.renderer->SetMesh(s.model.mesh);
    ModelFitter fitter(s.model, nullptr, s.renderer.get(), o);
    Rng rng(4);
    const Eigen::VectorXd start =
        PerturbPose(s.truth, PerturbationOptions(), s.model.limits, rng);
    FitInputs in = s.inputs;
    in.previous = &start;
    fits.push_back(fitter.Fit(in, 1));
  }
  return fits;
}

// Refinement inside Fit (after the swarm and during it): never worse
// than the swarm, and the same whatever the renderer's threads.
TEST(ModelFitterRefine, FitWithRefinementIsDeterministicAcrossThreads) {
  FitterOptions o;
  o.pso.particles = 16;
  o.pso.generations = 6;
  o.refine = Refinement::kLm;
  o.refine_every = 3;  // and once during the swarm
  const std::vector<FitSummary> fits = FitsWithOneAndTwoThreads(o);
  for (const FitSummary& fit : fits) {
    EXPECT_LE(fit.energy, fit.swarm_energy);
    // The final refinement's steps and those during the swarm.
    EXPECT_GT(fit.refine_iterations, o.lm.max_iterations / 2);
  }
  EXPECT_EQ(fits[0].pose, fits[1].pose);
  EXPECT_EQ(fits[0].energy, fits[1].energy);
  EXPECT_EQ(ParseRefinement("lm"), Refinement::kLm);
  EXPECT_EQ(ParseRefinement(RefinementName(Refinement::kIcp)),
            Refinement::kIcp);
  EXPECT_THROW(ParseRefinement("gauss"), Error);
}

// ICP with several starts (ICP on each, the golden LM on the winner):
// never worse than the swarm, the same whatever the renderer's threads.
TEST(ModelFitterRefine, IcpWithCandidatesIsDeterministicAcrossThreads) {
  FitterOptions o;
  o.pso.particles = 16;
  o.pso.generations = 6;
  o.refine = Refinement::kIcp;
  o.refine_candidates = 3;
  const std::vector<FitSummary> fits = FitsWithOneAndTwoThreads(o);
  for (const FitSummary& fit : fits) {
    EXPECT_LE(fit.energy, fit.swarm_energy);
    // ICP on every start (3 rounds of up to 5 steps), one golden LM.
    EXPECT_GT(fit.icp_iterations, 2 * o.icp_iterations);
    EXPECT_LE(fit.refine_iterations - fit.icp_iterations, o.lm.max_iterations);
  }
  EXPECT_EQ(fits[0].pose, fits[1].pose);
  EXPECT_EQ(fits[0].energy, fits[1].energy);
  EXPECT_EQ(fits[0].icp_iterations, fits[1].icp_iterations);
  Scene s;
  FitterOptions bad = o;
  bad.icp_rounds = 0;
  EXPECT_THROW(ModelFitter(s.model, nullptr, s.renderer.get(), bad), Error);
  bad = o;
  bad.surface.huber = 0;
  EXPECT_THROW(ModelFitter(s.model, nullptr, s.renderer.get(), bad), Error);
}

// A tile without data: no data points, the silhouette term alone (every
// model point outside), and ICP leaves the refinement to the golden LM.
TEST(SurfaceTerms, AnEmptyTileHasNoDataPoints) {
  Scene s;
  DepthImage empty(64, 64, s.renderer->options().background_depth);
  SurfaceTerms terms(s.model, empty, s.inputs.view.OutputCamera(),
                     s.renderer->options().background_depth,
                     SurfaceTermOptions());
  EXPECT_EQ(terms.NumDataPoints(), 0);
  terms.Correspond(s.truth);
  EXPECT_EQ(terms.NumResiduals(), terms.NumModelPoints());
  EXPECT_GT(terms.Residuals(s.truth).minCoeff(), 0);
  FitterOptions o;
  o.refine = Refinement::kIcp;
  ModelFitter fitter(s.model, nullptr, s.renderer.get(), o);
  FitInputs in = s.inputs;
  in.observed = empty;
  FitSummary r;
  r.pose = s.truth;
  r.energy = 1e9;
  fitter.Refine(in, s.truth, 1e9, &r);
  EXPECT_EQ(r.icp_iterations, 0);
  EXPECT_TRUE(std::isfinite(r.energy));
  EXPECT_THROW(
      SurfaceTerms(s.model, DepthImage(32, 64, 1.0f),
                   s.inputs.view.OutputCamera(), 10.0f, SurfaceTermOptions()),
      Error);
}

// Refining the bests of more swarms: the lowest energy wins, so never
// worse than refining the best alone; their cost adds up.
TEST(ModelFitterRefine, MoreCandidatesNeverRaiseTheEnergy) {
  Scene s;
  FitterOptions o;
  o.pso.particles = 24;
  o.pso.generations = 6;
  o.refine = Refinement::kLm;
  o.lm.max_iterations = 3;
  Rng rng(5);
  const Eigen::VectorXd start =
      PerturbPose(s.truth, PerturbationOptions(), s.model.limits, rng);
  FitInputs in = s.inputs;
  in.previous = &start;
  ModelFitter one(s.model, nullptr, s.renderer.get(), o);
  const FitSummary a = one.Fit(in, 1);
  o.refine_candidates = 4;
  ModelFitter four(s.model, nullptr, s.renderer.get(), o);
  const FitSummary b = four.Fit(in, 1);
  EXPECT_LE(b.energy, a.energy);
  EXPECT_GT(b.refine_evaluations, a.refine_evaluations);
  EXPECT_EQ(b.swarm_energy, a.swarm_energy);
  o.refine_candidates = 0;
  EXPECT_THROW(ModelFitter(s.model, nullptr, s.renderer.get(), o), Error);
}

// The RoI view of a square of `half` metres around the centre.
RenderView ViewOfHalfSide(const CameraIntrinsics& camera,
                          const Eigen::Vector3d& centre, double half_m) {
  RenderView view = ViewAround(camera, centre);
  const Eigen::Vector2d c = camera.Project(centre);
  const double half = half_m * camera.fx / centre.z();
  view.box = {c.x() - half, c.y() - half, c.x() + half, c.y() + half};
  return view;
}

TEST(ModelFitterLevelOfDetail, CoarserAsTilePixelsGrowAndOffWhenAsked) {
  Scene s;
  const double z = s.inputs.roi_centre.z();
  ModelFitter fitter(s.model, nullptr, s.renderer.get(), FitterOptions());
  const int n = fitter.NumMeshLevels();
  ASSERT_EQ(n, kDefaultLodLevels);
  for (int l = 1; l < n; ++l) {
    EXPECT_LT(fitter.LevelMesh(l).NumTriangles(),
              fitter.LevelMesh(l - 1).NumTriangles());
  }
  EXPECT_EQ(fitter.LevelMesh(0).triangles, s.model.mesh.triangles);
  // Tile pixels from 0.3 mm to 3 cm: never finer as they grow, the full
  // mesh at the finest, the coarsest at the largest.
  int previous = 0;
  for (double half = 0.01; half <= 1.0; half *= 1.25) {
    const int level = fitter.MeshLevel(
        ViewOfHalfSide(s.camera, s.inputs.roi_centre, half), z);
    EXPECT_GE(level, previous) << half;
    previous = level;
  }
  EXPECT_EQ(
      fitter.MeshLevel(ViewOfHalfSide(s.camera, s.inputs.roi_centre, 0.01), z),
      0);
  EXPECT_EQ(previous, n - 1);
  // A smaller hand (global scale 0.6) in the same tile: never finer.
  Eigen::VectorXd small = s.model.layout().RestPose();
  small.segment<3>(PoseLayout::kGlobalScale).setConstant(0.6);
  ModelFitter small_fitter(s.model, nullptr, s.renderer.get(), FitterOptions(),
                           small);
  EXPECT_GE(small_fitter.MeshLevel(s.inputs.view, z),
            fitter.MeshLevel(s.inputs.view, z));
  // Off: one level, or no error allowed.
  FitterOptions off;
  off.lod_levels = 1;
  ModelFitter full(s.model, nullptr, s.renderer.get(), off);
  EXPECT_EQ(full.NumMeshLevels(), 1);
  EXPECT_EQ(full.MeshLevel(s.inputs.view, z), 0);
  off.lod_levels = 4;
  off.lod_max_error_pixels = 0.0;
  ModelFitter exact(s.model, nullptr, s.renderer.get(), off);
  EXPECT_EQ(exact.MeshLevel(s.inputs.view, z), 0);
  off.lod_levels = 0;
  EXPECT_THROW(ModelFitter(s.model, nullptr, s.renderer.get(), off), Error);
  off.lod_levels = 4;
  off.lod_level_ratio = 1.0;
  EXPECT_THROW(ModelFitter(s.model, nullptr, s.renderer.get(), off), Error);
}

TEST(ModelFitterLevelOfDetail, FitRendersTheChosenLevelAndScoresLikeTheFull) {
  Scene s;
  ModelFitter fitter(s.model, nullptr, s.renderer.get(), FitterOptions());
  const int level = fitter.MeshLevel(s.inputs.view, s.inputs.roi_centre.z());
  // The 24 cm RoI at 64 x 64 (3.75 mm pixels) takes a simplified mesh.
  EXPECT_GT(level, 0);
  // Coarse to fine: half the generations at a coarser level, then the
  // personal bests re-scored (10 more renders, and the overall best's).
  FitterOptions c2f;
  c2f.pso.particles = 10;
  c2f.pso.generations = 4;
  c2f.lod_coarse_share = 0.5;
  c2f.lod_coarse_max_error_pixels = 1.5;
  fitter.set_options(c2f);
  {
    FitInputs in = s.inputs;
    in.previous = &s.truth;
    const FitSummary r = fitter.Fit(in, 1);
    EXPECT_EQ(r.mesh_triangles, fitter.LevelMesh(level).NumTriangles());
    EXPECT_LT(r.coarse_mesh_triangles, r.mesh_triangles);
    EXPECT_EQ(r.evaluations, 10 * 4 + 10 + 1);
    // The reported energy is the final level's.
    EXPECT_NEAR(r.energy,
                fitter.Energies({&r.pose}, s.inputs.view, s.inputs.observed)[0],
                1e-3);
  }
  // A pinned level (calibration's) renders in every generation, with no
  // coarse ones and no re-scoring; past the coarsest, the coarsest.
  for (const int pinned : {0, 1, 99}) {
    FitInputs in = s.inputs;
    in.previous = &s.truth;
    in.mesh_level = pinned;
    const FitSummary r = fitter.Fit(in, 1);
    const int want = std::min(pinned, fitter.NumMeshLevels() - 1);
    EXPECT_EQ(r.mesh_triangles, fitter.LevelMesh(want).NumTriangles());
    EXPECT_EQ(r.coarse_mesh_triangles, r.mesh_triangles);
    EXPECT_EQ(r.evaluations, 10 * 4);
  }
  FitterOptions quick;
  quick.pso.particles = 10;
  quick.pso.generations = 2;
  fitter.set_options(quick);
  FitInputs in = s.inputs;
  in.previous = &s.truth;
  const FitSummary r = fitter.Fit(in, 1);
  EXPECT_EQ(r.mesh_triangles, fitter.LevelMesh(level).NumTriangles());
  // Poses near the truth: the simplified mesh's energies follow the full
  // mesh's (the fitter's choice rests on this; docs/performance.md has the
  // figures for the shipped hand).
  FitterOptions off;
  off.lod_levels = 1;
  auto other = CpuRenderer();
  ModelFitter full(s.model, nullptr, other.get(), off);
  std::vector<Eigen::VectorXd> poses;
  Rng rng(5);
  for (int i = 0; i < 40; ++i) {
    poses.push_back(
        PerturbPose(s.truth, PerturbationOptions(), s.model.limits, rng));
  }
  std::vector<const Eigen::VectorXd*> ptrs;
  for (const auto& p : poses) ptrs.push_back(&p);
  const std::vector<double> lod =
      fitter.Energies(ptrs, s.inputs.view, s.inputs.observed);
  const std::vector<double> exact =
      full.Energies(ptrs, s.inputs.view, s.inputs.observed);
  double difference = 0.0, total = 0.0;
  int agree = 0, pairs = 0;
  for (size_t i = 0; i < poses.size(); ++i) {
    difference += std::abs(lod[i] - exact[i]);
    total += exact[i];
    for (size_t j = 0; j < i; ++j) {
      if (std::abs(exact[i] - exact[j]) < 0.05 * exact[i]) continue;
      ++pairs;
      agree += (lod[i] < lod[j]) == (exact[i] < exact[j]);
    }
  }
  std::printf(
      "level %d (%d triangles): mean |dE| / E %.3f, %d of %d pairs "
      "ordered alike\n",
      level, r.mesh_triangles, difference / total, agree, pairs);
  EXPECT_LT(difference / total, 0.05);
  EXPECT_GE(agree, 0.95 * pairs);
}

TEST(ModelFitter, RejectsMissingStartsAndBadInputs) {
  Scene s;
  ModelFitter fitter(s.model, nullptr, s.renderer.get(), FitterOptions());
  EXPECT_THROW(fitter.Fit(s.inputs, 1), Error);
  FitInputs in = s.inputs;
  in.previous = &s.truth;
  in.observed = DepthImage(32, 32, 10.0f);
  EXPECT_THROW(fitter.Fit(in, 1), Error);
  FitterOptions bad;
  bad.reinit_share = bad.perturb_share = bad.splice_share = 0;
  EXPECT_THROW(ModelFitter(s.model, nullptr, s.renderer.get(), bad), Error);
}

}  // namespace
}  // namespace handtrack
