#include "handtrack/geometry/rotation.h"

#include <algorithm>
#include <cmath>

#include "handtrack/util/random.h"

namespace handtrack {

Eigen::Matrix3d JointRotation(double flexion, double abduction, double twist) {
  using Eigen::AngleAxisd;
  using Eigen::Vector3d;
  return (AngleAxisd(abduction, Vector3d::UnitZ()) *
          AngleAxisd(flexion, Vector3d::UnitX()) *
          AngleAxisd(twist, Vector3d::UnitY()))
      .toRotationMatrix();
}

Eigen::Quaterniond UniformRandomRotation(Rng& rng) {
  const double u1 = rng.Uniform(), u2 = rng.Uniform(), u3 = rng.Uniform();
  const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
  Eigen::Quaterniond q(b * std::cos(2 * M_PI * u3), a * std::sin(2 * M_PI * u2),
                       a * std::cos(2 * M_PI * u2),
                       b * std::sin(2 * M_PI * u3));
  return q.normalized();
}

double RotationAngle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  const double d = std::min(1.0, std::abs(a.normalized().dot(b.normalized())));
  return 2.0 * std::acos(d);
}

}  // namespace handtrack
