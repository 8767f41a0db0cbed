#include "handtrack/image/depth_image.h"

#include <cmath>

namespace handtrack {

long SanitizeDepth(DepthImage& depth, float z_bg, double max_depth) {
  long replaced = 0;
  for (float& z : depth.pixels()) {
    if (!std::isfinite(z) || z <= 0.0f || z > max_depth) {
      if (z != z_bg) ++replaced;
      z = z_bg;
    }
  }
  return replaced;
}

Eigen::Matrix3Xd BackProjectValid(const DepthImage& depth,
                                  const CameraIntrinsics& camera, float z_bg) {
  long n = 0;
  for (float z : depth.pixels()) n += z < z_bg;
  Eigen::Matrix3Xd points(3, n);
  long k = 0;
  for (int y = 0; y < depth.height(); ++y) {
    for (int x = 0; x < depth.width(); ++x) {
      const float z = depth(x, y);
      if (z < z_bg) points.col(k++) = camera.BackProject(x, y, z);
    }
  }
  return points;
}

}  // namespace handtrack
