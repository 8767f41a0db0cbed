#pragma once

#include <cmath>

#include "handtrack/geometry/box.h"
#include "handtrack/geometry/camera.h"
#include "handtrack/image/image.h"

namespace handtrack {

// Default background depth z_bg in metres: far beyond any sensor range, so
// |z - z_bg| always exceeds the golden energy's truncation.
inline constexpr float kDefaultBackgroundDepth = 10.0f;

// Replaces invalid depth (0, negative, NaN, infinite, or beyond max_depth)
// by z_bg, the paper's pre-processing. Returns the number replaced.
long SanitizeDepth(DepthImage& depth, float z_bg, double max_depth);

// Fills sensor dropouts: `passes` times, every pixel at z_bg with at least
// `min_neighbours` (1..8) valid pixels among its 8 neighbours takes the
// median of their depths (lower median for an even count). Each pass reads
// the previous one's result, so the outcome does not depend on the scan
// order. A straight silhouette edge has 3 valid neighbours per outside
// pixel and stays put for min_neighbours >= 4. Returns the pixels filled.
long FillDepthHoles(DepthImage& depth, float z_bg, int passes,
                    int min_neighbours);

// Nearest-neighbour resampling of the region `box` (pixel-edge coordinates)
// of `image` into an out_width x out_height image: output pixel (a, b)
// takes the source pixel containing the box point at the output pixel's
// centre. Source pixels outside the image read as `outside`.
template <typename T>
Image<T> CropNearest(const Image<T>& image, const Box2d& box, int out_width,
                     int out_height, T outside) {
  HT_CHECK(box.IsValid(), "crop box must have positive size");
  Image<T> out(out_width, out_height, outside);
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

// A square image turned by `quarters` quarter turns (any integer; the
// turn's sense is that of AddTurnedCopies, train/reinit_data.h): pixel
// (x, y) of the result shows the source at (y, s - 1 - x) per quarter.
// Pixels map exactly, so nothing is resampled.
template <typename T>
Image<T> TurnQuarters(const Image<T>& src, int quarters) {
  const int s = src.width();
  HT_CHECK(src.height() == s, "quarter turns need a square image, got ", s,
           " x ", src.height());
  const int q = ((quarters % 4) + 4) % 4;
  Image<T> out(s, s);
  for (int y = 0; y < s; ++y) {
    for (int x = 0; x < s; ++x) {
      int u = x, v = y;
      for (int k = 0; k < q; ++k) {
        const int nu = v, nv = s - 1 - u;
        u = nu;
        v = nv;
      }
      out(x, y) = src(u, v);
    }
  }
  return out;
}

// Camera-frame points of all pixels with depth < z_bg (3 x N).
Eigen::Matrix3Xd BackProjectValid(const DepthImage& depth,
                                  const CameraIntrinsics& camera, float z_bg);

}  // namespace handtrack
