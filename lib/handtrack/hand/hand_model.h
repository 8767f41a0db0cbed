#pragma once

#include <string>

#include "handtrack/hand/hand_mesh.h"
#include "handtrack/hand/joint_limits.h"
#include "handtrack/hand/pose_layout.h"
#include "handtrack/hand/skeleton.h"

namespace handtrack {

// A hand ready to pose and render: skeleton, skinned mesh and joint limits.
struct HandModel {
  std::string name;
  Skeleton skeleton;
  HandMesh mesh;
  JointLimits limits = JointLimits::Unbounded();

  const PoseLayout& layout() const { return PoseLayout::Hand(); }
  void Validate(const std::string& source) const {
    skeleton.Validate();
    mesh.Validate(skeleton.NumJoints(), source);
  }
};

}  // namespace handtrack
