#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace handtrack {

class Rng;

// Rotation of a joint from its Euler angles (radians) about its local axes:
// x = flexion, z = abduction, y = twist (along the bone). Twist is applied
// first, then flexion, then abduction: R = Rz(abduction) Rx(flexion)
// Ry(twist). See docs/hand_model.md.
Eigen::Matrix3d JointRotation(double flexion, double abduction, double twist);

// Uniformly distributed rotation on SO(3) (Shoemake's method).
Eigen::Quaterniond UniformRandomRotation(Rng& rng);

// Angle in radians between two rotations.
double RotationAngle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

}  // namespace handtrack
