#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "handtrack/hand/pose_layout.h"

namespace handtrack {

// Range of one degree of freedom (radians for angles, ratio for scales).
struct DofRange {
  double min = 0.0;
  double max = 0.0;
};

// Per articulated joint, the allowed range of each JointDof. Loaded from
// configs/joint_limits.yaml (degrees there); see io/config_io.h.
struct JointLimits {
  // Indexed by joint; joints without pose parameters have no entry used.
  std::vector<std::array<DofRange, kNumJointDofs>> ranges;

  // Unbounded scales and angles of +-pi, for every joint of the hand.
  static JointLimits Unbounded();
  // Clamps the joint parameters of theta into range (globals untouched).
  void Clamp(const PoseLayout& layout, Eigen::VectorXd* theta) const;
  bool Contains(const PoseLayout& layout, const Eigen::VectorXd& theta,
                double tolerance = 1e-9) const;
  // Throws unless min <= max everywhere and sizes match the skeleton.
  void Validate(const std::string& source) const;
};

}  // namespace handtrack
