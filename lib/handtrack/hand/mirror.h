#pragma once

// Left hands (issue 15): every shipped hand is a right hand. A left hand is
// its reflection across the model's x = 0 plane (x runs toward the thumb),
// and a left hand seen by a camera is a right hand seen by the camera
// mirrored horizontally. MirrorPose maps the pose of one to the pose of the
// other, so no second model is trained: the tracker mirrors a left hand's
// frames, tracks the right hand it sees and mirrors the poses back.

#include <Eigen/Core>
#include <string>

#include "handtrack/geometry/camera.h"
#include "handtrack/hand/hand_model.h"
#include "handtrack/image/image.h"

namespace handtrack {

// Which hand is tracked.
enum class HandSide { kRight, kLeft };
std::string HandSideName(HandSide side);  // "right" or "left"
// Throws on anything but "right" or "left".
HandSide ParseHandSide(const std::string& name);

// The reflection of `hand` across its model's x = 0 plane: rest frames
// F -> M F M with M = diag(-1, 1, 1) (still rigid, right-handed), vertices
// x -> -x with every triangle's winding reversed (so the surface still
// faces out), skin and labels unchanged, the abduction and twist limits
// reflected ([a, b] -> [-b, -a]); named <name>_left.
HandModel MirrorHandModel(const HandModel& hand);

// The pose that puts MirrorHandModel(hand) where the camera mirrored in x
// sees `hand` at `theta` (and back: it is its own inverse): wrist
// translation x negated, global rotation R -> M R M (quaternion w, x, -y,
// -z), each joint's abduction and twist negated (flexion is about x and
// unchanged), scales kept. Keypoints: x negated.
Eigen::VectorXd MirrorPose(const Eigen::VectorXd& theta);

// The camera whose image is `camera`'s mirrored left to right: cx ->
// width - 1 - cx (pixel centres at integers).
CameraIntrinsics MirrorCamera(const CameraIntrinsics& camera);

// `image` mirrored left to right.
template <typename T>
Image<T> MirrorImage(const Image<T>& image) {
  Image<T> out(image.width(), image.height());
  for (int y = 0; y < image.height(); ++y) {
    for (int x = 0; x < image.width(); ++x) {
      out(x, y) = image(image.width() - 1 - x, y);
    }
  }
  return out;
}

}  // namespace handtrack
