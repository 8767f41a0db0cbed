#include "handtrack/reinit/pose_distribution.h"

#include <cmath>

#include "handtrack/geometry/rotation.h"
#include "handtrack/hand/pose_layout.h"
#include "handtrack/util/error.h"
#include "handtrack/util/random.h"

namespace handtrack {

std::string ReinitAblation::Name() const {
  std::string name;
  auto add = [&](bool on, const char* part) {
    if (!on) return;
    if (!name.empty()) name += "+";
    name += part;
  };
  add(random_bins, "L1");
  add(random_rotation, "R");
  add(random_translation, "T");
  add(random_proto_pose, "P");
  return name;
}

std::string SamplingOptions::Validate() const {
  if (top_bins < 1) return "top_bins must be >= 1";
  if (!(rotation_noise_deg >= 0) || !(translation_noise >= 0)) {
    return "sampling noise must be >= 0";
  }
  if (!(rotation_bandwidth > 0) || !(translation_bandwidth > 0)) {
    return "mean-shift bandwidths must be positive";
  }
  return "";
}

namespace {

template <typename Modes>
const auto& PickMode(const Modes& modes, Rng& rng) {
  double x = rng.Uniform();
  for (const auto& m : modes) {
    if (x < m.weight) return m;
    x -= m.weight;
  }
  return modes.back();
}

}  // namespace

Eigen::VectorXd SamplePose(const PoseDistribution& distribution,
                           const RotationBins& bins,
                           const std::vector<ProtoPose>& proto_poses,
                           const SamplingOptions& sampling,
                           const Skeleton& skeleton, const JointLimits& limits,
                           Rng& rng, int* bin, int* proto_pose) {
  HT_CHECK(!distribution.bins.empty(), "reinitializer: empty distribution");
  const PoseLayout& layout = PoseLayout::Hand();
  // A bin by probability.
  double x = rng.Uniform();
  const BinEstimate* e = &distribution.bins.back();
  for (const auto& b : distribution.bins) {
    if (x < b.probability) {
      e = &b;
      break;
    }
    x -= b.probability;
  }
  if (bin != nullptr) *bin = e->bin;
  const ReinitAblation& ablation = distribution.ablation;
  Eigen::VectorXd theta = layout.RestPose();
  Eigen::Quaterniond q;
  if (ablation.random_rotation) {
    // Uniform within the bin's cell: uniform rotations, kept when nearest
    // to the bin (every cell is about 1 / bins of the sphere; a degenerate
    // cell falls back to its centre).
    q = bins[e->bin];
    for (int tries = 0; tries < 1000 * bins.size(); ++tries) {
      const Eigen::Quaterniond u = UniformRandomRotation(rng);
      if (bins.Nearest(u) == e->bin) {
        q = u;
        break;
      }
    }
    q = distribution.view * q;
  } else {
    const Eigen::Vector4d r = PickMode(e->rotations, rng).value;
    const double sigma = sampling.rotation_noise_deg * M_PI / 180.0;
    const Eigen::Vector3d w(rng.Normal(0, sigma), rng.Normal(0, sigma),
                            rng.Normal(0, sigma));
    q = Eigen::Quaterniond(r[0], r[1], r[2], r[3]);
    if (w.norm() > 0) {
      q = Eigen::Quaterniond(Eigen::AngleAxisd(w.norm(), w.normalized())) * q;
    }
  }
  PoseLayout::SetRotation(q.normalized(), &theta);
  if (ablation.random_translation) {
    const double a = ablation.translation_range;
    theta.segment<3>(PoseLayout::kTranslation) =
        distribution.centroid + Eigen::Vector3d(rng.Uniform(-a, a),
                                                rng.Uniform(-a, a),
                                                rng.Uniform(-a, a));
  } else {
    const double st = sampling.translation_noise;
    theta.segment<3>(PoseLayout::kTranslation) =
        PickMode(e->translations, rng).value +
        Eigen::Vector3d(rng.Normal(0, st), rng.Normal(0, st),
                        rng.Normal(0, st));
  }
  const int wrist = FindJoint("wrist");
  const int offset = layout.JointOffset(wrist);
  for (int dof : {kDofFlexion, kDofAbduction, kDofTwist}) {
    const DofRange& range = limits.ranges[wrist][dof];
    theta[offset + dof] = rng.Uniform(range.min, range.max);
  }
  int proto = int(e->proto_pose.size()) - 1;
  if (ablation.random_proto_pose) {
    proto = rng.UniformInt(int(proto_poses.size()));
  } else {
    double y = rng.Uniform();
    for (int k = 0; k < int(e->proto_pose.size()); ++k) {
      if (y < e->proto_pose[k]) {
        proto = k;
        break;
      }
      y -= e->proto_pose[k];
    }
  }
  if (proto_pose != nullptr) *proto_pose = proto;
  SampleProtoPose(proto_poses[proto], skeleton, limits, rng, &theta);
  return theta;
}

}  // namespace handtrack
