#include "handtrack/mesh/sphere_mesh_hand.h"

#include <gtest/gtest.h>

#include "handtrack/hand/kinematics.h"

namespace handtrack {
namespace {

double Distance(const Skeleton& s, const std::string& a, const std::string& b) {
  return (s.RestPosition(FindJoint(a)) - s.RestPosition(FindJoint(b))).norm();
}

TEST(SphereMeshHand, SkeletonFollowsTheAnthropometricProportions) {
  SphereMeshHandParams p;
  p.hand_length = 0.2;
  const HandModel hand = BuildSphereMeshHand(p);
  const Skeleton& s = hand.skeleton;
  // Buchholz et al. (1992) fractions of hand length.
  EXPECT_NEAR(Distance(s, "index_mcp", "index_pip"), 0.265 * 0.2, 1e-9);
  EXPECT_NEAR(Distance(s, "middle_dip", "middle_tip"), 0.108 * 0.2, 1e-9);
  EXPECT_NEAR(Distance(s, "thumb_cmc", "thumb_mcp"), 0.251 * 0.2, 1e-9);
  EXPECT_NEAR(Distance(s, "thumb_ip", "thumb_tip"), 0.158 * 0.2, 1e-9);
  // Wrist to middle fingertip: about the hand length.
  EXPECT_NEAR(Distance(s, "wrist", "middle_tip"), 0.2, 0.01);
  // Knuckles across about two thirds of the breadth, thumb on +x.
  EXPECT_NEAR(Distance(s, "index_mcp", "little_mcp"), 0.66 * p.hand_breadth,
              0.005);
  EXPECT_GT(s.RestPosition(FindJoint("thumb_tip")).x(), 0.03);
}

TEST(SphereMeshHand, PartsAreClosedAndSkinnedRigidly) {
  const HandModel hand = BuildSphereMeshHand({});
  EXPECT_EQ(CountNonManifoldEdges(hand.mesh), 0);
  EXPECT_GT(SignedVolume(hand.mesh), 0);
  EXPECT_LT(hand.mesh.NumTriangles(), 20000);
  for (int v = 0; v < hand.mesh.NumVertices(); ++v) {
    ASSERT_EQ(hand.mesh.weights(0, v), 1.0f);
  }
  // Every part label of the hand is present.
  std::vector<int> seen(NumPartLabels(), 0);
  for (uint8_t l : hand.mesh.vertex_labels) ++seen[l];
  for (int l = 1; l < NumPartLabels(); ++l) EXPECT_GT(seen[l], 0) << l;
}

// A flexed joint turns its part about the sphere at the joint, so the
// parts stay joined: the middle phalanx's vertices nearest the PIP keep
// their distance to it.
TEST(SphereMeshHand, FlexedJointStaysJoined) {
  const HandModel hand = BuildSphereMeshHand({});
  const PoseLayout& layout = hand.layout();
  Eigen::VectorXd pose = layout.RestPose();
  const int pip = FindJoint("index_pip");
  pose[layout.JointOffset(pip) + kDofFlexion] = 1.5;
  const auto frames = ForwardKinematics(hand.skeleton, layout, pose);
  const Eigen::Matrix3Xf posed =
      LinearBlendSkin(hand.mesh, SkinningMatrices(hand.skeleton, frames));
  const Eigen::Vector3f centre = frames[pip].translation().cast<float>();
  const Eigen::Vector3f rest_centre =
      hand.skeleton.RestPosition(pip).cast<float>();
  double rest_min = 1e9, posed_min = 1e9;
  for (int v = 0; v < hand.mesh.NumVertices(); ++v) {
    if (hand.mesh.joints(0, v) != pip) continue;
    rest_min = std::min<double>(
        rest_min, (hand.mesh.rest_vertices.col(v) - rest_centre).norm());
    posed_min = std::min<double>(posed_min, (posed.col(v) - centre).norm());
  }
  EXPECT_NEAR(posed_min, rest_min, 1e-5);
  EXPECT_GT(rest_min, 0.006);  // the PIP sphere's radius, sampled
}

TEST(SphereMeshHand, RejectsBadParameters) {
  SphereMeshHandParams p;
  p.hand_length = 0.5;
  EXPECT_NE(p.Validate(), "");
  EXPECT_THROW(BuildSphereMeshHand(p), std::exception);
}

}  // namespace
}  // namespace handtrack
