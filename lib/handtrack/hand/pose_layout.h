#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "handtrack/hand/skeleton.h"

namespace handtrack {

// Degrees of freedom of an articulated joint, in pose-vector order.
enum JointDof {
  kDofScale = 0,
  kDofFlexion = 1,
  kDofAbduction = 2,
  kDofTwist = 3,
  kNumJointDofs = 4
};

// The pose vector theta as data (the paper's parameterization): global scale
// (3), global translation (3, metres, the wrist position in the camera
// frame), global orientation (unit quaternion w, x, y, z: the palm frame in
// the camera frame), then for each articulated joint a relative scale and
// flexion, abduction, twist angles (radians). Code asks the layout for
// offsets; no count is hard-coded elsewhere.
class PoseLayout {
 public:
  // The layout of the hand skeleton (HandJointDefs()).
  static const PoseLayout& Hand();
  explicit PoseLayout(const std::vector<JointDef>& joints);

  int Size() const { return static_cast<int>(names_.size()); }
  static constexpr int kGlobalScale = 0;
  static constexpr int kTranslation = 3;
  static constexpr int kRotation = 6;  // w, x, y, z
  static constexpr int kFirstJointParam = 10;

  // Offset of joint j's first parameter (its scale), or -1 if j has none.
  int JointOffset(int joint) const { return joint_offset_[joint]; }
  int NumArticulatedJoints() const { return num_articulated_; }
  const std::string& Name(int i) const { return names_[i]; }
  const std::vector<std::string>& Names() const { return names_; }
  int Find(const std::string& name) const;  // throws on unknown names

  // The rest pose: unit scales, zero translation and angles, identity
  // rotation.
  Eigen::VectorXd RestPose() const;

  // Accessors on a pose vector.
  static Eigen::Vector3d GlobalScale(const Eigen::VectorXd& theta) {
    return theta.segment<3>(kGlobalScale);
  }
  static Eigen::Vector3d Translation(const Eigen::VectorXd& theta) {
    return theta.segment<3>(kTranslation);
  }
  static Eigen::Quaterniond Rotation(const Eigen::VectorXd& theta) {
    return Eigen::Quaterniond(theta[kRotation], theta[kRotation + 1],
                              theta[kRotation + 2], theta[kRotation + 3]);
  }
  static void SetRotation(const Eigen::Quaterniond& q, Eigen::VectorXd* theta);

  // Empty when theta fits this layout (size, finite, positive scales,
  // non-zero quaternion), else the problem.
  std::string Validate(const Eigen::VectorXd& theta) const;

 private:
  std::vector<std::string> names_;
  std::vector<int> joint_offset_;
  int num_articulated_ = 0;
};

}  // namespace handtrack
