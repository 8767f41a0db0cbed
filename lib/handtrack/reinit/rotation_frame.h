#pragma once

#include <Eigen/Geometry>
#include <string>

#include "handtrack/geometry/camera.h"

namespace handtrack {

// The frame global rotations are binned and regressed in. "camera": the
// camera frame. "view": relative to the ray through the RoI's centre (the
// camera frame turned so that its optical axis runs along that ray), so that
// one rotation looks the same wherever the hand is in the image
// (docs/reinitializer.md).
enum class RotationFrame { kCamera, kView };
RotationFrame ParseRotationFrame(const std::string& name);
std::string RotationFrameName(RotationFrame frame);

// The rotation taking the optical axis onto the ray through the centre of
// the RoI whose camera is `roi_camera` (identity for the camera frame).
Eigen::Quaterniond FrameRotation(RotationFrame frame,
                                 const CameraIntrinsics& roi_camera);

}  // namespace handtrack
