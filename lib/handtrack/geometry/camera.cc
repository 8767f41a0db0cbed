#include "handtrack/geometry/camera.h"

#include <cmath>

#include "handtrack/util/error.h"

namespace handtrack {

std::string CameraIntrinsics::Validate() const {
  if (width <= 0 || height <= 0) {
    return StrCat("width and height must be positive, got ", width, "x",
                  height);
  }
  if (!(fx > 0) || !(fy > 0)) {
    return StrCat("fx and fy must be positive, got ", fx, ", ", fy);
  }
  if (!std::isfinite(cx) || !std::isfinite(cy)) {
    return "cx and cy must be finite";
  }
  if (!(min_depth > 0) || !(max_depth > min_depth)) {
    return StrCat("need 0 < min_depth < max_depth, got ", min_depth, ", ",
                  max_depth);
  }
  return "";
}

CameraIntrinsics CameraIntrinsics::Crop(const Box2d& box, int out_width,
                                        int out_height) const {
  HT_CHECK(box.IsValid(), "RoI box must have positive size, got [", box.x_min,
           ", ", box.x_max, "] x [", box.y_min, ", ", box.y_max, "]");
  HT_CHECK(out_width > 0 && out_height > 0, "crop size must be positive");
  const double sx = out_width / box.Width();
  const double sy = out_height / box.Height();
  CameraIntrinsics out = *this;
  out.width = out_width;
  out.height = out_height;
  out.fx = fx * sx;
  out.fy = fy * sy;
  // Pixel-edge coordinate e = u + 0.5 maps to (e - x_min) * sx; convert back.
  out.cx = (cx + 0.5 - box.x_min) * sx - 0.5;
  out.cy = (cy + 0.5 - box.y_min) * sy - 0.5;
  return out;
}

bool SameIntrinsics(const CameraIntrinsics& a, const CameraIntrinsics& b) {
  auto near = [](double x, double y) { return std::abs(x - y) < 1e-6; };
  return a.width == b.width && a.height == b.height && near(a.fx, b.fx) &&
         near(a.fy, b.fy) && near(a.cx, b.cx) && near(a.cy, b.cy);
}

}  // namespace handtrack
