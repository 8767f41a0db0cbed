#include "handtrack/hand/pose_perturbation.h"

#include <cmath>

#include "handtrack/hand/pose_layout.h"
#include "handtrack/util/error.h"
#include "handtrack/util/random.h"

namespace handtrack {

std::string PerturbationOptions::Validate() const {
  for (double v : {rotation_deg, translation_m, wrist_deg, finger_flexion_deg,
                   finger_abduction_deg, finger_twist_deg}) {
    if (!(v >= 0) || !std::isfinite(v)) {
      return "perturbation standard deviations must be >= 0";
    }
  }
  return "";
}

Eigen::VectorXd PerturbPose(const Eigen::VectorXd& theta,
                            const PerturbationOptions& options,
                            const JointLimits& limits, Rng& rng) {
  const std::string problem = options.Validate();
  HT_CHECK(problem.empty(), problem);
  const PoseLayout& layout = PoseLayout::Hand();
  constexpr double kDeg = M_PI / 180.0;
  Eigen::VectorXd out = theta;
  // Axis uniform on the sphere, angle half-normal.
  const Eigen::Vector3d axis =
      Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()).normalized();
  const double angle = rng.Normal(0.0, options.rotation_deg * kDeg);
  PoseLayout::SetRotation((Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis)) *
                           PoseLayout::Rotation(theta).normalized())
                              .normalized(),
                          &out);
  for (int k = 0; k < 3; ++k) {
    out[PoseLayout::kTranslation + k] += rng.Normal(0.0, options.translation_m);
  }
  const auto& defs = HandJointDefs();
  for (size_t j = 0; j < defs.size(); ++j) {
    const int offset = layout.JointOffset(int(j));
    if (offset < 0) continue;
    const bool wrist = defs[j].digit < 0;
    const double sigma[3] = {
        (wrist ? options.wrist_deg : options.finger_flexion_deg) * kDeg,
        (wrist ? options.wrist_deg : options.finger_abduction_deg) * kDeg,
        (wrist ? options.wrist_deg : options.finger_twist_deg) * kDeg};
    out[offset + kDofFlexion] += rng.Normal(0.0, sigma[0]);
    out[offset + kDofAbduction] += rng.Normal(0.0, sigma[1]);
    out[offset + kDofTwist] += rng.Normal(0.0, sigma[2]);
  }
  limits.Clamp(layout, &out);
  return out;
}

void RandomizeJointsWithinLimits(const JointLimits& limits, Rng& rng,
                                 Eigen::VectorXd* theta) {
  const PoseLayout& layout = PoseLayout::Hand();
  for (size_t j = 0; j < limits.ranges.size(); ++j) {
    const int offset = layout.JointOffset(int(j));
    if (offset < 0) continue;
    for (int dof : {kDofFlexion, kDofAbduction, kDofTwist}) {
      const DofRange& r = limits.ranges[j][dof];
      (*theta)[offset + dof] = rng.Uniform(r.min, r.max);
    }
  }
}

}  // namespace handtrack
