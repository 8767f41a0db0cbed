#pragma once

#include <Eigen/Core>
#include <string>

#include "handtrack/geometry/box.h"

namespace handtrack {

// Pinhole intrinsics in OpenCV's convention: camera frame x right, y down,
// z forward (metres); pixel centres at integer coordinates, so pixel (0, 0)
// is centred at u = v = 0. Depth is the camera-frame z.
struct CameraIntrinsics {
  std::string name;        // e.g. "kinect_v2"
  int width = 512;         // pixels
  int height = 424;        // pixels
  double fx = 365.0;       // focal length, pixels
  double fy = 365.0;       // focal length, pixels
  double cx = 255.5;       // principal point, pixels
  double cy = 211.5;       // principal point, pixels
  double min_depth = 0.1;  // metres; nearer geometry is clipped by renderers
  double max_depth = 8.0;  // metres; the sensor's far limit

  // Empty when valid, else what is wrong.
  std::string Validate() const;
  bool Check() const { return Validate().empty(); }

  Eigen::Vector2d Project(const Eigen::Vector3d& x_in_camera) const {
    return {fx * x_in_camera.x() / x_in_camera.z() + cx,
            fy * x_in_camera.y() / x_in_camera.z() + cy};
  }
  // Inverse of Project at depth z (metres).
  Eigen::Vector3d BackProject(double u, double v, double z) const {
    return {(u - cx) * z / fx, (v - cy) * z / fy, z};
  }

  // The whole image as a box in pixel-edge coordinates.
  Box2d ImageBox() const { return {0.0, 0.0, double(width), double(height)}; }

  // Intrinsics of the off-centre view that maps `box` (pixel-edge
  // coordinates of this camera's image) onto an out_width x out_height image.
  // This is the paper's perspective-correct RoI rendering: the camera centre
  // stays put, only the image window moves and scales.
  CameraIntrinsics Crop(const Box2d& box, int out_width, int out_height) const;
};

// True when `a` and `b` image the same: equal sizes, and focal lengths and
// principal points within 1e-6 pixels (names and depth ranges aside).
bool SameIntrinsics(const CameraIntrinsics& a, const CameraIntrinsics& b);

}  // namespace handtrack
