#include "handtrack/hand/pose_layout.h"

#include <cmath>

#include "handtrack/util/error.h"

namespace handtrack {

const PoseLayout& PoseLayout::Hand() {
  static const PoseLayout layout(HandJointDefs());
  return layout;
}

PoseLayout::PoseLayout(const std::vector<JointDef>& joints) {
  names_ = {"global_scale_x", "global_scale_y", "global_scale_z",
            "translation_x",  "translation_y",  "translation_z",
            "rotation_w",     "rotation_x",     "rotation_y",
            "rotation_z"};
  joint_offset_.assign(joints.size(), -1);
  static const char* dofs[kNumJointDofs] = {"scale", "flexion", "abduction",
                                            "twist"};
  for (size_t j = 0; j < joints.size(); ++j) {
    if (!joints[j].articulated) continue;
    joint_offset_[j] = static_cast<int>(names_.size());
    for (const char* dof : dofs) names_.push_back(joints[j].name + "_" + dof);
    ++num_articulated_;
  }
}

int PoseLayout::Find(const std::string& name) const {
  for (int i = 0; i < Size(); ++i) {
    if (names_[i] == name) return i;
  }
  HT_THROW("unknown pose parameter '", name, "'");
}

Eigen::VectorXd PoseLayout::RestPose() const {
  Eigen::VectorXd theta = Eigen::VectorXd::Zero(Size());
  theta.segment<3>(kGlobalScale).setOnes();
  theta[kRotation] = 1.0;
  for (int offset : joint_offset_) {
    if (offset >= 0) theta[offset + kDofScale] = 1.0;
  }
  return theta;
}

void PoseLayout::SetRotation(const Eigen::Quaterniond& q,
                             Eigen::VectorXd* theta) {
  (*theta)[kRotation] = q.w();
  (*theta)[kRotation + 1] = q.x();
  (*theta)[kRotation + 2] = q.y();
  (*theta)[kRotation + 3] = q.z();
}

std::string PoseLayout::Validate(const Eigen::VectorXd& theta) const {
  if (theta.size() != Size()) {
    return StrCat("pose has ", theta.size(), " parameters, expected ", Size());
  }
  for (int i = 0; i < Size(); ++i) {
    if (!std::isfinite(theta[i])) {
      return StrCat("pose parameter ", names_[i], " is not finite");
    }
  }
  for (int i = 0; i < 3; ++i) {
    if (!(theta[kGlobalScale + i] > 0)) {
      return StrCat(names_[kGlobalScale + i], " must be positive");
    }
  }
  for (int offset : joint_offset_) {
    if (offset >= 0 && !(theta[offset + kDofScale] > 0)) {
      return StrCat(names_[offset], " must be positive");
    }
  }
  if (theta.segment<4>(kRotation).norm() < 1e-9) {
    return "rotation quaternion is zero";
  }
  return "";
}

}  // namespace handtrack
