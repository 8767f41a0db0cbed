#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "handtrack/geometry/rotation_bins.h"
#include "handtrack/hand/joint_limits.h"
#include "handtrack/hand/proto_pose.h"
#include "handtrack/hand/skeleton.h"
#include "handtrack/reinit/layer2.h"

namespace handtrack {

class Rng;

// The paper's Fig. 9 (a) ablations: parts of the reinitializer replaced by
// random sampling (docs/reinitializer.md). Not stored in model files.
struct ReinitAblation {
  // L1: the top bins are drawn uniformly from all bins, with equal
  // probabilities, instead of by layer 1 (layer 2 still runs on them).
  bool random_bins = false;
  // R: a draw's rotation is uniform within its bin's cell instead of a
  // layer-2 rotation mode plus noise.
  bool random_rotation = false;
  // T: a draw's wrist is uniform within a cube of side 2 * translation_range
  // around the RoI's foreground centroid instead of a layer-2 mode plus
  // noise.
  bool random_translation = false;
  double translation_range = 0.10;  // metres: the paper's 20 cm window
  // P: the proto-pose is uniform instead of layer 2's distribution.
  bool random_proto_pose = false;

  bool Any() const {
    return random_bins || random_rotation || random_translation ||
           random_proto_pose;
  }
  // "" for the full reinitializer, else e.g. "L1" or "R+T".
  std::string Name() const;

  // Every field by name, for the options serializer (io/options_json.h):
  // calls v(name, self.field) for each, v(name, self.field, to_name,
  // from_name) for enums.
  template <typename Self, typename Visitor>
  static void Fields(Self& self, Visitor& v) {
    v("random_bins", self.random_bins);
    v("random_rotation", self.random_rotation);
    v("random_translation", self.random_translation);
    v("translation_range", self.translation_range);
    v("random_proto_pose", self.random_proto_pose);
  }
};

// The hierarchical pose distribution of one RoI.
struct PoseDistribution {
  std::vector<double> layer1;     // over all bins
  std::vector<BinEstimate> bins;  // the top bins, most likely first
  ReinitAblation ablation;        // how SamplePose draws from it
  Eigen::Quaterniond view = Eigen::Quaterniond::Identity();  // frame -> camera
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  // RoI foreground, metres
};

struct SamplingOptions {
  int top_bins = 5;
  double rotation_noise_deg = 15.0;     // per-axis sigma around a mode
  double translation_noise = 0.01;      // metres, per-axis sigma
  double rotation_bandwidth = 0.12;     // mean-shift, quaternion chord
  double translation_bandwidth = 0.03;  // mean-shift, metres
  std::string Validate() const;

  // Every field by name, for the options serializer (io/options_json.h):
  // calls v(name, self.field) for each, v(name, self.field, to_name,
  // from_name) for enums.
  template <typename Self, typename Visitor>
  static void Fields(Self& self, Visitor& v) {
    v("top_bins", self.top_bins);
    v("rotation_noise_deg", self.rotation_noise_deg);
    v("translation_noise", self.translation_noise);
    v("rotation_bandwidth", self.rotation_bandwidth);
    v("translation_bandwidth", self.translation_bandwidth);
  }
};

// Draws a full pose vector (PoseLayout::Hand()) from `distribution`: a bin by
// probability, a rotation and translation mode by weight plus the noise of
// `sampling`, a proto-pose, then wrist angles within their limits and
// fingers from the proto-pose rules (or, for the distribution's ablations,
// random parts instead). `bins` and `proto_poses` are the model's. `bin` and
// `proto_pose`, when given, receive the drawn bin and proto-pose.
Eigen::VectorXd SamplePose(const PoseDistribution& distribution,
                           const RotationBins& bins,
                           const std::vector<ProtoPose>& proto_poses,
                           const SamplingOptions& sampling,
                           const Skeleton& skeleton, const JointLimits& limits,
                           Rng& rng, int* bin = nullptr,
                           int* proto_pose = nullptr);

}  // namespace handtrack
