#include "handtrack/reinit/reinit_model.h"

#include <algorithm>
#include <numeric>

#include "handtrack/util/error.h"
#include "handtrack/util/parallel.h"
#include "handtrack/util/random.h"

namespace handtrack {

ReinitModel::ReinitModel(RotationBins bins, std::vector<ProtoPose> proto_poses,
                         int roi_size, float z_bg, std::string config_json)
    : layer2(bins.size()),
      layer2_done(bins.size(), false),
      bins_(std::move(bins)),
      proto_poses_(std::move(proto_poses)),
      roi_size_(roi_size),
      z_bg_(z_bg),
      config_json_(std::move(config_json)) {
  HT_CHECK(!proto_poses_.empty(), "reinitializer: no proto-poses");
  for (int i = 0; i < int(proto_poses_.size()); ++i) {
    HT_CHECK(proto_poses_[i].id == i,
             "reinitializer: proto-pose ids must be 0..",
             proto_poses_.size() - 1, " in order");
  }
}

bool ReinitModel::Complete() const { return Missing().empty(); }

std::string ReinitModel::Missing() const {
  std::vector<std::string> missing;
  if (!segmenter) missing.push_back("the segmenter");
  if (!layer1) missing.push_back("layer 1");
  int bins = 0;
  for (bool done : layer2_done) bins += done ? 0 : 1;
  if (bins > 0) missing.push_back(StrCat(bins, " layer-2 bins"));
  std::string out;
  for (size_t k = 0; k < missing.size(); ++k) {
    out += (k == 0 ? "" : ", ") + missing[k];
  }
  return out;
}

size_t ReinitModel::MemoryBytes() const {
  size_t bytes = 0;
  if (segmenter) {
    for (const auto& tree : *segmenter) {
      bytes += CompactNodeBytes(tree.nodes, 2);
    }
  }
  if (layer1) bytes += layer1->MemoryBytes();
  for (const auto& b : layer2) {
    if (b) bytes += b->MemoryBytes();
  }
  return bytes;
}

BinEstimate ReinitModel::EstimateBin(
    int bin, const DepthImage& roi, const CameraIntrinsics& camera,
    const std::vector<PixelData::Pixel>& pixels) const {
  BinEstimate e;
  e.bin = bin;
  const int num_proto = int(proto_poses_.size());
  e.proto_pose.assign(num_proto, 0.0);
  const std::optional<BinPredictors>& p = layer2[bin];
  const std::vector<DepthImage> one = {roi};
  PixelData data(&one, {float(camera.fx)}, z_bg_);
  for (const auto& px : pixels) data.Add(px);
  std::vector<Eigen::Vector3d> points(data.size());
  for (long i = 0; i < data.size(); ++i) {
    const auto& px = data.pixel(i);
    points[i] = camera.BackProject(px.x, px.y, roi(px.x, px.y));
  }
  // Rotations come out in the camera frame.
  const Eigen::Quaterniond view = FrameRotation(rotation_frame, camera);
  auto to_camera = [&](const Eigen::Quaterniond& q) {
    const Eigen::Quaterniond c = (view * q).normalized();
    return Eigen::Vector4d(c.w(), c.x(), c.y(), c.z());
  };
  if (!p) {
    // No training data for this bin: its centre, the RoI's centroid and
    // uniform proto-poses.
    e.trained = false;
    e.rotations.push_back({to_camera(bins_[bin]), 1.0});
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& x : points) c += x;
    if (!points.empty()) c /= double(points.size());
    e.translations.push_back({c, 1.0});
    std::fill(e.proto_pose.begin(), e.proto_pose.end(), 1.0 / num_proto);
    return e;
  }
  std::vector<Eigen::Vector4d> rotation_votes;
  std::vector<Eigen::Vector3d> translation_votes;
  for (long i = 0; i < data.size(); ++i) {
    for (const auto& dag : p->rotation) {
      const QuaternionStats& s = dag.Leaf(data, i);
      if (s.Count() <= 0) continue;
      const Eigen::Quaterniond q = s.Mean();
      rotation_votes.emplace_back(q.w(), q.x(), q.y(), q.z());
    }
    for (const auto& dag : p->offset) {
      const VectorStats<3>& s = dag.Leaf(data, i);
      if (s.Count() <= 0) continue;
      translation_votes.push_back(points[i] + s.Mean());
    }
    AccumulateLeaves(p->proto, data, i, &e.proto_pose);
  }
  NormalizeDistribution(&e.proto_pose);
  e.rotations = MeanShiftModes<4>(rotation_votes, sampling.rotation_bandwidth);
  for (auto& m : e.rotations) {
    const Eigen::Vector4d v = m.value.normalized();
    m.value = to_camera(Eigen::Quaterniond(v[0], v[1], v[2], v[3]));
  }
  e.translations =
      MeanShiftModes<3>(translation_votes, sampling.translation_bandwidth);
  if (e.rotations.empty()) e.rotations.push_back({to_camera(bins_[bin]), 1.0});
  if (e.translations.empty()) {
    e.translations.push_back({Eigen::Vector3d::Zero(), 1.0});
  }
  return e;
}

PoseDistribution ReinitModel::Infer(const DepthImage& roi,
                                    const CameraIntrinsics& camera,
                                    uint64_t seed,
                                    const ReinitAblation& ablation,
                                    int num_threads) const {
  HT_CHECK(layer1.has_value(), "reinitializer: the model has no layer 1");
  HT_CHECK(roi.width() == roi_size_ && roi.height() == roi_size_,
           "reinitializer: RoI is ", roi.width(), "x", roi.height(),
           ", the model expects ", roi_size_, "x", roi_size_);
  Rng rng(seed);
  PoseDistribution d;
  d.layer1 = layer1->Predict(roi, float(camera.fx), z_bg_, rng);
  std::vector<int> order(d.layer1.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return d.layer1[a] > d.layer1[b]; });
  const int top = std::min<int>(sampling.top_bins, int(order.size()));
  d.ablation = ablation;
  if (ablation.random_bins) {
    // L1 ablated: distinct bins uniformly at random (partial shuffle).
    std::iota(order.begin(), order.end(), 0);
    for (int k = 0; k < top; ++k) {
      std::swap(order[k], order[k + rng.UniformInt(int(order.size()) - k)]);
    }
  }
  double mass = 0.0;
  for (int k = 0; k < top; ++k) mass += d.layer1[order[k]];
  const std::vector<PixelData::Pixel> pixels =
      SampleForegroundPixels(roi, 0, layer2_pixels.test_pixels, z_bg_, rng);
  // The bins' estimates are independent of each other.
  d.bins.resize(top);
  ParallelFor(0, top, num_threads, [&](long k, int) {
    BinEstimate e = EstimateBin(order[k], roi, camera, pixels);
    e.probability = mass > 0 && !ablation.random_bins
                        ? d.layer1[order[k]] / mass
                        : 1.0 / top;
    d.bins[k] = std::move(e);
  });
  d.view = FrameRotation(rotation_frame, camera);
  long n = 0;
  for (int y = 0; y < roi.height(); ++y) {
    for (int x = 0; x < roi.width(); ++x) {
      if (!(roi(x, y) < z_bg_)) continue;
      d.centroid += camera.BackProject(x, y, roi(x, y));
      ++n;
    }
  }
  if (n > 0) d.centroid /= double(n);
  return d;
}

BinEstimate ReinitModel::EstimateBin(int bin, const DepthImage& roi,
                                     const CameraIntrinsics& camera,
                                     uint64_t seed) const {
  HT_CHECK(bin >= 0 && bin < bins_.size(), "reinitializer: no bin ", bin);
  Rng rng(seed, 1);
  const auto pixels =
      SampleForegroundPixels(roi, 0, layer2_pixels.test_pixels, z_bg_, rng);
  BinEstimate e = EstimateBin(bin, roi, camera, pixels);
  e.probability = 1.0;
  return e;
}

Eigen::VectorXd ReinitModel::Sample(const PoseDistribution& distribution,
                                    const Skeleton& skeleton,
                                    const JointLimits& limits, Rng& rng,
                                    int* bin, int* proto_pose) const {
  return SamplePose(distribution, bins_, proto_poses_, sampling, skeleton,
                    limits, rng, bin, proto_pose);
}

}  // namespace handtrack
