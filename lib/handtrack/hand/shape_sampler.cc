#include "handtrack/hand/shape_sampler.h"

#include <algorithm>

#include "handtrack/util/error.h"
#include "handtrack/util/random.h"

namespace handtrack {

std::string ShapeDistribution::Validate() const {
  if (!(scale_min >= 0.25 && scale_max <= 4.0 && scale_min <= scale_max)) {
    return StrCat("scale range [", scale_min, ", ", scale_max,
                  "] must lie in [0.25, 4] with min <= max");
  }
  const std::pair<const char*, double> factors[] = {
      {"digit_length", digit_length},     {"bone_length", bone_length},
      {"palm_width", palm_width},         {"palm_length", palm_length},
      {"palm_thickness", palm_thickness}, {"radius", radius},
      {"forearm_size", forearm_size},     {"forearm_length", forearm_length}};
  for (const auto& [name, v] : factors) {
    if (!(v >= 0 && v <= 0.5)) {
      return StrCat(name, " must be in [0, 0.5], got ", v);
    }
  }
  if (!(thumb_base_m >= 0 && thumb_base_m <= 0.02)) {
    return StrCat("thumb_base_m must be in [0, 0.02], got ", thumb_base_m);
  }
  if (!(thumb_rotation_deg >= 0 && thumb_rotation_deg <= 45)) {
    return StrCat("thumb_rotation_deg must be in [0, 45], got ",
                  thumb_rotation_deg);
  }
  return "";
}

HandShape SampleHandShape(const HandShape& base, const ShapeDistribution& d,
                          uint64_t seed) {
  const std::string problem = d.Validate();
  HT_CHECK(problem.empty(), "shape distribution: ", problem);
  // One stream per seed; draws happen in a fixed order, so adding a field
  // at the end keeps the earlier ones' values.
  Rng rng(seed, 0x5e4a9e);
  auto factor = [&](double half_width) {
    return 1.0 + rng.Uniform(-half_width, half_width);
  };
  HandShape s = base;
  s.name = StrCat(base.name, "_random_", seed);
  s.scale = d.scale_min == d.scale_max ? d.scale_min
                                       : rng.Uniform(d.scale_min, d.scale_max);
  const double width = factor(d.palm_width), length = factor(d.palm_length);
  const double thickness = factor(d.palm_thickness);
  s.wrist_width *= width;
  s.palm_thickness_wrist *= thickness;
  s.palm_thickness_knuckles *= thickness;
  for (size_t k = 0; k < s.digits.size(); ++k) {
    DigitShape& digit = s.digits[k];
    digit.base.x() *= width;
    digit.base.y() *= length;
    const double digit_length = factor(d.digit_length);
    for (double& l : digit.lengths) l *= digit_length * factor(d.bone_length);
    const double radius = factor(d.radius);
    for (double& r : digit.radii) r *= radius;
  }
  DigitShape& thumb = s.digits[0];
  for (int axis = 0; axis < 3; ++axis) {
    thumb.base[axis] += rng.Uniform(-d.thumb_base_m, d.thumb_base_m);
    thumb.rest_rotation_deg[axis] +=
        rng.Uniform(-d.thumb_rotation_deg, d.thumb_rotation_deg);
  }
  const double forearm = factor(d.forearm_size);
  s.forearm_width_wrist *= forearm;
  s.forearm_thickness_wrist *= forearm;
  s.forearm_width_far *= forearm;
  s.forearm_thickness_far *= forearm;
  // Validate() asks for 0.15 m of forearm after scaling (the tracker's
  // model needs an arm to fit): a short draw on a small hand is raised.
  s.forearm_length = std::max(s.forearm_length * factor(d.forearm_length),
                              0.15 / s.scale + 1e-9);
  const std::string bad = s.Validate();
  HT_CHECK(bad.empty(), "random hand shape ", s.name, ": ", bad);
  return s;
}

}  // namespace handtrack
