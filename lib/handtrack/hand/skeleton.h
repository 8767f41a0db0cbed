#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace handtrack {

// Part labels rendered into label images; 0 is background. Digit segments
// follow kDigitNames order, three per digit, proximal to distal.
inline constexpr int kLabelBackground = 0;
inline constexpr int kLabelForearm = 1;
inline constexpr int kLabelPalm = 2;
inline constexpr int kLabelFirstDigitSegment = 3;

// Topology of one joint of the hand skeleton.
struct JointDef {
  std::string name;
  int parent = -1;           // index into the joint list; -1 for the root
  bool articulated = false;  // has pose parameters (scale + 3 Euler angles)
  int digit = -1;            // 0 = thumb .. 4 = little; -1 for forearm / wrist
  int segment = -1;          // 0..2 within the digit; 3 for the tip end point
  int part_label = 0;        // label of the bone from this joint to its child
};

// The fixed joint topology: forearm (root), wrist, then for each digit (thumb,
// index, middle, ring, little) three joints and a tip end point. This table is
// the only place that knows the hand's structure; everything else reads it.
const std::vector<JointDef>& HandJointDefs();
const std::vector<std::string>& DigitNames();
int NumPartLabels();
std::string PartLabelName(int label);
int FindJoint(const std::string& name);  // throws on an unknown name

// The joint the pose's global transform is attached to (the wrist): global
// translation is the wrist position, global rotation the palm orientation.
int AnchorJoint();

// Indices of the 21 keypoints in the usual order: wrist, thumb CMC/MCP/IP/TIP,
// then index, middle, ring and little MCP/PIP/DIP/TIP.
const std::vector<int>& KeypointJoints();

// A skeleton instance: the topology plus each joint's rest frame in the model
// frame. Joint frame axes: x = flexion axis, y = along the bone (twist
// axis), z = abduction axis (palmar). The model frame is the wrist's rest
// frame for procedural hands (origin at the wrist centre, +y toward the
// middle finger, +z out of the palm, +x toward the thumb for a right hand).
struct Skeleton {
  std::vector<JointDef> joints;
  // Rest pose frame of each joint: x_in_model = model_from_joint * x_in_joint.
  std::vector<Eigen::Isometry3d> model_from_joint_rest;

  int NumJoints() const { return static_cast<int>(joints.size()); }
  Eigen::Vector3d RestPosition(int j) const {
    return model_from_joint_rest[j].translation();
  }
  // Throws naming the problem if parents are out of order or frames are not
  // rigid.
  void Validate() const;
};

}  // namespace handtrack
