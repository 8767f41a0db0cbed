#include "handtrack/track/calibration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>

#include "handtrack/dataset/fingerpaint_benchmark.h"
#include "handtrack/dataset/test_data.h"
#include "handtrack/hand/kinematics.h"
#include "handtrack/io/data_path.h"

namespace handtrack {
namespace {

std::shared_ptr<const ReinitModel> ShippedModel() {
  static const auto model = std::make_shared<const ReinitModel>(
      ReinitModel::Load(DataDir() / "models/reinit/default.h5"));
  return model;
}

// A shape: global scale `s` on every axis, index finger 1.1 times longer.
Eigen::VectorXd TestShape(double s) {
  const PoseLayout& layout = PoseLayout::Hand();
  Eigen::VectorXd shape = layout.RestPose();
  shape.segment<3>(PoseLayout::kGlobalScale).setConstant(s);
  shape[layout.JointOffset(FindJoint("index_mcp")) + kDofScale] = 1.1;
  return shape;
}

TEST(BakeShape, TrackingTheBakedHandEqualsTrackingWithTheShape) {
  const HandModel hand = CoarseTestHand();
  const Eigen::VectorXd shape = TestShape(0.8);
  const HandModel baked = BakeShape(hand, shape);
  GeneratorInputs in = TestGeneratorInputs();
  FingerpaintOptions o;
  o.frames = 4;
  const auto poses = FingerpaintSequencePoses(in, hand, o, 2, 0);
  for (const Eigen::VectorXd& pose : poses) {
    Eigen::VectorXd scaled = pose;
    scaled.segment<3>(PoseLayout::kGlobalScale).setConstant(0.8);
    const int index = hand.layout().JointOffset(FindJoint("index_mcp"));
    scaled[index + kDofScale] = 1.1;
    const Eigen::Matrix3Xd a = KeypointPositions(
        ForwardKinematics(hand.skeleton, hand.layout(), scaled));
    const Eigen::Matrix3Xd b = KeypointPositions(
        ForwardKinematics(baked.skeleton, baked.layout(), pose));
    EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-9);
  }
  EXPECT_NEAR(HandSizeRatio(baked) / HandSizeRatio(hand), 0.8 * 1.0, 0.03);
  EXPECT_NEAR(HandSizeRatio(hand, shape), HandSizeRatio(baked), 1e-9);
}

// A digit's radius: each vertex moves off its bones' axes by its weights,
// lengths and the palm kept. Two vertices set by hand: 8 mm off the index
// PIP bone, skinned to it alone and half to it, half to the wrist.
TEST(ScaleDigitRadii, ScalesTheDistanceFromTheBoneAxisOnly) {
  HandModel hand = CoarseTestHand();
  const int pip = FindJoint("index_pip"), dip = FindJoint("index_dip");
  const Eigen::Vector3d a = hand.skeleton.RestPosition(pip);
  const Eigen::Vector3d axis =
      (hand.skeleton.RestPosition(dip) - a).normalized();
  const Eigen::Vector3d perp = axis.unitOrthogonal();
  for (int i : {0, 1}) {
    hand.mesh.rest_vertices.col(i) =
        (a + 0.01 * axis + 0.008 * perp).cast<float>();
    hand.mesh.joints.col(i) << pip, FindJoint("wrist"), 0, 0;
    hand.mesh.weights.col(i) << (i == 0 ? 1.0f : 0.5f), (i == 0 ? 0.0f : 0.5f),
        0, 0;
  }
  std::vector<double> factors(5, 1.0);
  factors[1] = 1.2;  // index
  const HandModel out = ScaleDigitRadii(hand, factors);
  const Eigen::Vector3d want0 = a + 0.01 * axis + 0.0096 * perp;
  const Eigen::Vector3d want1 = a + 0.01 * axis + 0.0088 * perp;
  EXPECT_LT((out.mesh.rest_vertices.col(0).cast<double>() - want0).norm(),
            1e-6);
  EXPECT_LT((out.mesh.rest_vertices.col(1).cast<double>() - want1).norm(),
            1e-6);
  // Vertices skinned to no index bone stay; the skeleton stays.
  int unaffected = 0;
  for (int i = 2; i < hand.mesh.NumVertices(); ++i) {
    bool index = false;
    for (int k = 0; k < kMaxInfluences; ++k) {
      const int j = hand.mesh.joints(k, i);
      index |= hand.mesh.weights(k, i) > 0 &&
               hand.skeleton.joints[j].digit == 1 &&
               hand.skeleton.joints[j].segment < 3;
    }
    if (index) continue;
    EXPECT_EQ(out.mesh.rest_vertices.col(i), hand.mesh.rest_vertices.col(i));
    ++unaffected;
  }
  EXPECT_GT(unaffected, hand.mesh.NumVertices() / 2);
  for (int j = 0; j < hand.skeleton.NumJoints(); ++j) {
    EXPECT_EQ(out.skeleton.RestPosition(j), hand.skeleton.RestPosition(j));
  }
  EXPECT_THROW(ScaleDigitRadii(hand, {1.0, 1.0}), std::exception);
}

// A short rendered sequence of a hand 0.85 times the tracker's size with a
// longer index finger: calibration finds the scale within 3 % and every
// bone within 5 mm.
TEST(CalibrateShape, RecoversAKnownScaleAndBoneLengths) {
  GeneratorInputs in = TestGeneratorInputs(0, true);
  in.model.limits = in.limits;
  const HandModel truth = BakeShape(in.model, TestShape(0.85));
  FingerpaintOptions o;
  o.frames = 24;
  const auto poses = FingerpaintSequencePoses(in, truth, o, 2, 0);
  const auto frames = RenderSequenceFrames(in, truth, poses, 7, 0);
  TrackerOptions to;
  to.render.backend = RenderBackend::kCpu;
  to.fitter.pso.particles = 48;
  to.fitter.pso.generations = 15;
  Tracker tracker(ShippedModel(), in.model, in.camera, to);
  CalibrationOptions co;
  co.global_scale_min = 0.7;
  co.global_scale_max = 1.3;
  co.scale_step = 0.1;
  co.frames = 12;
  co.rounds = 3;
  co.particles = 32;
  co.generations = 25;
  const CalibrationResult r = CalibrateShape(
      &tracker, [&](long i) { return frames[i]; }, long(frames.size()), co);
  const HandModel calibrated = BakeShape(in.model, r.shape);
  const double true_ratio = HandSizeRatio(truth) / HandSizeRatio(in.model);
  const double ratio = HandSizeRatio(calibrated) / HandSizeRatio(in.model);
  std::printf("size ratio %.3f (truth %.3f), %ld frames tracked, energy %.0f",
              ratio, true_ratio, r.frames_tracked, r.energy_start);
  for (double e : r.round_energy) std::printf(" -> %.0f", e);
  std::printf("\nshape scales:");
  for (int i = 0; i < 3; ++i) std::printf(" %.3f", r.shape[i]);
  for (int j = 0; j < in.model.skeleton.NumJoints(); ++j) {
    const int offset = in.model.layout().JointOffset(j);
    if (offset >= 0) std::printf(" %.3f", r.shape[offset]);
  }
  std::printf("\n");
  EXPECT_NEAR(ratio / true_ratio, 1.0, 0.03);
  const std::vector<double> want = DigitBoneLengths(truth);
  const std::vector<double> got = DigitBoneLengths(calibrated);
  double worst = 0;
  for (size_t b = 0; b < want.size(); ++b) {
    worst = std::max(worst, std::abs(want[b] - got[b]));
  }
  std::printf("worst bone length error %.1f mm\n", worst * 1e3);
  EXPECT_LT(worst, 0.005);
  EXPECT_LT(r.round_energy.back(), r.energy_start);
  EXPECT_EQ(tracker.shape(), r.shape);
}

// The given hand with the joint limits the truth is drawn within.
GeneratorInputs StepInputs() {
  GeneratorInputs in = TestGeneratorInputs(0, true);
  in.model.limits = in.limits;
  return in;
}

std::unique_ptr<Tracker> StepTracker(const GeneratorInputs& in) {
  TrackerOptions to;
  to.render.backend = RenderBackend::kCpu;
  to.fitter.pso.particles = 48;
  to.fitter.pso.generations = 15;
  return std::make_unique<Tracker>(ShippedModel(), in.model, in.camera, to);
}

// One calibration step alone: `step` switches it on in options that run
// no shape steps, fit 8 of 12 rendered frames of `truth` and search the
// size about 0.85 within [0.8, max_scale].
CalibrationResult CalibrateOneStep(
    const GeneratorInputs& in, const HandModel& truth, Tracker* tracker,
    double max_scale, const std::function<void(CalibrationOptions*)>& step) {
  FingerpaintOptions o;
  o.frames = 12;
  const auto poses = FingerpaintSequencePoses(in, truth, o, 2, 0);
  const auto frames = RenderSequenceFrames(in, truth, poses, 7, 0);
  CalibrationOptions co;
  co.start_scales = {0.85};
  co.global_scale_min = 0.8;
  co.global_scale_max = max_scale;
  co.scale_step = 0.05;
  co.frames = 8;
  co.rounds = 0;
  step(&co);
  return CalibrateShape(
      tracker, [&](long i) { return frames[i]; }, long(frames.size()), co);
}

// Step 2c alone (no shape steps), from the right overall size: the digit
// search with each digit's own angles refitted lengthens the index finger
// (1.1 in truth) and leaves the other digits near 1.
TEST(CalibrateShape, LocalDigitSearchFindsALongerIndexFinger) {
  const GeneratorInputs in = StepInputs();
  const auto tracker = StepTracker(in);
  const CalibrationResult r = CalibrateOneStep(
      in, BakeShape(in.model, TestShape(0.85)), tracker.get(), 0.9,
      [](CalibrationOptions* co) { co->local_rounds = 1; });
  const PoseLayout& layout = in.model.layout();
  for (const char* joint :
       {"thumb_cmc", "index_mcp", "middle_mcp", "ring_mcp", "little_mcp"}) {
    const double scale =
        r.shape[layout.JointOffset(FindJoint(joint)) + kDofScale];
    std::printf("%s %.3f\n", joint, scale);
    if (std::string(joint) == "index_mcp") {
      EXPECT_GT(scale, 1.05);
    } else {
      EXPECT_NEAR(scale, 1.0, 0.07) << joint;
    }
  }
}

// Step 2d alone (no shape steps): a hand 8 % wider than long (against
// the tracker's) comes back wider; without the step it cannot (the size
// step scales width and length together).
TEST(CalibrateShape, WidthSearchFindsAWiderHand) {
  const GeneratorInputs in = StepInputs();
  Eigen::VectorXd shape = PoseLayout::Hand().RestPose();
  shape.segment<3>(PoseLayout::kGlobalScale) << 0.85 * 1.08, 0.85,
      0.85 * std::sqrt(1.08);
  const auto tracker = StepTracker(in);
  const CalibrationResult r =
      CalibrateOneStep(in, BakeShape(in.model, shape), tracker.get(), 0.95,
                       [](CalibrationOptions* co) { co->width_rounds = 1; });
  const double aspect =
      r.shape[PoseLayout::kGlobalScale] / r.shape[PoseLayout::kGlobalScale + 1];
  std::printf("width %.3f length %.3f (truth %.3f %.3f)\n",
              r.shape[PoseLayout::kGlobalScale],
              r.shape[PoseLayout::kGlobalScale + 1], shape[0], shape[1]);
  EXPECT_GT(aspect, 1.03);
}

// Step 2e alone: digits 12 % thicker than the tracker's come back thicker,
// and the tracker is left tracking that hand.
TEST(CalibrateShape, RadiusSearchFindsThickerDigits) {
  const GeneratorInputs in = StepInputs();
  Eigen::VectorXd shape = PoseLayout::Hand().RestPose();
  shape.segment<3>(PoseLayout::kGlobalScale).setConstant(0.85);
  const HandModel truth =
      BakeShape(ScaleDigitRadii(in.model, std::vector<double>(5, 1.12)), shape);
  const auto tracker = StepTracker(in);
  const CalibrationResult r =
      CalibrateOneStep(in, truth, tracker.get(), 0.95,
                       [](CalibrationOptions* co) { co->radius_rounds = 1; });
  std::printf("radius %.3f (truth 1.12), size %.3f\n", r.digit_radii[0],
              r.shape[PoseLayout::kGlobalScale]);
  EXPECT_GT(r.digit_radii[0], 1.03);
  const HandModel want = ScaleDigitRadii(in.model, r.digit_radii);
  EXPECT_EQ(tracker->hand().mesh.rest_vertices, want.mesh.rest_vertices);
}

TEST(CalibrateShape, RejectsFramesWithoutAHand) {
  GeneratorInputs in = TestGeneratorInputs(0, true);
  TrackerOptions to;
  to.render.backend = RenderBackend::kCpu;
  Tracker tracker(ShippedModel(), in.model, in.camera, to);
  const DepthImage empty(in.camera.width, in.camera.height, 0.0f);
  try {
    CalibrateShape(&tracker, [&](long) { return empty; }, 5, {});
    FAIL() << "no error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("no hand found in any frame"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace handtrack
