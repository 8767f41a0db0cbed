#include "handtrack/hand/mirror.h"

#include <utility>

#include "handtrack/hand/pose_layout.h"
#include "handtrack/util/error.h"

namespace handtrack {

std::string HandSideName(HandSide side) {
  return side == HandSide::kLeft ? "left" : "right";
}

HandSide ParseHandSide(const std::string& name) {
  if (name == "right") return HandSide::kRight;
  if (name == "left") return HandSide::kLeft;
  HT_THROW("hand side must be right or left, got '", name, "'");
}

HandModel MirrorHandModel(const HandModel& hand) {
  HandModel out = hand;
  out.name = hand.name + "_left";
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  m(0, 0) = -1;
  for (Eigen::Isometry3d& f : out.skeleton.model_from_joint_rest) {
    Eigen::Isometry3d g = Eigen::Isometry3d::Identity();
    g.linear() = m * f.linear() * m;
    g.translation() = m * f.translation();
    f = g;
  }
  out.mesh.rest_vertices.row(0) *= -1.0f;
  for (Eigen::Vector3i& t : out.mesh.triangles) std::swap(t[1], t[2]);
  // Abduction and twist turn the other way: their ranges are reflected.
  for (auto& joint : out.limits.ranges) {
    for (int dof : {int(kDofAbduction), int(kDofTwist)}) {
      const DofRange r = joint[dof];
      joint[dof] = {-r.max, -r.min};
    }
  }
  out.skeleton.Validate();
  return out;
}

Eigen::VectorXd MirrorPose(const Eigen::VectorXd& theta) {
  const PoseLayout& layout = PoseLayout::Hand();
  Eigen::VectorXd out = theta;
  out[PoseLayout::kTranslation] = -theta[PoseLayout::kTranslation];
  out[PoseLayout::kRotation + 2] = -theta[PoseLayout::kRotation + 2];
  out[PoseLayout::kRotation + 3] = -theta[PoseLayout::kRotation + 3];
  for (int j = 0; j < int(HandJointDefs().size()); ++j) {
    const int offset = layout.JointOffset(j);
    if (offset < 0) continue;
    out[offset + kDofAbduction] = -theta[offset + kDofAbduction];
    out[offset + kDofTwist] = -theta[offset + kDofTwist];
  }
  return out;
}

CameraIntrinsics MirrorCamera(const CameraIntrinsics& camera) {
  CameraIntrinsics out = camera;
  out.cx = camera.width - 1 - camera.cx;
  return out;
}

}  // namespace handtrack
