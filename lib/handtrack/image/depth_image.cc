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

DepthImage CropNearest(const DepthImage& image, const Box2d& box, int out_width,
                       int out_height, float outside) {
  HT_CHECK(box.IsValid(), "crop box must have positive size");
  DepthImage out(out_width, out_height, outside);
  const double sx = box.Width() / out_width;
  const double sy = box.Height() / out_height;
  for (int b = 0; b < out_height; ++b) {
    const int y = static_cast<int>(std::floor(box.y_min + (b + 0.5) * sy));
    if (y < 0 || y >= image.height()) continue;
    for (int a = 0; a < out_width; ++a) {
      const int x = static_cast<int>(std::floor(box.x_min + (a + 0.5) * sx));
      if (x < 0 || x >= image.width()) continue;
      out(a, b) = image(x, y);
    }
  }
  return out;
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
