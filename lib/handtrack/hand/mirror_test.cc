#include "handtrack/hand/mirror.h"

#include <gtest/gtest.h>

#include "handtrack/hand/kinematics.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/data_path.h"
#include "handtrack/util/random.h"

namespace handtrack {
namespace {

Eigen::VectorXd RandomPose(const HandModel& hand, uint64_t seed) {
  const PoseLayout& layout = hand.layout();
  Rng rng(seed);
  Eigen::VectorXd theta = layout.RestPose();
  theta.segment<3>(PoseLayout::kTranslation) << 0.05, -0.02, 0.6;
  layout.SetRotation(
      Eigen::Quaterniond(rng.Normal(), rng.Normal(), rng.Normal(), rng.Normal())
          .normalized(),
      &theta);
  for (int i = PoseLayout::kFirstJointParam; i < layout.Size(); ++i) {
    theta[i] += (i - PoseLayout::kFirstJointParam) % 4 == kDofScale
                    ? rng.Uniform(-0.1, 0.1)
                    : rng.Uniform(-0.4, 0.4);
  }
  return theta;
}

TEST(Mirror, MirroredHandAtMirroredPoseIsTheMirrorImage) {
  const HandModel right =
      LoadHandModel(DataDir() / "models/hands/adult_medium.glb");
  const HandModel left = MirrorHandModel(right);
  EXPECT_EQ(left.name, "adult_medium_left");
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    const Eigen::VectorXd theta = RandomPose(right, seed);
    const auto fr = ForwardKinematics(right.skeleton, right.layout(), theta);
    const auto fl =
        ForwardKinematics(left.skeleton, left.layout(), MirrorPose(theta));
    Eigen::Matrix3Xd want = KeypointPositions(fr);
    want.row(0) *= -1;
    EXPECT_LT((KeypointPositions(fl) - want).cwiseAbs().maxCoeff(), 1e-9);
    // Skinned vertices too.
    Eigen::Matrix3Xf vr =
        LinearBlendSkin(right.mesh, SkinningMatrices(right.skeleton, fr));
    vr.row(0) *= -1;
    const Eigen::Matrix3Xf vl =
        LinearBlendSkin(left.mesh, SkinningMatrices(left.skeleton, fl));
    EXPECT_LT((vl - vr).cwiseAbs().maxCoeff(), 1e-5);
    EXPECT_EQ(right.limits.Contains(right.layout(), theta),
              left.limits.Contains(left.layout(), MirrorPose(theta)));
  }
}

TEST(Mirror, MirroredMeshStillFacesOut) {
  const HandModel right =
      LoadHandModel(DataDir() / "models/hands/adult_medium.glb");
  const HandModel left = MirrorHandModel(right);
  EXPECT_EQ(CountNonManifoldEdges(left.mesh),
            CountNonManifoldEdges(right.mesh));
  EXPECT_NEAR(SignedVolume(left.mesh), SignedVolume(right.mesh), 1e-9);
  EXPECT_GT(SignedVolume(left.mesh), 0);
  // The thumb is now on -x.
  EXPECT_LT(left.skeleton.RestPosition(FindJoint("thumb_tip")).x(), 0);
}

TEST(Mirror, PoseCameraAndImageMirrorsAreTheirOwnInverses) {
  const HandModel right =
      LoadHandModel(DataDir() / "models/hands/adult_medium.glb");
  const Eigen::VectorXd theta = RandomPose(right, 9);
  EXPECT_EQ(MirrorPose(MirrorPose(theta)), theta);
  CameraIntrinsics c;
  c.cx = 250.25;
  EXPECT_EQ(MirrorCamera(MirrorCamera(c)).cx, c.cx);
  EXPECT_EQ(MirrorCamera(c).cx, c.width - 1 - 250.25);
  // A point's projection mirrors: u -> width - 1 - u.
  const Eigen::Vector3d p(0.1, 0.05, 0.7);
  EXPECT_NEAR(
      MirrorCamera(c).Project(Eigen::Vector3d(-p.x(), p.y(), p.z())).x(),
      c.width - 1 - c.Project(p).x(), 1e-9);
  Image<float> image(3, 2);
  for (int i = 0; i < 6; ++i) image.data()[i] = float(i);
  const Image<float> m = MirrorImage(image);
  EXPECT_EQ(m(0, 0), 2.0f);
  EXPECT_EQ(m(2, 1), 3.0f);
  EXPECT_EQ(MirrorImage(m).data()[4], 4.0f);
}

}  // namespace
}  // namespace handtrack
