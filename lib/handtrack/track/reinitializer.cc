#include "handtrack/track/reinitializer.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numeric>

#include "handtrack/dataset/training_set.h"
#include "handtrack/geometry/rotation.h"
#include "handtrack/hand/pose_layout.h"
#include "handtrack/learn/forest_io.h"
#include "handtrack/util/error.h"
#include "handtrack/util/parallel.h"
#include "handtrack/util/random.h"

namespace handtrack {

// ---- Data ------------------------------------------------------------------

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

void ReinitData::Add(const TrainingSetInfo& info, const RotationBins& bin_set,
                     const TrainingSample& s) {
  const int size = info.roi_size;
  HT_CHECK(s.roi_depth.width() == size && s.roi_depth.height() == size,
           "reinitializer data: RoI is not ", size, "x", size);
  rois.push_back(s.roi_depth);
  cameras.push_back(info.camera.Crop(s.box, size, size));
  const Eigen::Quaterniond q = PoseLayout::Rotation(s.theta).normalized();
  camera_rotations.push_back(q);
  const Eigen::Quaterniond r =
      (FrameRotation(frame, cameras.back()).conjugate() * q).normalized();
  rotations.push_back(r);
  bins.push_back(frame == RotationFrame::kCamera ? s.rotation_bin
                                                 : bin_set.Nearest(r));
  wrists.push_back(PoseLayout::Translation(s.theta));
  proto_poses.push_back(s.proto_pose);
  z_bg = info.background_depth;
}

ReinitData ReinitData::Read(const std::filesystem::path& path,
                            RotationFrame frame, long first, long count,
                            const ProgressFn& progress) {
  TrainingSetReader reader(path);
  const TrainingSetInfo& info = reader.info();
  if (count < 0) count = info.count - first;
  HT_CHECK(first >= 0 && count >= 0 && first + count <= info.count,
           path.string(), ": samples [", first, ", ", first + count,
           ") outside the set's ", info.count);
  std::vector<Eigen::Quaterniond> qs;
  for (const auto& q : info.rotation_bins)
    qs.emplace_back(q[0], q[1], q[2], q[3]);
  const RotationBins bin_set(qs);
  ReinitData data;
  data.frame = frame;
  data.z_bg = info.background_depth;
  data.rois.reserve(count);
  constexpr long kBatch = 2048;
  for (long b = 0; b < count; b += kBatch) {
    const long n = std::min(kBatch, count - b);
    for (const TrainingSample& s : reader.Read(first + b, n)) {
      data.Add(info, bin_set, s);
    }
    if (progress) progress(b + n, count);
  }
  return data;
}

void ReinitData::AddTurnedCopies(int copies, const RotationBins& bin_set) {
  HT_CHECK(copies == 1 || copies == 2 || copies == 4,
           "turned copies must be 1, 2 or 4, got ", copies);
  HT_CHECK(frame == RotationFrame::kView,
           "turned copies need rotations in the view frame");
  const long n = size();
  for (int k = 1; k < copies; ++k) {
    const int quarter = k * 4 / copies;  // quarter turns
    const double angle = quarter * M_PI / 2;
    const Eigen::Quaterniond turn(
        Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()));
    for (long i = 0; i < n; ++i) {
      const DepthImage& src = rois[i];
      const int s = src.width();
      DepthImage out(s, s);
      for (int y = 0; y < s; ++y) {
        for (int x = 0; x < s; ++x) {
          // Pixel (x, y) of the turned image shows the source at the
          // inverse turn about the centre: (x, y) -> (y, s - 1 - x) per
          // quarter.
          int u = x, v = y;
          for (int q = 0; q < quarter; ++q) {
            const int nu = v, nv = s - 1 - u;
            u = nu;
            v = nv;
          }
          out(x, y) = src(u, v);
        }
      }
      const Eigen::Quaterniond view = FrameRotation(frame, cameras[i]);
      rois.push_back(std::move(out));
      cameras.push_back(cameras[i]);
      const Eigen::Quaterniond r = (turn * rotations[i]).normalized();
      rotations.push_back(r);
      camera_rotations.push_back((view * r).normalized());
      bins.push_back(bin_set.Nearest(r));
      wrists.push_back(view * (turn * (view.conjugate() * wrists[i])));
      proto_poses.push_back(proto_poses[i]);
    }
  }
}

std::string PixelSampling::Validate() const {
  if (train_pixels < 1 || test_pixels < 1) {
    return "pixels per image must be >= 1";
  }
  if (!(feature_radius > 0)) return "feature_radius must be positive";
  return "";
}

std::vector<PixelData::Pixel> SampleForegroundPixels(const DepthImage& roi,
                                                     int image, int count,
                                                     float z_bg, Rng& rng) {
  std::vector<PixelData::Pixel> foreground;
  for (int y = 0; y < roi.height(); ++y) {
    for (int x = 0; x < roi.width(); ++x) {
      if (roi(x, y) < z_bg) foreground.push_back({image, x, y});
    }
  }
  std::vector<PixelData::Pixel> out;
  if (foreground.empty()) return out;
  out.reserve(count);
  for (int k = 0; k < count; ++k) {
    out.push_back(foreground[rng.UniformInt(int(foreground.size()))]);
  }
  return out;
}

namespace {

std::vector<float> Focals(const ReinitData& data) {
  std::vector<float> focal(data.size());
  for (long i = 0; i < data.size(); ++i) focal[i] = float(data.cameras[i].fx);
  return focal;
}

// Averages the normalized leaf histograms of a per-pixel model.
template <typename Model>
void AccumulateLeaves(const Model& model, const PixelData& data, long i,
                      std::vector<double>* sum) {
  for (const auto& member : model) {
    const ClassHistogram& h = member.Leaf(data, i);
    if (h.total <= 0) continue;
    for (size_t c = 0; c < h.counts.size(); ++c) {
      (*sum)[c] += h.counts[c] / h.total;
    }
  }
}

void Normalize(std::vector<double>* p) {
  const double total = std::accumulate(p->begin(), p->end(), 0.0);
  if (total > 0) {
    for (double& v : *p) v /= total;
  } else {
    std::fill(p->begin(), p->end(), 1.0 / double(p->size()));
  }
}

template <typename Model>
int MaxDagWidth(const Model& jungle) {
  int width = 0;
  for (const auto& dag : jungle) {
    for (const auto& level : dag.levels)
      width = std::max(width, int(level.size()));
  }
  return width;
}

template <typename Model>
int MaxDagDepth(const Model& jungle) {
  int depth = 0;
  for (const auto& dag : jungle)
    depth = std::max(depth, int(dag.levels.size()) - 1);
  return depth;
}

// Bytes of a compact (float32) model: a row per node with its feature,
// threshold and children, plus the statistics of leaves.
template <typename Stats, typename Nodes>
size_t CompactNodeBytes(const Nodes& nodes, int stats_width) {
  size_t bytes = 0;
  for (const auto& node : nodes) {
    bytes += (3 + 4) * sizeof(float);
    if (node.left < 0) bytes += size_t(stats_width) * sizeof(float);
  }
  return bytes;
}

template <typename Feature, typename Stats>
size_t JungleBytes(const Jungle<Feature, Stats>& jungle, int stats_width) {
  size_t bytes = 0;
  for (const auto& dag : jungle) {
    for (const auto& level : dag.levels) {
      bytes += CompactNodeBytes<Stats>(level, stats_width);
    }
  }
  return bytes;
}

}  // namespace

// ---- Layer 1 ---------------------------------------------------------------

Layer1Options::Layer1Options() {
  // The paper's best settings (Table 2): 50 ferns of 13 bits, one tree of
  // depth 22, 3 jungles of width 2048 and depth 45.
  ferns.num_ferns = 50;
  ferns.bits = 13;
  forest.num_trees = 1;
  forest.max_depth = 22;
  jungle.num_dags = 3;
  jungle.max_width = 2048;
  jungle.max_depth = 45;
}

std::string Layer1Options::Validate() const {
  if (model != "ferns" && model != "forest" && model != "jungle") {
    return "layer-1 model must be ferns, forest or jungle, got '" + model + "'";
  }
  if (num_threads < 0) return "num_threads must be >= 0";
  if (model == "ferns") return ferns.Validate();
  const std::string p = pixels.Validate();
  if (!p.empty()) return p;
  return model == "forest" ? forest.Validate() : jungle.Validate();
}

Layer1Classifier Layer1Classifier::Train(const ReinitData& data, int num_bins,
                                         const Layer1Options& options,
                                         const ProgressFn& progress) {
  const std::string problem = options.Validate();
  HT_CHECK(problem.empty(), "layer-1 options: ", problem);
  HT_CHECK(data.size() > 0, "layer-1 training: no training images");
  for (int b : data.bins) {
    HT_CHECK(b >= 0 && b < num_bins, "layer-1 training: rotation bin ", b,
             " outside [0, ", num_bins, ")");
  }
  Layer1Classifier c;
  c.model_ = options.model;
  c.num_bins_ = num_bins;
  c.pixels_ = options.pixels;
  if (options.model == "ferns") {
    FernOptions fo = options.ferns;
    fo.roi_size = data.rois[0].width();
    fo.num_threads = options.num_threads;
    c.ferns_ =
        FernEnsemble::Train(data.rois, data.bins, num_bins, data.z_bg, fo);
    if (progress) progress(1, 1);
    return c;
  }
  PixelData pixels(&data.rois, Focals(data), data.z_bg);
  std::vector<int> labels;
  for (long i = 0; i < data.size(); ++i) {
    Rng rng(options.seed, uint64_t(i));
    for (const auto& p :
         SampleForegroundPixels(data.rois[i], int(i),
                                options.pixels.train_pixels, data.z_bg, rng)) {
      pixels.Add(p);
      labels.push_back(data.bins[i]);
    }
  }
  HT_CHECK(pixels.size() > 0, "layer-1 training: no foreground pixels");
  const float radius = options.pixels.feature_radius;
  auto make = [num_bins] { return ClassHistogram(num_bins); };
  auto add = [&](ClassHistogram& h, long i) { h.Add(labels[i]); };
  auto feature = [radius](Rng& rng) {
    return DepthPairFeature::Random(radius, rng);
  };
  if (options.model == "forest") {
    ForestOptions fo = options.forest;
    fo.num_threads = options.num_threads;
    c.forest_ = TrainForest<DepthPairFeature, ClassHistogram>(
        pixels, fo, make, add, feature, progress);
  } else {
    JungleOptions jo = options.jungle;
    jo.num_threads = options.num_threads;
    c.jungle_ = TrainJungle<DepthPairFeature, ClassHistogram>(
        pixels, jo, make, add, feature, progress);
  }
  return c;
}

std::vector<double> Layer1Classifier::Predict(const DepthImage& roi,
                                              float focal, float z_bg,
                                              Rng& rng) const {
  std::vector<double> p(num_bins_, 0.0);
  if (model_ == "ferns") {
    const std::vector<float> f = ferns_.Probabilities(roi, z_bg);
    for (int b = 0; b < num_bins_; ++b) p[b] = f[b];
    return p;
  }
  const std::vector<DepthImage> one = {roi};
  PixelData data(&one, {focal}, z_bg);
  for (const auto& px :
       SampleForegroundPixels(roi, 0, pixels_.test_pixels, z_bg, rng)) {
    data.Add(px);
  }
  for (long i = 0; i < data.size(); ++i) {
    if (model_ == "forest") {
      AccumulateLeaves(forest_, data, i, &p);
    } else {
      AccumulateLeaves(jungle_, data, i, &p);
    }
  }
  Normalize(&p);
  return p;
}

size_t Layer1Classifier::MemoryBytes() const {
  if (model_ == "ferns") return ferns_.MemoryBytes() / 2;  // 16-bit tables
  if (model_ == "forest") {
    size_t bytes = 0;
    for (const auto& tree : forest_) {
      bytes += CompactNodeBytes<ClassHistogram>(tree.nodes, num_bins_);
    }
    return bytes;
  }
  return JungleBytes(jungle_, num_bins_);
}

int Layer1Classifier::Depth() const {
  if (model_ == "ferns") return ferns_.options().bits;
  if (model_ == "forest") {
    int d = 0;
    for (const auto& tree : forest_) d = std::max(d, tree.Depth());
    return d;
  }
  return MaxDagDepth(jungle_);
}

int Layer1Classifier::Count() const {
  if (model_ == "ferns") return ferns_.options().num_ferns;
  return model_ == "forest" ? int(forest_.size()) : int(jungle_.size());
}

int Layer1Classifier::Width() const {
  return model_ == "jungle" ? MaxDagWidth(jungle_) : 0;
}

void Layer1Classifier::Compact() {
  if (model_ == "forest") handtrack::Compact(&forest_);
  if (model_ == "jungle") handtrack::Compact(&jungle_);
}

// ---- Layer 2 ---------------------------------------------------------------

Layer2Options::Layer2Options() {
  // Smaller than the paper's width 256 / depth 30 so that 128 x 3 jungles
  // fit the ~30 MB budget (docs/reinitializer.md).
  jungle.num_dags = 1;
  jungle.max_width = 128;
  jungle.max_depth = 20;
}

std::string Layer2Options::Validate() const {
  if (num_threads < 0) return "num_threads must be >= 0";
  const std::string p = pixels.Validate();
  return p.empty() ? jungle.Validate() : p;
}

size_t BinPredictors::MemoryBytes() const {
  return JungleBytes(rotation, 10) + JungleBytes(offset, 5) +
         JungleBytes(proto,
                     proto.empty() || proto[0].levels.empty()
                         ? 0
                         : int(proto[0].levels[0][0].stats.counts.size()));
}

std::optional<BinPredictors> TrainBin(const ReinitData& data, int bin,
                                      const Eigen::Quaterniond& bin_centre,
                                      int num_proto_poses,
                                      const Layer2Options& options) {
  const std::string problem = options.Validate();
  HT_CHECK(problem.empty(), "layer-2 options: ", problem);
  PixelData pixels(&data.rois, Focals(data), data.z_bg);
  std::vector<long> image_of;  // per pixel item
  long images = 0;
  for (long i = 0; i < data.size(); ++i) {
    if (data.bins[i] != bin) continue;
    ++images;
    Rng rng(MixSeed(options.seed, uint64_t(bin)), uint64_t(i));
    for (const auto& p :
         SampleForegroundPixels(data.rois[i], int(i),
                                options.pixels.train_pixels, data.z_bg, rng)) {
      pixels.Add(p);
      image_of.push_back(i);
    }
  }
  if (pixels.size() == 0) return std::nullopt;
  // Targets per pixel item.
  std::vector<Eigen::Vector3d> offsets(pixels.size());
  for (long k = 0; k < pixels.size(); ++k) {
    const auto& p = pixels.pixel(k);
    const long i = image_of[k];
    const Eigen::Vector3d point =
        data.cameras[i].BackProject(p.x, p.y, data.rois[i](p.x, p.y));
    offsets[k] = data.wrists[i] - point;
  }
  const float radius = options.pixels.feature_radius;
  auto feature = [radius](Rng& rng) {
    return DepthPairFeature::Random(radius, rng);
  };
  BinPredictors out;
  out.num_examples = images;
  JungleOptions jo = options.jungle;
  jo.num_threads = 1;  // bins train in parallel
  jo.seed = MixSeed(MixSeed(options.jungle.seed, uint64_t(bin)), 1);
  out.rotation = TrainJungle<DepthPairFeature, QuaternionStats>(
      pixels, jo, [&] { return QuaternionStats(bin_centre); },
      [&](QuaternionStats& s, long k) { s.Add(data.rotations[image_of[k]]); },
      feature);
  jo.seed = MixSeed(MixSeed(options.jungle.seed, uint64_t(bin)), 2);
  out.offset = TrainJungle<DepthPairFeature, VectorStats<3>>(
      pixels, jo, [] { return VectorStats<3>(); },
      [&](VectorStats<3>& s, long k) { s.Add(offsets[k]); }, feature);
  jo.seed = MixSeed(MixSeed(options.jungle.seed, uint64_t(bin)), 3);
  out.proto = TrainJungle<DepthPairFeature, ClassHistogram>(
      pixels, jo, [num_proto_poses] { return ClassHistogram(num_proto_poses); },
      [&](ClassHistogram& h, long k) { h.Add(data.proto_poses[image_of[k]]); },
      feature);
  Compact(&out.rotation);
  Compact(&out.offset);
  Compact(&out.proto);
  return out;
}

template <int D>
std::vector<Mode<D>> MeanShiftModes(
    const std::vector<Eigen::Matrix<double, D, 1>>& votes, double bandwidth,
    int max_modes) {
  using Vec = Eigen::Matrix<double, D, 1>;
  std::vector<Mode<D>> modes;
  if (votes.empty()) return modes;
  const double inv = 1.0 / (2.0 * bandwidth * bandwidth);
  // Seeds: up to 16 votes spread over the list (votes come in pixel order,
  // which is random), so that a query stays cheap.
  const size_t stride = std::max<size_t>(1, votes.size() / 16);
  for (size_t s = 0; s < votes.size(); s += stride) {
    Vec x = votes[s];
    for (int it = 0; it < 15; ++it) {
      Vec sum = Vec::Zero();
      double w = 0.0;
      for (const Vec& v : votes) {
        const double k = std::exp(-(v - x).squaredNorm() * inv);
        sum += k * v;
        w += k;
      }
      const Vec next = sum / w;
      const double step = (next - x).norm();
      x = next;
      if (step < 1e-4 * bandwidth) break;
    }
    bool merged = false;
    for (auto& m : modes) {
      if ((m.value - x).norm() < 0.5 * bandwidth) {
        m.weight += 1.0;
        merged = true;
        break;
      }
    }
    if (!merged) modes.push_back({x, 1.0});
  }
  std::stable_sort(
      modes.begin(), modes.end(),
      [](const Mode<D>& a, const Mode<D>& b) { return a.weight > b.weight; });
  if (int(modes.size()) > max_modes) modes.resize(max_modes);
  double total = 0.0;
  for (const auto& m : modes) total += m.weight;
  for (auto& m : modes) m.weight /= total;
  return modes;
}

template std::vector<Mode<3>> MeanShiftModes<3>(
    const std::vector<Eigen::Vector3d>&, double, int);
template std::vector<Mode<4>> MeanShiftModes<4>(
    const std::vector<Eigen::Vector4d>&, double, int);

Eigen::Quaterniond BinEstimate::BestRotation() const {
  if (rotations.empty()) return Eigen::Quaterniond::Identity();
  const Eigen::Vector4d v = rotations[0].value.normalized();
  return Eigen::Quaterniond(v[0], v[1], v[2], v[3]);
}

Eigen::Vector3d BinEstimate::BestTranslation() const {
  return translations.empty() ? Eigen::Vector3d::Zero() : translations[0].value;
}

int BinEstimate::BestProtoPose() const {
  return int(std::max_element(proto_pose.begin(), proto_pose.end()) -
             proto_pose.begin());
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

// ---- The model -------------------------------------------------------------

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
      bytes += CompactNodeBytes<ClassHistogram>(tree.nodes, 2);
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
  Normalize(&e.proto_pose);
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

PoseDistribution ReinitModel::Infer(const DepthImage& roi,
                                    const CameraIntrinsics& camera,
                                    uint64_t seed,
                                    const ReinitAblation& ablation) const {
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
  for (int k = 0; k < top; ++k) {
    BinEstimate e = EstimateBin(order[k], roi, camera, pixels);
    e.probability = mass > 0 && !ablation.random_bins
                        ? d.layer1[order[k]] / mass
                        : 1.0 / top;
    d.bins.push_back(std::move(e));
  }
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

Eigen::VectorXd ReinitModel::Sample(const PoseDistribution& distribution,
                                    const Skeleton& skeleton,
                                    const JointLimits& limits, Rng& rng,
                                    int* bin, int* proto_pose) const {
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
    q = bins_[e->bin];
    for (int tries = 0; tries < 1000 * bins_.size(); ++tries) {
      const Eigen::Quaterniond u = UniformRandomRotation(rng);
      if (bins_.Nearest(u) == e->bin) {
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
    proto = rng.UniformInt(int(proto_poses_.size()));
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
  SampleProtoPose(proto_poses_[proto], skeleton, limits, rng, &theta);
  return theta;
}

}  // namespace handtrack
