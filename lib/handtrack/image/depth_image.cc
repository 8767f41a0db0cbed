#include "handtrack/image/depth_image.h"

#include <algorithm>
#include <cmath>

#include "handtrack/util/error.h"

namespace handtrack {

long FillDepthHoles(DepthImage& depth, float z_bg, int passes,
                    int min_neighbours) {
  HT_CHECK(passes >= 0, "hole filling: passes must be >= 0, got ", passes);
  HT_CHECK(min_neighbours >= 1 && min_neighbours <= 8,
           "hole filling: min_neighbours must be in 1..8, got ",
           min_neighbours);
  const int w = depth.width(), h = depth.height();
  long filled = 0;
  for (int pass = 0; pass < passes; ++pass) {
    const DepthImage before = depth;
    long changed = 0;
    float values[8];
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        if (before(x, y) < z_bg) continue;
        int n = 0;
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            const int u = x + dx, v = y + dy;
            if ((dx == 0 && dy == 0) || u < 0 || v < 0 || u >= w || v >= h)
              continue;
            const float z = before(u, v);
            if (z < z_bg) values[n++] = z;
          }
        }
        if (n < min_neighbours) continue;
        std::nth_element(values, values + (n - 1) / 2, values + n);
        depth(x, y) = values[(n - 1) / 2];
        ++changed;
      }
    }
    filled += changed;
    if (changed == 0) break;
  }
  return filled;
}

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
