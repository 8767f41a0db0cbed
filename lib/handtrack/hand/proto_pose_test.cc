#include "handtrack/hand/proto_pose.h"

#include <gtest/gtest.h>

#include "handtrack/geometry/rotation.h"
#include "handtrack/hand/hand_shape.h"
#include "handtrack/hand/kinematics.h"
#include "handtrack/hand/pose_prior.h"
#include "handtrack/util/error.h"
#include "handtrack/util/random.h"

namespace handtrack {
namespace {

constexpr double kDeg = M_PI / 180.0;

class ProtoPoseTest : public ::testing::Test {
 protected:
  Skeleton skeleton = BuildSkeleton(DefaultHandShape());
  JointLimits limits = JointLimits::Unbounded();
  const PoseLayout& layout = PoseLayout::Hand();
  double Angle(const Eigen::VectorXd& theta, const std::string& joint,
               int dof) const {
    return theta[layout.JointOffset(FindJoint(joint)) + dof];
  }
};

TEST_F(ProtoPoseTest, CurlBendsADigitsSegmentsTogether) {
  ProtoPose proto;
  proto.name = "test";
  proto.joints[FindJoint("ring_mcp")][0] = {10 * kDeg, 0.0};
  proto.curl[3] = {1.0, 1.0, {20 * kDeg, 30 * kDeg, 40 * kDeg}};
  Rng rng(1);
  Eigen::VectorXd theta = layout.RestPose();
  SampleProtoPose(proto, skeleton, limits, rng, &theta);
  EXPECT_NEAR(Angle(theta, "ring_mcp", kDofFlexion), 30 * kDeg, 1e-12);
  EXPECT_NEAR(Angle(theta, "ring_pip", kDofFlexion), 30 * kDeg, 1e-12);
  EXPECT_NEAR(Angle(theta, "ring_dip", kDofFlexion), 40 * kDeg, 1e-12);
  EXPECT_NEAR(Angle(theta, "index_pip", kDofFlexion), 0.0, 1e-12);
}

TEST_F(ProtoPoseTest, JitterStaysInItsRangeAndIsSeeded) {
  ProtoPose proto;
  proto.name = "test";
  proto.joints[FindJoint("index_pip")][0] = {50 * kDeg, 10 * kDeg};
  Rng a(7), b(7);
  for (int i = 0; i < 200; ++i) {
    Eigen::VectorXd ta = layout.RestPose(), tb = layout.RestPose();
    SampleProtoPose(proto, skeleton, limits, a, &ta);
    SampleProtoPose(proto, skeleton, limits, b, &tb);
    EXPECT_EQ(ta, tb);
    const double f = Angle(ta, "index_pip", kDofFlexion);
    EXPECT_GE(f, 40 * kDeg - 1e-12);
    EXPECT_LE(f, 60 * kDeg + 1e-12);
  }
}

TEST_F(ProtoPoseTest, ClampsToJointLimits) {
  ProtoPose proto;
  proto.name = "test";
  proto.joints[FindJoint("middle_pip")][0] = {200 * kDeg, 0.0};
  limits.ranges[FindJoint("middle_pip")][kDofFlexion] = {0.0, 110 * kDeg};
  Rng rng(2);
  Eigen::VectorXd theta = layout.RestPose();
  SampleProtoPose(proto, skeleton, limits, rng, &theta);
  EXPECT_NEAR(Angle(theta, "middle_pip", kDofFlexion), 110 * kDeg, 1e-12);
}

TEST_F(ProtoPoseTest, PinchPutsThumbTipOnIndexTip) {
  ProtoPose proto;
  proto.name = "pinch";
  proto.pinch = true;
  proto.joints[FindJoint("index_mcp")][0] = {40 * kDeg, 10 * kDeg};
  proto.joints[FindJoint("index_pip")][0] = {45 * kDeg, 10 * kDeg};
  proto.joints[FindJoint("index_dip")][0] = {25 * kDeg, 10 * kDeg};
  proto.joints[FindJoint("thumb_cmc")][0] = {20 * kDeg, 0.0};
  proto.joints[FindJoint("thumb_cmc")][1] = {10 * kDeg, 0.0};
  Rng rng(3);
  Eigen::VectorXd rest = layout.RestPose();
  const double open_gap = ThumbIndexTipDistance(skeleton, rest);
  for (int i = 0; i < 50; ++i) {
    Eigen::VectorXd theta = layout.RestPose();
    SampleProtoPose(proto, skeleton, limits, rng, &theta);
    EXPECT_LT(ThumbIndexTipDistance(skeleton, theta), 0.002);
  }
  EXPECT_GT(open_gap, 0.05);
}

TEST_F(ProtoPoseTest, PosePriorSamplesTheFrustumAndEveryProtoPose) {
  std::vector<ProtoPose> protos(3);
  for (int i = 0; i < 3; ++i) {
    protos[i].name = std::string(1, char('a' + i));
    protos[i].id = i;
  }
  PosePriorOptions options;
  const CameraIntrinsics camera;
  Rng rng(4);
  std::vector<int> counts(3, 0);
  int far_half = 0;
  const int n = 3000;
  for (int i = 0; i < n; ++i) {
    const PoseSample s =
        SamplePosePrior(options, camera, skeleton, limits, protos, rng);
    counts[s.proto_pose]++;
    const Eigen::Vector3d t = PoseLayout::Translation(s.theta);
    ASSERT_GE(t.z(), options.near_depth);
    ASSERT_LE(t.z(), options.far_depth);
    const Eigen::Vector2d uv = camera.Project(t);
    ASSERT_GE(uv.x(), 0.1 * camera.width - 0.5 - 1e-9);
    ASSERT_LE(uv.x(), 0.9 * camera.width - 0.5 + 1e-9);
    ASSERT_NEAR(PoseLayout::Rotation(s.theta).norm(), 1.0, 1e-12);
    far_half += t.z() > 0.5 * (options.near_depth + options.far_depth);
  }
  for (int c : counts) EXPECT_NEAR(c, n / 3, n / 15);
  // Uniform in volume: most of a frustum's volume is far away
  // (P(z > midpoint) = (4.5^3 - 2.375^3) / (4.5^3 - 0.25^3) = 0.85).
  EXPECT_NEAR(double(far_half) / n, 0.85, 0.03);
  // A restricted spread keeps rotations near the base orientation.
  PosePriorOptions frontal = options;
  frontal.rotation_spread_deg = 30.0;
  double widest = 0.0;
  for (int i = 0; i < 300; ++i) {
    const PoseSample s =
        SamplePosePrior(frontal, camera, skeleton, limits, protos, rng);
    widest = std::max(widest, RotationAngle(PoseLayout::Rotation(s.theta),
                                            frontal.base_rotation));
  }
  EXPECT_LE(widest, 30.0 * M_PI / 180.0 + 1e-9);
  EXPECT_GT(widest, 20.0 * M_PI / 180.0);
  // Depths outside the camera's range are never drawn.
  CameraIntrinsics short_range = camera;
  short_range.min_depth = 0.5;
  short_range.max_depth = 1.0;
  for (int i = 0; i < 200; ++i) {
    const double z =
        PoseLayout::Translation(
            SamplePosePrior(options, short_range, skeleton, limits, protos, rng)
                .theta)
            .z();
    ASSERT_GE(z, 0.5);
    ASSERT_LE(z, 1.0);
  }
  options.near_depth = 2.0;
  options.far_depth = 3.0;
  EXPECT_THROW(
      SamplePosePrior(options, short_range, skeleton, limits, protos, rng),
      Error);
  options.far_depth = 0.1;
  EXPECT_THROW(SamplePosePrior(options, camera, skeleton, limits, protos, rng),
               Error);
}

}  // namespace
}  // namespace handtrack
