#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "handtrack/hand/hand_mesh.h"
#include "handtrack/hand/hand_model.h"
#include "handtrack/hand/pose_layout.h"
#include "handtrack/hand/skeleton.h"

namespace handtrack {

// Per-joint skinning transform: x_in_camera = M * [x_in_model_rest; 1].
using SkinMatrix = Eigen::Matrix<float, 3, 4>;

// Forward kinematics. Returns camera_from_joint for every joint of
// `skeleton` under pose `theta` (layout PoseLayout::Hand()).
//
// Each articulated joint's local transform is its rest offset from the
// parent, then R = JointRotation(flexion, abduction, twist), then its
// relative scale (uniform, inherited by its children). The global transform
// camera_from_model = T(t) R(q) S(s) places the anchor joint (the wrist):
// its rest frame moves rigidly with the global pose and carries its own
// scale, while its rotation turns the forearm the other way, so the hand
// relative to the forearm is rotated by the wrist angles as anatomy has it.
// Throws if theta does not fit the layout.
std::vector<Eigen::Affine3d> ForwardKinematics(const Skeleton& skeleton,
                                               const PoseLayout& layout,
                                               const Eigen::VectorXd& theta);

// Skinning matrices M_j = camera_from_joint_j * joint_from_model_rest_j.
std::vector<SkinMatrix> SkinningMatrices(
    const Skeleton& skeleton,
    const std::vector<Eigen::Affine3d>& camera_from_joint);

// ForwardKinematics then SkinningMatrices, for many poses of one skeleton:
// the rest-pose transforms they derive per call are derived once here, and
// nothing is allocated per pose. Same operations in the same order, so the
// matrices are bit-identical to SkinningMatrices(ForwardKinematics(...)).
class SkinningChain {
 public:
  SkinningChain(const Skeleton& skeleton, const PoseLayout& layout);

  int NumJoints() const { return int(parents_.size()); }
  // ForwardKinematics' camera_from_joint of theta, into NumJoints()
  // transforms (ForwardKinematics is this on a chain built per call).
  void Frames(const Eigen::VectorXd& theta,
              Eigen::Affine3d* camera_from_joint) const;
  // Frames' transform of joints[k] into out[k], computing only those joints'
  // chains and the anchor's (the same operations, so the same bits as
  // Frames); for solvers that need a few joints many times.
  void FramesOf(const Eigen::VectorXd& theta, const std::vector<int>& joints,
                Eigen::Affine3d* out) const;
  // Writes the NumJoints() skinning matrices of theta to out. Throws if
  // theta does not fit the layout.
  void Matrices(const Eigen::VectorXd& theta, SkinMatrix* out) const;

 private:
  const PoseLayout* layout_;
  // Posed frames of the joints j with needed[j] (all when null) in the model
  // frame, and the correction that re-anchors them in the camera frame.
  Eigen::Affine3d ModelFrames(const Eigen::VectorXd& theta, const bool* needed,
                              Eigen::Affine3d* model_from_joint) const;

  std::vector<int> parents_, offsets_;
  int anchor_ = 0;
  std::vector<Eigen::Affine3d> parent_from_joint_rest_;
  std::vector<Eigen::Affine3d> joint_from_model_rest_;
  Eigen::Affine3d model_from_anchor_rest_, anchor_from_model_rest_;
};

// Linear blend skinning of the whole mesh: v'_i = sum_k w_ik M_{j_ik} v_i.
Eigen::Matrix3Xf LinearBlendSkin(const HandMesh& mesh,
                                 const std::vector<SkinMatrix>& matrices);

// The 21 keypoint positions (KeypointJoints() order) in the camera frame.
Eigen::Matrix3Xd KeypointPositions(
    const std::vector<Eigen::Affine3d>& camera_from_joint);

// Lengths (metres) of the 15 digit bones between consecutive keypoints of
// `hand` in its rest pose, thumb first, proximal to distal (CMC-MCP,
// MCP-IP, IP-tip; MCP-PIP, PIP-DIP, DIP-tip for the fingers).
std::vector<double> DigitBoneLengths(const HandModel& hand);

}  // namespace handtrack
