#include "handtrack/hand/joint_limits.h"

#include <algorithm>
#include <cmath>

#include "handtrack/util/error.h"

namespace handtrack {

JointLimits JointLimits::Unbounded() {
  JointLimits limits;
  std::array<DofRange, kNumJointDofs> r;
  r[kDofScale] = {0.0, 1e9};
  for (int d = kDofFlexion; d < kNumJointDofs; ++d) r[d] = {-M_PI, M_PI};
  limits.ranges.assign(HandJointDefs().size(), r);
  return limits;
}

void JointLimits::Clamp(const PoseLayout& layout,
                        Eigen::VectorXd* theta) const {
  for (size_t j = 0; j < ranges.size(); ++j) {
    const int offset = layout.JointOffset(static_cast<int>(j));
    if (offset < 0) continue;
    for (int d = 0; d < kNumJointDofs; ++d) {
      (*theta)[offset + d] =
          std::clamp((*theta)[offset + d], ranges[j][d].min, ranges[j][d].max);
    }
  }
}

bool JointLimits::Contains(const PoseLayout& layout,
                           const Eigen::VectorXd& theta,
                           double tolerance) const {
  for (size_t j = 0; j < ranges.size(); ++j) {
    const int offset = layout.JointOffset(static_cast<int>(j));
    if (offset < 0) continue;
    for (int d = 0; d < kNumJointDofs; ++d) {
      const double x = theta[offset + d];
      if (x < ranges[j][d].min - tolerance || x > ranges[j][d].max + tolerance)
        return false;
    }
  }
  return true;
}

void JointLimits::Validate(const std::string& source) const {
  const auto& defs = HandJointDefs();
  HT_CHECK(ranges.size() == defs.size(), source, ": limits for ", ranges.size(),
           " joints, expected ", defs.size());
  for (size_t j = 0; j < defs.size(); ++j) {
    if (!defs[j].articulated) continue;
    for (int d = 0; d < kNumJointDofs; ++d) {
      HT_CHECK(ranges[j][d].min <= ranges[j][d].max, source, ": joint ",
               defs[j].name, " dof ", d, " has min > max");
    }
  }
}

}  // namespace handtrack
