#include "handtrack/track/tracker.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <thread>

#include "handtrack/dataset/fingerpaint_benchmark.h"
#include "handtrack/dataset/test_data.h"
#include "handtrack/hand/kinematics.h"
#include "handtrack/hand/mirror.h"
#include "handtrack/io/data_path.h"
#include "handtrack/track/calibration.h"

namespace handtrack {
namespace {

std::shared_ptr<const ReinitModel> ShippedModel() {
  static const auto model = std::make_shared<const ReinitModel>(
      ReinitModel::Load(DataDir() / "models/reinit/default.h5"));
  return model;
}

// Frames of a generated 'combined' sequence (global motion and changing
// fingers) with the camera's noise, and their ground-truth poses.
struct Sequence {
  GeneratorInputs in = TestGeneratorInputs(0, true);
  std::vector<Eigen::VectorXd> poses;
  std::vector<DepthImage> frames;

  // From frame `jump_at` on, the hand is 30 cm to the side and turned
  // palm for back (a forced loss of track).
  explicit Sequence(int count, uint64_t seed = 3003, int jump_at = -1) {
    in.model.limits = in.limits;
    FingerpaintOptions o;
    o.frames = count;
    o.seed = seed;
    poses = FingerpaintSequencePoses(in, in.model, o, 2, 0);
    for (int f = std::max(jump_at, 0); jump_at >= 0 && f < count; ++f) {
      const PoseLayout& layout = in.model.layout();
      poses[f].segment<3>(layout.kTranslation) += Eigen::Vector3d(-0.3, 0, 0);
      layout.SetRotation(Eigen::Quaterniond(Eigen::AngleAxisd(
                             M_PI, Eigen::Vector3d::UnitY())) *
                             layout.Rotation(poses[f]),
                         &poses[f]);
    }
    frames = RenderSequenceFrames(in, in.model, poses, seed, 0);
  }
  Eigen::Matrix3Xd Joints(int f) const {
    return KeypointPositions(
        ForwardKinematics(in.model.skeleton, in.model.layout(), poses[f]));
  }
};

TrackerOptions CpuOptions() {
  TrackerOptions o;
  o.render.backend = RenderBackend::kCpu;
  return o;
}

TEST(Tracker, TracksAGeneratedSequenceFromAutomaticInitialization) {
  const Sequence seq(20);
  Tracker tracker(ShippedModel(), seq.in.model, seq.in.camera, CpuOptions());
  double sum = 0;
  int good = 0, lost = 0;
  for (int f = 0; f < int(seq.frames.size()); ++f) {
    const TrackResult r = tracker.Track(seq.frames[f]);
    ASSERT_TRUE(r.hand_found) << "frame " << f << ": " << r.reason;
    const double e = (r.joints - seq.Joints(f)).colwise().norm().mean();
    std::printf("frame %2d: error %5.1f mm, confidence %.2f%s\n", f, e * 1e3,
                r.confidence, r.lost ? " (lost)" : "");
    sum += e;
    good += e < 0.030;
    lost += r.lost;
    EXPECT_EQ(r.frame, f);
    EXPECT_EQ(r.joints.cols(), 21);
    EXPECT_GT(r.timings.fit_ms, 0.0);
  }
  const double mean = sum / seq.frames.size();
  std::printf("mean joint error %.1f mm, %d/%zu frames under 30 mm, %d lost\n",
              mean * 1e3, good, seq.frames.size(), lost);
  EXPECT_LT(mean, 0.020);
  EXPECT_GE(good, 18);
}

TEST(Tracker, RecoversFromAForcedLossWithinFiveFrames) {
  constexpr int kJump = 6;
  const Sequence seq(kJump + 6, 3003, kJump);
  Tracker tracker(ShippedModel(), seq.in.model, seq.in.camera, CpuOptions());
  int recovered = -1;
  for (int f = 0; f < int(seq.frames.size()); ++f) {
    const TrackResult r = tracker.Track(seq.frames[f]);
    const double e =
        r.hand_found ? (r.joints - seq.Joints(f)).colwise().norm().mean() : 1.0;
    std::printf("frame %2d: error %5.1f mm, confidence %.2f%s\n", f, e * 1e3,
                r.confidence, r.lost ? " (lost)" : "");
    // Automatic initialization may take a frame or two.
    if (f >= 2 && f < kJump) {
      EXPECT_LT(e, 0.030) << "frame " << f;
    }
    if (f >= kJump && recovered < 0 && e < 0.030) recovered = f - kJump;
  }
  std::printf("back under 30 mm %d frames after the jump\n", recovered);
  EXPECT_GE(recovered, 0);
  EXPECT_LT(recovered, 5);
}

// Mean joint errors of a right hand and its left twin (the mirrored model
// at mirrored poses) tracked with side = right and left. The twin's frames
// are rendered by the same camera, or, with mirror_frames, are the right
// hand's frames mirrored left to right (exactly what a camera with a
// centred principal point sees of the mirrored scene; a rendered twin can
// differ from it in single pixels: the mirrored mesh's skinning rounds
// differently, and the rasterizer's edge tie rule is not
// mirror-symmetric).
std::pair<double, double> RightAndLeftErrors(double cx, bool mirror_frames) {
  GeneratorInputs in = TestGeneratorInputs(0, false);
  in.model.limits = in.limits;
  in.camera.cx = cx;
  FingerpaintOptions o;
  o.frames = 12;
  const auto poses = FingerpaintSequencePoses(in, in.model, o, 2, 0);
  const HandModel left = MirrorHandModel(in.model);
  std::vector<Eigen::VectorXd> left_poses;
  for (const auto& p : poses) left_poses.push_back(MirrorPose(p));
  const auto right_frames = RenderSequenceFrames(in, in.model, poses, 5, 0);
  std::vector<DepthImage> left_frames;
  if (mirror_frames) {
    for (const auto& frame : right_frames) {
      left_frames.push_back(MirrorImage(frame));
    }
  } else {
    left_frames = RenderSequenceFrames(in, left, left_poses, 5, 0);
  }
  TrackerOptions to = CpuOptions();
  // Rendered twins differ in single pixels, so their swarms take other
  // paths; over 12 frames one bad start decides the comparison (the
  // simplified mesh's energies, at the default level of detail, gave the
  // right hand a 24 mm first frame here). The full mesh keeps this about
  // mirroring; the centred test runs the defaults.
  if (!mirror_frames) to.fitter.lod_levels = 1;
  Tracker right_tracker(ShippedModel(), in.model, in.camera, to);
  to.side = HandSide::kLeft;
  Tracker left_tracker(ShippedModel(), in.model, in.camera, to);
  EXPECT_EQ(left_tracker.output_hand().name, in.model.name + "_left");
  double right_sum = 0, left_sum = 0;
  for (int f = 0; f < o.frames; ++f) {
    const TrackResult r = right_tracker.Track(right_frames[f]);
    const TrackResult l = left_tracker.Track(left_frames[f]);
    EXPECT_TRUE(r.hand_found && l.hand_found) << "frame " << f;
    if (!r.hand_found || !l.hand_found) return {1, 1};
    const Eigen::Matrix3Xd truth_r = KeypointPositions(
        ForwardKinematics(in.model.skeleton, in.model.layout(), poses[f]));
    const Eigen::Matrix3Xd truth_l = KeypointPositions(
        ForwardKinematics(left.skeleton, left.layout(), left_poses[f]));
    // The left result's pose is a pose of the mirrored model.
    const Eigen::Matrix3Xd from_pose = KeypointPositions(
        ForwardKinematics(left.skeleton, left.layout(), l.pose));
    EXPECT_LT((from_pose - l.joints).cwiseAbs().maxCoeff(), 1e-9);
    right_sum += (r.joints - truth_r).colwise().norm().mean();
    left_sum += (l.joints - truth_l).colwise().norm().mean();
  }
  std::printf("cx %.1f: right %.2f mm, left %.2f mm\n", cx,
              1e3 * right_sum / o.frames, 1e3 * left_sum / o.frames);
  return {right_sum / o.frames, left_sum / o.frames};
}

// With the principal point in the middle, the mirrored frame is the right
// twin's frame exactly, and so is every result.
TEST(Tracker, LeftHandWithCentredCameraTracksExactlyLikeItsRightTwin) {
  const auto [right, left] = RightAndLeftErrors(255.5, true);
  EXPECT_NEAR(left, right, 1e-6);  // a micrometre: float rounding only
  EXPECT_LT(left, 0.020);
}

// Off centre, the mirrored frame is seen through another principal point;
// the swarm then takes other paths, but the errors stay alike (the
// 300-frame benchmark: docs/results.md).
TEST(Tracker, LeftHandWithOffCentreCameraTracksLikeItsRightTwin) {
  const auto [right, left] = RightAndLeftErrors(248.0, false);
  EXPECT_NEAR(left, right, 0.003);
  EXPECT_LT(left, 0.020);
}

// A hand calibrated to 0.7 of the model is held to 0.49 of the RoI's mass
// threshold, and, with track_mass_fraction, once found to that share of
// it.
// A calibrated shape larger than the model grows the RoI box with it (its
// fingertips would fall outside the model-sized box); a smaller one keeps
// the box.
TEST(Tracker, RoiBoxGrowsWithALargerShape) {
  GeneratorInputs in = TestGeneratorInputs(0, true);
  in.model.limits = in.limits;
  Eigen::VectorXd large = in.model.layout().RestPose();
  large.segment<3>(PoseLayout::kGlobalScale).setConstant(1.2);
  const HandModel big = BakeShape(in.model, large);
  FingerpaintOptions o;
  o.frames = 1;
  const auto poses = FingerpaintSequencePoses(in, big, o, 2, 0);
  const auto frames = RenderSequenceFrames(in, big, poses, 3, 0);
  auto box_width = [&](const Eigen::VectorXd* shape) {
    Tracker t(ShippedModel(), in.model, in.camera, CpuOptions());
    if (shape) t.SetShape(*shape);
    const TrackResult r = t.Track(frames[0]);
    EXPECT_TRUE(r.hand_found) << r.reason;
    return r.roi.box.Width() * r.roi.center.z();  // metric, up to f
  };
  const double model_box = box_width(nullptr);
  EXPECT_NEAR(box_width(&large) / model_box, 1.2, 0.03);
  Eigen::VectorXd small = large;
  small.segment<3>(PoseLayout::kGlobalScale).setConstant(0.8);
  EXPECT_NEAR(box_width(&small) / model_box, 1.0, 0.03);
}

TEST(Tracker, RoiThresholdFollowsTheHandsSize) {
  GeneratorInputs in = TestGeneratorInputs(0, true);
  in.model.limits = in.limits;
  Eigen::VectorXd small = in.model.layout().RestPose();
  small.segment<3>(PoseLayout::kGlobalScale).setConstant(0.7);
  const HandModel child = BakeShape(in.model, small);
  EXPECT_NEAR(HandSizeRatio(child) / HandSizeRatio(in.model), 0.7, 1e-6);
  EXPECT_NEAR(HandSizeRatio(in.model, small), HandSizeRatio(child), 1e-9);
  FingerpaintOptions o;
  o.frames = 3;
  const auto poses = FingerpaintSequencePoses(in, child, o, 2, 0);
  const auto frames = RenderSequenceFrames(in, child, poses, 3, 0);
  // The hand's mass at the first frame, detected without a threshold.
  RoiOptions probe;
  probe.min_hand_mass = 0;
  const Roi roi =
      ExtractRoi(frames[0], in.camera, *ShippedModel()->segmenter,
                 ShippedModel()->background_depth(), std::nullopt, probe);
  ASSERT_TRUE(roi.found) << roi.reason;
  TrackerOptions to = CpuOptions();
  to.roi.min_hand_mass = 1.5 * roi.hand_mass;  // above it; 0.49 x is below
  Tracker sized(ShippedModel(), in.model, in.camera, to);
  sized.SetShape(small);
  EXPECT_TRUE(sized.Track(frames[0]).hand_found);
  // The child-sized model itself, unscaled, keeps the threshold.
  Tracker model_sized(ShippedModel(), child, in.camera, to);
  EXPECT_FALSE(model_sized.Track(frames[0]).hand_found);
  to.roi.scale_with_hand = false;
  Tracker fixed(ShippedModel(), in.model, in.camera, to);
  fixed.SetShape(small);
  const TrackResult r = fixed.Track(frames[0]);
  EXPECT_FALSE(r.hand_found);
  EXPECT_NE(r.reason.find("no hand detected"), std::string::npos) << r.reason;
  // Tracked from a known pose, track_mass_fraction of the threshold is
  // enough; whole-frame detection still needs all of it.
  to.roi.track_mass_fraction = 0.5;
  Tracker tracking(ShippedModel(), child, in.camera, to);
  tracking.SetPose(poses[0]);
  EXPECT_FALSE(Tracker(ShippedModel(), child, in.camera, to)
                   .Track(frames[1])
                   .hand_found);
  const TrackResult t = tracking.Track(frames[1]);
  EXPECT_TRUE(t.hand_found) << t.reason;
}

TEST(Tracker, ReportsBadFramesAndKeepsGoing) {
  const Sequence seq(2);
  Tracker tracker(ShippedModel(), seq.in.model, seq.in.camera, CpuOptions());
  const CameraIntrinsics& c = seq.in.camera;
  const float z_bg = seq.in.render.background_depth;

  TrackResult r = tracker.Track(DepthImage(c.width, c.height, z_bg));
  EXPECT_TRUE(r.lost);
  EXPECT_FALSE(r.hand_found);
  EXPECT_FALSE(r.reason.empty());

  r = tracker.Track(
      DepthImage(c.width, c.height, std::numeric_limits<float>::quiet_NaN()));
  EXPECT_TRUE(r.lost);
  EXPECT_FALSE(r.reason.empty());

  r = tracker.Track(DepthImage(320, 240, 1.0f));
  EXPECT_TRUE(r.lost);
  EXPECT_NE(r.reason.find("320x240"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("512x424"), std::string::npos) << r.reason;

  r = tracker.Track(DepthImage());
  EXPECT_TRUE(r.lost);

  // NaNs sprinkled over a real frame are invalid pixels, not a failure.
  DepthImage noisy = seq.frames[0];
  for (int y = 0; y < c.height; y += 7) {
    for (int x = 0; x < c.width; x += 5) {
      noisy(x, y) = std::numeric_limits<float>::quiet_NaN();
    }
  }
  r = tracker.Track(noisy);
  EXPECT_TRUE(r.hand_found) << r.reason;
  EXPECT_EQ(r.frame, 4);
  ASSERT_EQ(r.pose.size(), PoseLayout::Hand().Size());
  EXPECT_TRUE(r.joints.allFinite());
}

TEST(Tracker, SameSeedSameTrack) {
  const Sequence seq(3);
  Tracker a(ShippedModel(), seq.in.model, seq.in.camera, CpuOptions());
  Tracker b(ShippedModel(), seq.in.model, seq.in.camera, CpuOptions());
  for (const DepthImage& frame : seq.frames) {
    const TrackResult ra = a.Track(frame), rb = b.Track(frame);
    EXPECT_EQ(ra.pose, rb.pose);
    EXPECT_EQ(ra.energy, rb.energy);
  }
}

TEST(Tracker, SeveralTrackersOnSeveralThreadsAgreeWithOne) {
  const Sequence seq(2);
  TrackerOptions o = CpuOptions();
  o.render.num_threads = 1;
  o.fitter.pso.particles = 24;
  o.fitter.pso.generations = 6;
  Tracker reference(ShippedModel(), seq.in.model, seq.in.camera, o);
  std::vector<Eigen::VectorXd> expected;
  for (const DepthImage& frame : seq.frames) {
    expected.push_back(reference.Track(frame).pose);
  }
  std::vector<std::vector<Eigen::VectorXd>> got(3);
  std::vector<std::thread> threads;
  for (int t = 0; t < 3; ++t) {
    threads.emplace_back([&, t] {
      Tracker tracker(ShippedModel(), seq.in.model, seq.in.camera, o);
      for (const DepthImage& frame : seq.frames) {
        got[t].push_back(tracker.Track(frame).pose);
      }
    });
  }
  for (auto& t : threads) t.join();
  for (const auto& poses : got) EXPECT_EQ(poses, expected);
}

TEST(Tracker, StartsFromAGivenPose) {
  const Sequence seq(1);
  Tracker tracker(ShippedModel(), seq.in.model, seq.in.camera, CpuOptions());
  tracker.SetPose(seq.poses[0]);
  const TrackResult r = tracker.Track(seq.frames[0]);
  ASSERT_TRUE(r.hand_found) << r.reason;
  EXPECT_FALSE(r.lost) << r.reason;
  EXPECT_LT((r.joints - seq.Joints(0)).colwise().norm().mean(), 0.015);
  Eigen::VectorXd bad = seq.poses[0];
  bad[0] = -1;  // negative scale
  EXPECT_THROW(tracker.SetPose(bad), Error);
}

// Convergence recording: the keypoints of the best pose after every
// generation, ending at the result; off by default.
TEST(Tracker, RecordsTheBestPoseOfEveryGenerationWhenAsked) {
  const Sequence seq(1);
  TrackerOptions options = CpuOptions();
  {
    Tracker plain(ShippedModel(), seq.in.model, seq.in.camera, options);
    plain.SetPose(seq.poses[0]);
    EXPECT_TRUE(plain.Track(seq.frames[0]).generation_joints.empty());
  }
  options.fitter.pso.record_positions = true;
  Tracker tracker(ShippedModel(), seq.in.model, seq.in.camera, options);
  tracker.SetPose(seq.poses[0]);
  const TrackResult r = tracker.Track(seq.frames[0]);
  ASSERT_TRUE(r.hand_found) << r.reason;
  ASSERT_EQ(int(r.generation_joints.size()), options.fitter.pso.generations);
  ASSERT_EQ(r.generation_joints.size(), r.generation_best.size());
  EXPECT_TRUE(r.generation_joints.back().isApprox(r.joints, 1e-12));
  // The best energy only improves.
  for (size_t g = 1; g < r.generation_best.size(); ++g) {
    EXPECT_LE(r.generation_best[g], r.generation_best[g - 1]);
  }
}

}  // namespace
}  // namespace handtrack
