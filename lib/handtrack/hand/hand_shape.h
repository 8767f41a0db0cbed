#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "handtrack/hand/skeleton.h"

namespace handtrack {

// One digit of a procedural hand: where it attaches, which way it points in
// the rest pose, its three bone lengths and its radius at each joint.
struct DigitShape {
  Eigen::Vector3d base =
      Eigen::Vector3d::Zero();  // first joint, model frame, m
  // Rest orientation of the first joint relative to the palm frame, degrees
  // (flexion, abduction, twist; JointRotation order). Fingers use only
  // abduction for their splay; the thumb uses all three.
  Eigen::Vector3d rest_rotation_deg = Eigen::Vector3d::Zero();
  std::array<double, 3> lengths{};  // bone lengths proximal to distal, m
  std::array<double, 4> radii{};    // at each joint and at the tip, m
};

// Dimensions of a procedural hand (configs/hands/*.yaml). All lengths are in
// metres and multiplied by `scale`. The model frame is the wrist's rest
// frame: origin at the wrist centre, +y toward the middle finger, +z out of
// the palm, +x toward the thumb (right hand).
struct HandShape {
  std::string name;
  double scale = 1.0;  // uniform multiplier of every length below
  // Palm: thickness at the wrist and at the knuckles, and width of the wrist.
  double palm_thickness_wrist = 0.030;
  double palm_thickness_knuckles = 0.024;
  double wrist_width = 0.060;
  // Forearm, from the wrist (origin) along -y.
  double forearm_length = 0.22;            // >= 0.15
  double forearm_width_wrist = 0.058;      // x extent at the wrist
  double forearm_thickness_wrist = 0.040;  // z extent at the wrist
  double forearm_width_far = 0.075;        // x extent at the far end
  double forearm_thickness_far = 0.060;
  // Blend radii of the implicit surface.
  double blend_palm = 0.010;         // between palm primitives
  double blend_digit = 0.006;        // between a digit and the palm
  double blend_forearm = 0.015;      // between forearm and palm
  std::array<DigitShape, 5> digits;  // DigitNames() order

  // Empty if valid, else the first problem (naming the field).
  std::string Validate() const;
  // Returns a copy with every length multiplied by `scale` and scale = 1.
  HandShape Scaled() const;
};

// The adult medium right hand (configs/hands/adult_medium.yaml states the
// same values); YAML files override fields of this.
HandShape DefaultHandShape();

// Rest skeleton of a procedural hand: joints along straight digits.
Skeleton BuildSkeleton(const HandShape& shape);

}  // namespace handtrack
