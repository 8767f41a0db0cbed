#include "handtrack/hand/kinematics.h"

#include "handtrack/geometry/rotation.h"
#include "handtrack/util/error.h"

namespace handtrack {

std::vector<Eigen::Affine3d> ForwardKinematics(const Skeleton& skeleton,
                                               const PoseLayout& layout,
                                               const Eigen::VectorXd& theta) {
  const SkinningChain chain(skeleton, layout);
  std::vector<Eigen::Affine3d> camera_from_joint(chain.NumJoints());
  chain.Frames(theta, camera_from_joint.data());
  return camera_from_joint;
}

std::vector<SkinMatrix> SkinningMatrices(
    const Skeleton& skeleton,
    const std::vector<Eigen::Affine3d>& camera_from_joint) {
  HT_CHECK(camera_from_joint.size() == size_t(skeleton.NumJoints()),
           "SkinningMatrices: joint count mismatch");
  std::vector<SkinMatrix> out(camera_from_joint.size());
  for (size_t j = 0; j < out.size(); ++j) {
    const Eigen::Affine3d m =
        camera_from_joint[j] *
        Eigen::Affine3d(skeleton.model_from_joint_rest[j].inverse());
    out[j] = m.matrix().topRows<3>().cast<float>();
  }
  return out;
}

SkinningChain::SkinningChain(const Skeleton& skeleton, const PoseLayout& layout)
    : layout_(&layout), anchor_(AnchorJoint()) {
  const int n = skeleton.NumJoints();
  const auto& rest = skeleton.model_from_joint_rest;
  for (int j = 0; j < n; ++j) {
    const int parent = skeleton.joints[j].parent;
    parents_.push_back(parent);
    offsets_.push_back(layout.JointOffset(j));
    // As ForwardKinematics and SkinningMatrices derive them.
    parent_from_joint_rest_.push_back(
        parent < 0 ? Eigen::Affine3d(rest[j])
                   : Eigen::Affine3d(rest[parent].inverse() * rest[j]));
    joint_from_model_rest_.push_back(Eigen::Affine3d(rest[j].inverse()));
  }
  model_from_anchor_rest_ = Eigen::Affine3d(rest[anchor_]);
  anchor_from_model_rest_ = Eigen::Affine3d(rest[anchor_].inverse());
}

Eigen::Affine3d SkinningChain::ModelFrames(
    const Eigen::VectorXd& theta, const bool* needed,
    Eigen::Affine3d* model_from_joint) const {
  const std::string problem = layout_->Validate(theta);
  HT_CHECK(problem.empty(), "invalid pose: ", problem);
  const int n = NumJoints();
  Eigen::Matrix3d anchor_rotation = Eigen::Matrix3d::Identity();
  for (int j = 0; j < n; ++j) {
    if (needed != nullptr && !needed[j]) continue;
    const int parent = parents_[j];
    Eigen::Affine3d local = parent_from_joint_rest_[j];
    const int offset = offsets_[j];
    if (offset >= 0) {
      const Eigen::Matrix3d r = JointRotation(theta[offset + kDofFlexion],
                                              theta[offset + kDofAbduction],
                                              theta[offset + kDofTwist]);
      if (j == anchor_) anchor_rotation = r;
      local.linear() = local.linear() * r * theta[offset + kDofScale];
    }
    model_from_joint[j] = parent < 0 ? local : model_from_joint[parent] * local;
  }
  // Re-anchor: undo the anchor's rotation about its rest frame, then apply
  // the global transform.
  Eigen::Affine3d camera_from_model = Eigen::Affine3d::Identity();
  camera_from_model.translate(PoseLayout::Translation(theta));
  camera_from_model.rotate(PoseLayout::Rotation(theta).normalized());
  camera_from_model.scale(PoseLayout::GlobalScale(theta));
  Eigen::Affine3d unrotate_anchor = Eigen::Affine3d::Identity();
  unrotate_anchor.linear() = anchor_rotation.transpose();
  return camera_from_model * model_from_anchor_rest_ * unrotate_anchor *
         anchor_from_model_rest_;
}

void SkinningChain::Frames(const Eigen::VectorXd& theta,
                           Eigen::Affine3d* camera_from_joint) const {
  // Posed frames in the model frame, rooted at the forearm (kept in the
  // output until the re-anchoring below).
  const Eigen::Affine3d correction =
      ModelFrames(theta, nullptr, camera_from_joint);
  for (int j = 0; j < NumJoints(); ++j) {
    camera_from_joint[j] = correction * camera_from_joint[j];
  }
}

void SkinningChain::FramesOf(const Eigen::VectorXd& theta,
                             const std::vector<int>& joints,
                             Eigen::Affine3d* out) const {
  constexpr int kMaxJoints = 64;
  const int n = NumJoints();
  HT_CHECK(n <= kMaxJoints, "SkinningChain: ", n, " joints");
  // The joints asked for, the anchor, and their ancestors.
  bool needed[kMaxJoints] = {};  // on the stack: solvers call this often
  auto need = [&](int j) {
    for (; j >= 0 && !needed[j]; j = parents_[j]) needed[j] = true;
  };
  need(anchor_);
  for (int j : joints) {
    HT_CHECK(j >= 0 && j < n, "SkinningChain: no joint ", j);
    need(j);
  }
  Eigen::Affine3d model_from_joint[kMaxJoints];
  const Eigen::Affine3d correction =
      ModelFrames(theta, needed, model_from_joint);
  for (size_t k = 0; k < joints.size(); ++k) {
    out[k] = correction * model_from_joint[joints[k]];
  }
}

void SkinningChain::Matrices(const Eigen::VectorXd& theta,
                             SkinMatrix* out) const {
  // At most a few dozen joints: on the stack.
  constexpr int kMaxJoints = 64;
  const int n = NumJoints();
  HT_CHECK(n <= kMaxJoints, "SkinningChain: ", n, " joints");
  Eigen::Affine3d camera_from_joint[kMaxJoints];
  Frames(theta, camera_from_joint);
  // As SkinningMatrices.
  for (int j = 0; j < n; ++j) {
    const Eigen::Affine3d m = camera_from_joint[j] * joint_from_model_rest_[j];
    out[j] = m.matrix().topRows<3>().cast<float>();
  }
}

Eigen::Matrix3Xf LinearBlendSkin(const HandMesh& mesh,
                                 const std::vector<SkinMatrix>& matrices) {
  const int m = mesh.NumVertices();
  Eigen::Matrix3Xf out(3, m);
  for (int v = 0; v < m; ++v) {
    SkinMatrix blended = mesh.weights(0, v) * matrices[mesh.joints(0, v)];
    for (int k = 1; k < kMaxInfluences; ++k) {
      const float w = mesh.weights(k, v);
      if (w != 0.0f) blended += w * matrices[mesh.joints(k, v)];
    }
    out.col(v) =
        blended.leftCols<3>() * mesh.rest_vertices.col(v) + blended.col(3);
  }
  return out;
}

Eigen::Matrix3Xd KeypointPositions(
    const std::vector<Eigen::Affine3d>& camera_from_joint) {
  const auto& keypoints = KeypointJoints();
  Eigen::Matrix3Xd out(3, keypoints.size());
  for (size_t k = 0; k < keypoints.size(); ++k) {
    out.col(k) = camera_from_joint[keypoints[k]].translation();
  }
  return out;
}

std::vector<double> DigitBoneLengths(const HandModel& hand) {
  const Eigen::Matrix3Xd k = KeypointPositions(ForwardKinematics(
      hand.skeleton, hand.layout(), hand.layout().RestPose()));
  std::vector<double> out;
  for (int d = 0; d < 5; ++d) {
    for (int b = 0; b < 3; ++b) {
      out.push_back((k.col(2 + 4 * d + b) - k.col(1 + 4 * d + b)).norm());
    }
  }
  return out;
}

}  // namespace handtrack
