#include "handtrack/reinit/rotation_frame.h"

#include "handtrack/util/error.h"

namespace handtrack {

RotationFrame ParseRotationFrame(const std::string& name) {
  if (name == "camera") return RotationFrame::kCamera;
  if (name == "view") return RotationFrame::kView;
  HT_THROW("rotation frame must be camera or view, got '", name, "'");
}

std::string RotationFrameName(RotationFrame frame) {
  return frame == RotationFrame::kCamera ? "camera" : "view";
}

Eigen::Quaterniond FrameRotation(RotationFrame frame,
                                 const CameraIntrinsics& roi_camera) {
  if (frame == RotationFrame::kCamera) return Eigen::Quaterniond::Identity();
  const Eigen::Vector3d ray =
      roi_camera
          .BackProject(0.5 * roi_camera.width - 0.5,
                       0.5 * roi_camera.height - 0.5, 1.0)
          .normalized();
  return Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), ray);
}

}  // namespace handtrack
