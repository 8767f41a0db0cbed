#include "handtrack/hand/hand_shape.h"

#include <cmath>

#include "handtrack/geometry/rotation.h"
#include "handtrack/util/error.h"

namespace handtrack {

std::string HandShape::Validate() const {
  // A human hand: a child's is about 0.7 of an adult's, no hand is 4x one.
  if (!(scale >= 0.25 && scale <= 4.0)) {
    return StrCat("scale must be in [0.25, 4], got ", scale);
  }
  if (forearm_length * scale < 0.15 - 1e-9) {
    return StrCat("forearm.length must be at least 0.15 m after scaling, got ",
                  forearm_length * scale);
  }
  const double positive[] = {
      palm_thickness_wrist, palm_thickness_knuckles, wrist_width,
      forearm_width_wrist,  forearm_thickness_wrist, forearm_width_far,
      forearm_thickness_far};
  for (double x : positive) {
    if (!(x > 0)) return "palm and forearm dimensions must be positive";
  }
  for (size_t d = 0; d < digits.size(); ++d) {
    for (double l : digits[d].lengths) {
      if (!(l > 0)) {
        return StrCat("digits.", DigitNames()[d], ".lengths must be positive");
      }
    }
    for (double r : digits[d].radii) {
      if (!(r > 0)) {
        return StrCat("digits.", DigitNames()[d], ".radii must be positive");
      }
    }
  }
  return "";
}

HandShape HandShape::Scaled() const {
  HandShape s = *this;
  const double k = scale;
  s.scale = 1.0;
  for (double* x :
       {&s.palm_thickness_wrist, &s.palm_thickness_knuckles, &s.wrist_width,
        &s.forearm_length, &s.forearm_width_wrist, &s.forearm_thickness_wrist,
        &s.forearm_width_far, &s.forearm_thickness_far, &s.blend_palm,
        &s.blend_digit, &s.blend_forearm}) {
    *x *= k;
  }
  for (auto& d : s.digits) {
    d.base *= k;
    for (double& l : d.lengths) l *= k;
    for (double& r : d.radii) r *= k;
  }
  return s;
}

HandShape DefaultHandShape() {
  HandShape s;
  s.name = "adult_medium";
  auto& thumb = s.digits[0];
  thumb.base = {0.020, 0.020, 0.006};
  thumb.rest_rotation_deg = {10.0, -45.0, -50.0};
  thumb.lengths = {0.045, 0.032, 0.026};
  thumb.radii = {0.0125, 0.0100, 0.0092, 0.0076};
  const double x[4] = {0.031, 0.010, -0.011, -0.031};
  const double y[4] = {0.090, 0.095, 0.090, 0.080};
  const double splay[4] = {-5.0, 0.0, 5.0, 11.0};
  const std::array<double, 3> lengths[4] = {{0.044, 0.026, 0.022},
                                            {0.048, 0.030, 0.023},
                                            {0.045, 0.028, 0.023},
                                            {0.035, 0.021, 0.020}};
  const std::array<double, 4> radii[4] = {{0.0090, 0.0082, 0.0073, 0.0064},
                                          {0.0093, 0.0085, 0.0076, 0.0066},
                                          {0.0088, 0.0080, 0.0071, 0.0062},
                                          {0.0078, 0.0070, 0.0063, 0.0056}};
  for (int f = 0; f < 4; ++f) {
    auto& d = s.digits[f + 1];
    d.base = {x[f], y[f], 0.0};
    d.rest_rotation_deg = {0.0, splay[f], 0.0};
    d.lengths = lengths[f];
    d.radii = radii[f];
  }
  return s;
}

Skeleton BuildSkeleton(const HandShape& input) {
  const std::string problem = input.Validate();
  HT_CHECK(problem.empty(), "hand shape '", input.name, "': ", problem);
  const HandShape shape = input.Scaled();
  Skeleton skeleton;
  skeleton.joints = HandJointDefs();
  skeleton.model_from_joint_rest.assign(skeleton.joints.size(),
                                        Eigen::Isometry3d::Identity());
  // forearm and wrist sit at the origin with the model frame's axes.
  for (int j = 0; j < skeleton.NumJoints(); ++j) {
    const JointDef& def = skeleton.joints[j];
    if (def.digit < 0) continue;
    const DigitShape& digit = shape.digits[def.digit];
    Eigen::Isometry3d frame = Eigen::Isometry3d::Identity();
    if (def.segment == 0) {
      const Eigen::Vector3d r = digit.rest_rotation_deg * M_PI / 180.0;
      frame.linear() = JointRotation(r[0], r[1], r[2]);
      frame.translation() = digit.base;
    } else {
      const Eigen::Isometry3d& parent =
          skeleton.model_from_joint_rest[def.parent];
      frame.linear() = parent.linear();
      frame.translation() =
          parent.translation() +
          parent.linear().col(1) * digit.lengths[def.segment - 1];
    }
    skeleton.model_from_joint_rest[j] = frame;
  }
  skeleton.Validate();
  return skeleton;
}

}  // namespace handtrack
