#pragma once

// Random hand shapes: hands the tracker is not given, for the foreign-hand
// benchmark and for shape-varied training data (issue 15). A shape is
// drawn around a base shape (adult_medium by default) with independent
// uniform factors; docs/hand_model.md ("Random shapes") states the
// distribution and why.

#include <cstdint>
#include <string>

#include "handtrack/hand/hand_shape.h"

namespace handtrack {

// Half-widths of the uniform factors (a value v draws 1 + U(-v, v)), except
// `scale_min` / `scale_max` (the overall scale, uniform) and the thumb's
// offsets. All zero except the scale range: the base shape, scaled.
struct ShapeDistribution {
  double scale_min = 0.70;  // overall scale (child to large adult)
  double scale_max = 1.15;
  double digit_length = 0.15;  // one factor per digit, all its bones
  double bone_length = 0.05;   // and one per bone on top of it
  double palm_width = 0.10;    // finger and thumb bases' x, wrist width
  double palm_length = 0.10;   // finger and thumb bases' y
  double palm_thickness = 0.10;
  double radius = 0.15;  // one factor per digit, all its radii
  // The thumb's base moves by up to this per axis (metres, before scale)
  // and its rest rotation by up to this per angle (degrees).
  double thumb_base_m = 0.004;
  double thumb_rotation_deg = 10.0;
  double forearm_size = 0.15;    // widths and thicknesses, one factor
  double forearm_length = 0.15;  // at least 0.15 m after scaling

  // Empty when valid, else what is wrong.
  std::string Validate() const;
};

// A shape drawn from `distribution` around `base` (whose own scale is
// replaced by the drawn one), named "<base.name>_random_<seed>". The same
// seed gives the same shape; the result passes HandShape::Validate().
HandShape SampleHandShape(const HandShape& base,
                          const ShapeDistribution& distribution, uint64_t seed);

}  // namespace handtrack
