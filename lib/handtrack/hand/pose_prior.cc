#include "handtrack/hand/pose_prior.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "handtrack/geometry/rotation.h"
#include "handtrack/hand/pose_layout.h"
#include "handtrack/util/error.h"
#include "handtrack/util/random.h"

namespace handtrack {

std::string PosePriorOptions::Validate(int num_proto_poses) const {
  if (!(near_depth > 0)) return "near_depth must be positive";
  if (!(far_depth > near_depth)) {
    return StrCat("far_depth (", far_depth, ") must exceed near_depth (",
                  near_depth, ")");
  }
  if (!(image_margin >= 0 && image_margin < 0.5)) {
    return "image_margin must be in [0, 0.5)";
  }
  if (!(rotation_spread_deg > 0 && rotation_spread_deg <= 180)) {
    return "rotation_spread_deg must be in (0, 180]";
  }
  if (num_proto_poses <= 0) return "no proto-poses given";
  if (!proto_pose_weights.empty()) {
    if (int(proto_pose_weights.size()) != num_proto_poses) {
      return StrCat("proto_pose_weights has ", proto_pose_weights.size(),
                    " entries for ", num_proto_poses, " proto-poses");
    }
    double sum = 0.0;
    for (double w : proto_pose_weights) {
      if (!(w >= 0)) return "proto_pose_weights must be >= 0";
      sum += w;
    }
    if (!(sum > 0)) return "proto_pose_weights must not all be 0";
  }
  return "";
}

PoseSample SamplePosePrior(const PosePriorOptions& options,
                           const CameraIntrinsics& camera,
                           const Skeleton& skeleton, const JointLimits& limits,
                           const std::vector<ProtoPose>& proto_poses,
                           Rng& rng) {
  const std::string problem = options.Validate(int(proto_poses.size()));
  HT_CHECK(problem.empty(), "pose prior: ", problem);
  const PoseLayout& layout = PoseLayout::Hand();
  PoseSample sample;
  sample.theta = layout.RestPose();
  Eigen::VectorXd& theta = sample.theta;

  if (options.rotation_spread_deg >= 180.0) {
    PoseLayout::SetRotation(UniformRandomRotation(rng), &theta);
  } else {
    // Uniform in the ball of rotations within the spread: rejection from
    // the uniform distribution keeps the density Haar-uniform.
    const double spread = options.rotation_spread_deg * M_PI / 180.0;
    Eigen::Quaterniond q;
    do {
      q = UniformRandomRotation(rng);
    } while (2.0 * std::acos(std::min(1.0, std::abs(q.w()))) > spread);
    PoseLayout::SetRotation((q * options.base_rotation).normalized(), &theta);
  }
  // Only depths the camera sees: hands outside its range would render
  // clipped or not at all.
  const double near = std::max(options.near_depth, camera.min_depth);
  const double far = std::min(options.far_depth, camera.max_depth);
  HT_CHECK(near < far, "pose prior: wrist depths [", options.near_depth, ", ",
           options.far_depth, "] m lie outside the camera's range [",
           camera.min_depth, ", ", camera.max_depth, "] m");
  const double n3 = std::pow(near, 3.0);
  const double f3 = std::pow(far, 3.0);
  const double z = std::cbrt(n3 + rng.Uniform() * (f3 - n3));
  const double m = options.image_margin;
  const double u = rng.Uniform(m, 1.0 - m) * camera.width - 0.5;
  const double v = rng.Uniform(m, 1.0 - m) * camera.height - 0.5;
  theta.segment<3>(PoseLayout::kTranslation) = camera.BackProject(u, v, z);

  const int wrist = FindJoint("wrist");
  const int offset = layout.JointOffset(wrist);
  for (int dof : {kDofFlexion, kDofAbduction, kDofTwist}) {
    const DofRange& r = limits.ranges[wrist][dof];
    theta[offset + dof] = rng.Uniform(r.min, r.max);
  }

  int proto = 0;
  if (options.proto_pose_weights.empty()) {
    proto = rng.UniformInt(int(proto_poses.size()));
  } else {
    const auto& w = options.proto_pose_weights;
    double x = rng.Uniform(0.0, std::accumulate(w.begin(), w.end(), 0.0));
    proto = int(w.size()) - 1;
    for (int i = 0; i < int(w.size()); ++i) {
      if (x < w[i]) {
        proto = i;
        break;
      }
      x -= w[i];
    }
  }
  sample.proto_pose = proto_poses[proto].id;
  SampleProtoPose(proto_poses[proto], skeleton, limits, rng, &theta);
  return sample;
}

}  // namespace handtrack
