#include "handtrack/hand/kinematics.h"

#include <gtest/gtest.h>

#include "handtrack/geometry/rotation.h"
#include "handtrack/hand/hand_shape.h"
#include "handtrack/util/error.h"

namespace handtrack {
namespace {

using Eigen::Vector3d;

class KinematicsTest : public ::testing::Test {
 protected:
  Skeleton skeleton = BuildSkeleton(DefaultHandShape());
  const PoseLayout& layout = PoseLayout::Hand();
  Eigen::VectorXd theta = layout.RestPose();
  Vector3d Joint(const std::string& name) {
    return ForwardKinematics(skeleton, layout, theta)[FindJoint(name)]
        .translation();
  }
};

TEST_F(KinematicsTest, LayoutHasPaperParameterization) {
  // 10 global parameters, then 4 per articulated joint: wrist + 15 digit.
  EXPECT_EQ(layout.NumArticulatedJoints(), 16);
  EXPECT_EQ(layout.Size(), 10 + 4 * 16);
  EXPECT_EQ(layout.Name(layout.JointOffset(FindJoint("index_pip")) + 1),
            "index_pip_flexion");
  EXPECT_EQ(layout.JointOffset(FindJoint("index_tip")), -1);
  EXPECT_EQ(KeypointJoints().size(), 21u);
}

TEST_F(KinematicsTest, RestPoseGivesRestFrames) {
  const auto frames = ForwardKinematics(skeleton, layout, theta);
  for (int j = 0; j < skeleton.NumJoints(); ++j) {
    EXPECT_LT((frames[j].matrix() - skeleton.model_from_joint_rest[j].matrix())
                  .norm(),
              1e-12)
        << skeleton.joints[j].name;
  }
}

TEST_F(KinematicsTest, PipFlexionRotatesDistalJointsAboutPip) {
  // Hand-computed: the middle finger points along +y with its flexion axis
  // +x, so 90 deg of PIP flexion sends the DIP from pip + (0, l1, 0) to
  // pip + (0, 0, l1) and the tip to pip + (0, 0, l1 + l2).
  const HandShape shape = DefaultHandShape();
  const double l1 = shape.digits[2].lengths[1];
  const double l2 = shape.digits[2].lengths[2];
  const Vector3d pip = Joint("middle_pip");
  theta[layout.JointOffset(FindJoint("middle_pip")) + kDofFlexion] = M_PI / 2;
  EXPECT_LT((Joint("middle_pip") - pip).norm(), 1e-12);
  EXPECT_LT((Joint("middle_dip") - (pip + Vector3d(0, 0, l1))).norm(), 1e-12);
  EXPECT_LT((Joint("middle_tip") - (pip + Vector3d(0, 0, l1 + l2))).norm(),
            1e-12);
}

TEST_F(KinematicsTest, GlobalTransformMovesWristAndScales) {
  const Vector3d t(0.1, -0.05, 0.6);
  const Eigen::Quaterniond q(
      Eigen::AngleAxisd(0.7, Vector3d(1, 2, 3).normalized()));
  const Vector3d rest_mcp = Joint("index_mcp");
  theta.segment<3>(PoseLayout::kTranslation) = t;
  PoseLayout::SetRotation(q, &theta);
  theta.segment<3>(PoseLayout::kGlobalScale) = Vector3d(1.1, 0.9, 1.0);
  EXPECT_LT((Joint("wrist") - t).norm(), 1e-12);
  const Vector3d expected =
      t + q * Vector3d(1.1 * rest_mcp.x(), 0.9 * rest_mcp.y(), rest_mcp.z());
  EXPECT_LT((Joint("index_mcp") - expected).norm(), 1e-12);
}

TEST_F(KinematicsTest, WristFlexionTurnsForearmNotPalm) {
  const Vector3d mcp = Joint("middle_mcp");
  const auto rest = ForwardKinematics(skeleton, layout, theta);
  theta[layout.JointOffset(FindJoint("wrist")) + kDofFlexion] = 0.5;
  const auto posed = ForwardKinematics(skeleton, layout, theta);
  EXPECT_LT((Joint("middle_mcp") - mcp).norm(), 1e-12);
  // Forearm frame turned by -0.5 rad about the wrist's flexion axis (+x).
  const Eigen::Matrix3d expected =
      JointRotation(-0.5, 0, 0) * rest[FindJoint("forearm")].linear();
  EXPECT_LT((posed[FindJoint("forearm")].linear() - expected).norm(), 1e-12);
  // Hand relative to forearm is the wrist rotation.
  const Eigen::Matrix3d rel = posed[FindJoint("forearm")].linear().transpose() *
                              posed[FindJoint("wrist")].linear();
  EXPECT_LT((rel - JointRotation(0.5, 0, 0)).norm(), 1e-12);
}

TEST_F(KinematicsTest, JointScaleScalesChildBones) {
  const Vector3d pip = Joint("ring_pip");
  const Vector3d dip = Joint("ring_dip");
  theta[layout.JointOffset(FindJoint("ring_pip")) + kDofScale] = 1.2;
  EXPECT_LT((Joint("ring_dip") - (pip + 1.2 * (dip - pip))).norm(), 1e-12);
}

HandMesh TwoBoneMesh() {
  // Three vertices: one on the wrist, one on the index proximal bone, one
  // split half and half between them.
  HandMesh mesh;
  mesh.rest_vertices.resize(3, 3);
  mesh.rest_vertices << 0.0f, 0.03f, 0.03f,  //
      0.0f, 0.11f, 0.10f,                    //
      0.0f, 0.0f, 0.01f;
  mesh.triangles = {{0, 1, 2}};
  mesh.joints.setZero(kMaxInfluences, 3);
  mesh.weights.setZero(kMaxInfluences, 3);
  const int wrist = FindJoint("wrist"), mcp = FindJoint("index_mcp");
  mesh.joints(0, 0) = wrist;
  mesh.weights(0, 0) = 1;
  mesh.joints(0, 1) = mcp;
  mesh.weights(0, 1) = 1;
  mesh.joints(0, 2) = wrist;
  mesh.joints(1, 2) = mcp;
  mesh.weights(0, 2) = 0.5f;
  mesh.weights(1, 2) = 0.5f;
  mesh.vertex_labels = {2, 3, 3};
  mesh.ComputeTriangleLabels();
  return mesh;
}

TEST_F(KinematicsTest, BlendSkinningMatchesHandComputedVertices) {
  const HandMesh mesh = TwoBoneMesh();
  mesh.Validate(skeleton.NumJoints(), "test mesh");
  const int mcp = FindJoint("index_mcp");
  theta[layout.JointOffset(mcp) + kDofFlexion] = M_PI / 2;
  theta.segment<3>(PoseLayout::kTranslation) = Vector3d(0, 0, 0.5);
  const auto frames = ForwardKinematics(skeleton, layout, theta);
  const Eigen::Matrix3Xf skinned =
      LinearBlendSkin(mesh, SkinningMatrices(skeleton, frames));
  // Vertex 0 is rigid with the wrist: translated only.
  EXPECT_LT((skinned.col(0) - Eigen::Vector3f(0, 0, 0.5)).norm(), 1e-6);
  // Vertex 1 rotates 90 deg about the MCP's flexion axis. The index MCP
  // frame is the palm frame turned by its splay (abduction) about z.
  const Skeleton& s = skeleton;
  const Eigen::Isometry3d& rest = s.model_from_joint_rest[mcp];
  const Vector3d v1 = mesh.rest_vertices.col(1).cast<double>();
  const Vector3d local = rest.inverse() * v1;
  const Vector3d moved =
      rest * (JointRotation(M_PI / 2, 0, 0) * local) + Vector3d(0, 0, 0.5);
  EXPECT_LT((skinned.col(1).cast<double>() - moved).norm(), 1e-6);
  // Vertex 2 is the average of its two rigidly moved copies.
  const Vector3d v2 = mesh.rest_vertices.col(2).cast<double>();
  const Vector3d by_mcp =
      rest * (JointRotation(M_PI / 2, 0, 0) * (rest.inverse() * v2)) +
      Vector3d(0, 0, 0.5);
  const Vector3d by_wrist = v2 + Vector3d(0, 0, 0.5);
  EXPECT_LT((skinned.col(2).cast<double>() - 0.5 * (by_mcp + by_wrist)).norm(),
            1e-6);
}

TEST_F(KinematicsTest, RejectsMalformedPose) {
  Eigen::VectorXd bad = theta;
  bad[PoseLayout::kRotation] = 0;
  EXPECT_THROW(ForwardKinematics(skeleton, layout, bad.head(5)), Error);
  bad.setZero();
  EXPECT_THROW(ForwardKinematics(skeleton, layout, bad), Error);
}

TEST_F(KinematicsTest, SkinningChainGivesTheSameBits) {
  // Random global poses, joint angles and scales: == on every float.
  const SkinningChain chain(skeleton, layout);
  ASSERT_EQ(chain.NumJoints(), skeleton.NumJoints());
  std::vector<SkinMatrix> out(chain.NumJoints());
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::VectorXd t = layout.RestPose();
    t.segment<3>(PoseLayout::kTranslation) =
        Vector3d(0.01 * trial, -0.2 + 0.007 * trial, 0.4 + 0.01 * trial);
    PoseLayout::SetRotation(
        Eigen::Quaterniond(Eigen::AngleAxisd(
            0.13 * trial, Vector3d(1.0, 0.3 * trial, -0.5).normalized())),
        &t);
    t.segment<3>(PoseLayout::kGlobalScale) =
        Vector3d(0.9 + 0.004 * trial, 1.0, 1.1 - 0.003 * trial);
    for (int j = 0; j < skeleton.NumJoints(); ++j) {
      const int offset = layout.JointOffset(j);
      if (offset < 0) continue;
      t[offset + kDofFlexion] = std::sin(0.7 * trial + j);
      t[offset + kDofAbduction] = 0.2 * std::cos(1.3 * trial + j);
      t[offset + kDofTwist] = 0.1 * std::sin(2.1 * trial - j);
      t[offset + kDofScale] = 1.0 + 0.05 * std::cos(0.5 * trial + j);
    }
    const std::vector<Eigen::Affine3d> frames =
        ForwardKinematics(skeleton, layout, t);
    const std::vector<SkinMatrix> expected = SkinningMatrices(skeleton, frames);
    chain.Matrices(t, out.data());
    for (int j = 0; j < chain.NumJoints(); ++j) {
      ASSERT_TRUE((out[j].array() == expected[j].array()).all())
          << "trial " << trial << " joint " << j;
    }
    // A few joints alone (fingertips, which need most of the chain; the
    // wrist; a joint before the anchor) are the same bits as all of them.
    const std::vector<int> some = {FindJoint("thumb_tip"), AnchorJoint(),
                                   FindJoint("index_tip"), 0};
    Eigen::Affine3d only[4];
    chain.FramesOf(t, some, only);
    for (size_t k = 0; k < some.size(); ++k) {
      ASSERT_TRUE(
          (only[k].matrix().array() == frames[some[k]].matrix().array()).all())
          << "trial " << trial << " joint " << some[k];
    }
  }
  Eigen::VectorXd bad = theta;
  bad.setZero();
  EXPECT_THROW(chain.Matrices(bad, out.data()), Error);
}

}  // namespace
}  // namespace handtrack
