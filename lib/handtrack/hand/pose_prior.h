#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "handtrack/geometry/camera.h"
#include "handtrack/hand/joint_limits.h"
#include "handtrack/hand/proto_pose.h"
#include "handtrack/hand/skeleton.h"

namespace handtrack {

class Rng;

// The training-data pose prior of the paper: global rotation uniform on
// SO(3), wrist position uniform in the camera's view frustum between
// near_depth and far_depth, wrist angles uniform within their limits, and
// fingers from a proto-pose chosen at random.
struct PosePriorOptions {
  double near_depth = 0.25;  // metres, nearest wrist depth
  double far_depth = 4.5;    // metres, farthest wrist depth
  // Fraction of the image width / height kept free on each side for the
  // wrist position, so that most of the hand stays in view.
  double image_margin = 0.1;
  // Global rotations within this angle of `base_rotation` (degrees); 180 =
  // uniform on SO(3), the paper's prior. Smaller values make restricted
  // (e.g. near-frontal) data sets.
  double rotation_spread_deg = 180.0;
  // Palm toward the camera, fingers up.
  Eigen::Quaterniond base_rotation{0.0, 1.0, 0.0, 0.0};
  // Relative frequency of each proto-pose (by id); empty = all equal.
  std::vector<double> proto_pose_weights;

  std::string Validate(int num_proto_poses) const;
};

struct PoseSample {
  Eigen::VectorXd theta;  // PoseLayout::Hand()
  int proto_pose = 0;     // id of the proto-pose the fingers came from
};

// Draws one pose. Translation: depth with density proportional to z^2 on
// [near, far] intersected with the camera's [min_depth, max_depth] (uniform
// in the frustum's volume), then a uniform point of the image rectangle
// (less the margin) back-projected at that depth.
PoseSample SamplePosePrior(const PosePriorOptions& options,
                           const CameraIntrinsics& camera,
                           const Skeleton& skeleton, const JointLimits& limits,
                           const std::vector<ProtoPose>& proto_poses, Rng& rng);

}  // namespace handtrack
