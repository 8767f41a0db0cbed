#include "handtrack/hand/proto_pose.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "handtrack/hand/kinematics.h"
#include "handtrack/util/error.h"
#include "handtrack/util/random.h"

namespace handtrack {
namespace {

constexpr int kAngleDofs[3] = {kDofFlexion, kDofAbduction, kDofTwist};

// The thumb tip minus the index tip in the model frame (the pose's global
// transform set to identity), from a chain of `skeleton`.
Eigen::Vector3d TipGap(const SkinningChain& chain,
                       const Eigen::VectorXd& theta) {
  Eigen::VectorXd local = theta;
  local.segment<3>(PoseLayout::kGlobalScale).setOnes();
  local.segment<3>(PoseLayout::kTranslation).setZero();
  PoseLayout::SetRotation(Eigen::Quaterniond::Identity(), &local);
  static const std::vector<int> tips = {FindJoint("thumb_tip"),
                                        FindJoint("index_tip")};
  Eigen::Affine3d frames[2];
  chain.FramesOf(local, tips, frames);
  return frames[0].translation() - frames[1].translation();
}

// Levenberg-Marquardt on the thumb's CMC flexion / abduction / twist, MCP
// flexion / abduction and IP flexion, and the index MCP / PIP flexion (the
// index often has to meet the thumb halfway), so that the thumb tip reaches the
// index tip. Steps are clamped to the limits and kept only when they bring the
// tips closer.
void SolvePinch(const Skeleton& skeleton, const JointLimits& limits,
                Eigen::VectorXd* theta) {
  const PoseLayout& layout = PoseLayout::Hand();
  const int cmc = layout.JointOffset(FindJoint("thumb_cmc"));
  const int mcp = layout.JointOffset(FindJoint("thumb_mcp"));
  const int ip = layout.JointOffset(FindJoint("thumb_ip"));
  const int index_mcp = layout.JointOffset(FindJoint("index_mcp"));
  const int index_pip = layout.JointOffset(FindJoint("index_pip"));
  constexpr int kParams = 8;
  const int params[kParams] = {
      cmc + kDofFlexion,       cmc + kDofAbduction,    cmc + kDofTwist,
      mcp + kDofFlexion,       mcp + kDofAbduction,    ip + kDofFlexion,
      index_mcp + kDofFlexion, index_pip + kDofFlexion};
  constexpr double kStep = 1e-6;
  double damping = 1e-3;
  const SkinningChain chain(skeleton, layout);
  Eigen::Vector3d r = TipGap(chain, *theta);
  for (int iteration = 0; iteration < 40 && r.norm() > 1e-4; ++iteration) {
    Eigen::Matrix<double, 3, kParams> jacobian;
    for (int k = 0; k < kParams; ++k) {
      Eigen::VectorXd moved = *theta;
      moved[params[k]] += kStep;
      jacobian.col(k) = (TipGap(chain, moved) - r) / kStep;
    }
    using Square = Eigen::Matrix<double, kParams, kParams>;
    const Square jtj = jacobian.transpose() * jacobian;
    const Eigen::Matrix<double, kParams, 1> delta =
        -(jtj + damping * Square(jtj.diagonal().asDiagonal()) +
          1e-9 * Square::Identity())
             .ldlt()
             .solve(jacobian.transpose() * r);
    Eigen::VectorXd candidate = *theta;
    for (int k = 0; k < kParams; ++k) candidate[params[k]] += delta[k];
    limits.Clamp(layout, &candidate);
    const Eigen::Vector3d r_new = TipGap(chain, candidate);
    if (r_new.norm() < r.norm()) {
      *theta = candidate;
      r = r_new;
      damping = std::max(1e-6, damping * 0.3);
    } else {
      damping *= 10.0;
      if (damping > 1e6) break;
    }
  }
}

}  // namespace

ProtoPose::ProtoPose() : joints(HandJointDefs().size()) {}

std::string ProtoPose::Validate() const {
  if (name.empty()) return "proto-pose has no name";
  if (id < 0) return StrCat("proto-pose ", name, ": id must be >= 0");
  if (joints.size() != HandJointDefs().size()) {
    return StrCat("proto-pose ", name, ": rules for ", joints.size(),
                  " joints, expected ", HandJointDefs().size());
  }
  for (const auto& j : joints) {
    for (const auto& r : j) {
      if (!std::isfinite(r.mean) || !(r.jitter >= 0)) {
        return StrCat("proto-pose ", name,
                      ": angles must be finite with jitter >= 0");
      }
    }
  }
  for (const auto& c : curl) {
    if (!(c.min <= c.max)) {
      return StrCat("proto-pose ", name, ": curl range must have min <= max");
    }
  }
  return "";
}

void SampleProtoPose(const ProtoPose& proto, const Skeleton& skeleton,
                     const JointLimits& limits, Rng& rng,
                     Eigen::VectorXd* theta) {
  const PoseLayout& layout = PoseLayout::Hand();
  HT_CHECK(theta->size() == layout.Size(), "SampleProtoPose: pose has ",
           theta->size(), " parameters, expected ", layout.Size());
  const auto& defs = HandJointDefs();
  // Fixed draw order (curls, then joints in index order, then dofs) keeps
  // samples identical for a given seed.
  std::array<double, 5> curl;
  for (size_t d = 0; d < curl.size(); ++d) {
    curl[d] = rng.Uniform(proto.curl[d].min, proto.curl[d].max);
  }
  std::vector<std::array<double, 3>> jitter(defs.size());
  for (size_t j = 0; j < defs.size(); ++j) {
    for (int k = 0; k < 3; ++k) {
      jitter[j][k] = rng.Uniform(-1.0, 1.0) * proto.joints[j][k].jitter;
    }
  }
  auto set_digit = [&](int digit, bool with_jitter) {
    for (size_t j = 0; j < defs.size(); ++j) {
      if (defs[j].digit != digit || !defs[j].articulated) continue;
      const int offset = layout.JointOffset(int(j));
      for (int k = 0; k < 3; ++k) {
        double value = proto.joints[j][k].mean;
        if (with_jitter) value += jitter[j][k];
        if (kAngleDofs[k] == kDofFlexion) {
          value += curl[digit] * proto.curl[digit].flexion[defs[j].segment];
        }
        (*theta)[offset + kAngleDofs[k]] = value;
      }
    }
  };
  // A pinching thumb starts the contact solve from its mean.
  for (int d = 0; d < 5; ++d) set_digit(d, !(proto.pinch && d == 0));
  limits.Clamp(layout, theta);
  if (proto.pinch) {
    SolvePinch(skeleton, limits, theta);
    // Jitter around the contact solution.
    for (size_t j = 0; j < defs.size(); ++j) {
      if (defs[j].digit != 0 || !defs[j].articulated) continue;
      const int offset = layout.JointOffset(int(j));
      for (int k = 0; k < 3; ++k)
        (*theta)[offset + kAngleDofs[k]] += jitter[j][k];
    }
    limits.Clamp(layout, theta);
  }
}

double ThumbIndexTipDistance(const Skeleton& skeleton,
                             const Eigen::VectorXd& theta) {
  return TipGap(SkinningChain(skeleton, PoseLayout::Hand()), theta).norm();
}

}  // namespace handtrack
