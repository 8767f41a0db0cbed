#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "handtrack/geometry/camera.h"
#include "handtrack/geometry/rotation_bins.h"
#include "handtrack/hand/joint_limits.h"
#include "handtrack/hand/proto_pose.h"
#include "handtrack/hand/skeleton.h"
#include "handtrack/image/image.h"
#include "handtrack/learn/depth_feature.h"
#include "handtrack/learn/ferns.h"
#include "handtrack/learn/forest.h"
#include "handtrack/learn/jungle.h"
#include "handtrack/learn/regression_stats.h"
#include "handtrack/track/segmenter.h"
#include "handtrack/util/logging.h"

namespace handtrack {

class Rng;
struct TrainingSample;
struct TrainingSetInfo;

// The paper's two-layer reinitializer (docs/reinitializer.md). Layer 1
// predicts a distribution over the 128 global rotation bins from the RoI;
// for each bin, layer 2 holds a rotation-refinement jungle, an
// offset-translation jungle and a proto-pose jungle, trained only on that
// bin's images. Inference evaluates layer 2 for the top bins and yields a
// hierarchical pose distribution to draw full pose vectors from.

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

// Training or test RoIs with their targets (structure of arrays: a 100k
// set holds 1.6 GB of RoI depth, which is never copied).
struct ReinitData {
  std::vector<DepthImage> rois;           // S x S metres, z_bg where empty
  std::vector<CameraIntrinsics> cameras;  // full camera cropped to the box
  std::vector<int> bins;                  // nearest rotation bin, in `frame`
  std::vector<Eigen::Quaterniond> rotations;         // in `frame`
  std::vector<Eigen::Quaterniond> camera_rotations;  // in the camera frame
  std::vector<Eigen::Vector3d> wrists;  // global translation, metres
  std::vector<int> proto_poses;
  float z_bg = 10.0f;
  RotationFrame frame = RotationFrame::kView;

  long size() const { return long(rois.size()); }
  // Appends a training-set sample (its RoI camera is `info.camera` cropped to
  // the sample's box); `bins` are the set's rotation bins.
  void Add(const TrainingSetInfo& info, const RotationBins& bins,
           const TrainingSample& sample);
  // Appends `copies` - 1 turned copies of every RoI (turns by k * 360 /
  // copies degrees about the RoI centre, k = 1 .. copies - 1; copies must be
  // 1, 2 or 4, so that pixels map exactly). A turn of the image is a turn of
  // the hand about the RoI's viewing ray, so the copies' rotations and bins
  // follow (view frame only; the wrist turns about the same ray). The
  // paper trains on its 100k renders as they are; this is an option
  // (docs/reinitializer.md).
  void AddTurnedCopies(int copies, const RotationBins& bins);
  // Reads samples [first, first + count) of a training set (count < 0: to the
  // end), with progress.
  static ReinitData Read(const std::filesystem::path& path, RotationFrame frame,
                         long first = 0, long count = -1,
                         const ProgressFn& progress = nullptr);
};

// Pixel sampling of the per-pixel predictors.
struct PixelSampling {
  int train_pixels = 64;         // random foreground pixels per training image
  int test_pixels = 64;          // per RoI at inference
  float feature_radius = 0.12f;  // offsets within +-radius metres
  std::string Validate() const;
};

// Random foreground pixels of `roi` (with replacement; none if the RoI
// has no foreground).
std::vector<PixelData::Pixel> SampleForegroundPixels(const DepthImage& roi,
                                                     int image, int count,
                                                     float z_bg, Rng& rng);

using PixelClassJungle = Jungle<DepthPairFeature, ClassHistogram>;
using PixelClassForest = Forest<DepthPairFeature, ClassHistogram>;
using RotationJungle = Jungle<DepthPairFeature, QuaternionStats>;
using OffsetJungle = Jungle<DepthPairFeature, VectorStats<3>>;

// ---- Layer 1 -------------------------------------------------------------

struct Layer1Options {
  std::string model = "ferns";  // ferns | forest | jungle
  FernOptions ferns;
  ForestOptions forest;
  JungleOptions jungle;
  PixelSampling pixels;
  uint64_t seed = 1;  // pixel sampling
  int num_threads = 0;
  Layer1Options();  // the paper's best settings per model
  std::string Validate() const;
};

class Layer1Classifier {
 public:
  static Layer1Classifier Train(const ReinitData& data, int num_bins,
                                const Layer1Options& options,
                                const ProgressFn& progress = nullptr);
  // Distribution over the bins (sums to 1). Per-pixel models average the
  // leaf distributions of test_pixels random foreground pixels drawn with
  // `rng`; an RoI without foreground gives the uniform distribution.
  std::vector<double> Predict(const DepthImage& roi, float focal, float z_bg,
                              Rng& rng) const;

  const std::string& model() const { return model_; }
  int num_bins() const { return num_bins_; }
  size_t MemoryBytes() const;
  // Depth of the deepest tree / DAG, count of trees / DAGs / ferns and the
  // widest DAG level (jungles), for reports.
  int Depth() const;
  int Count() const;
  int Width() const;
  const PixelSampling& pixels() const { return pixels_; }
  void set_test_pixels(int n) { pixels_.test_pixels = n; }

  // Compact storage (float32 tables; ferns 16-bit), see forest_io.h.
  void Compact();

 private:
  friend class ReinitModel;
  std::string model_ = "ferns";
  int num_bins_ = 0;
  PixelSampling pixels_;
  FernEnsemble ferns_;
  PixelClassForest forest_;
  PixelClassJungle jungle_;
};

// ---- Layer 2 -------------------------------------------------------------

struct Layer2Options {
  JungleOptions jungle;  // shared by the three predictors of a bin
  PixelSampling pixels;
  uint64_t seed = 1;
  int num_threads = 0;  // bins train in parallel
  Layer2Options();
  std::string Validate() const;
};

struct BinPredictors {
  RotationJungle rotation;  // quaternions aligned with the bin's centre
  OffsetJungle offset;      // metres, pixel -> wrist
  PixelClassJungle proto;   // proto-pose classes
  long num_examples = 0;    // training images of the bin
  size_t MemoryBytes() const;
};

// Trains the predictors of `bin` on the examples whose bin it is; nullopt if
// it has none.
std::optional<BinPredictors> TrainBin(const ReinitData& data, int bin,
                                      const Eigen::Quaterniond& bin_centre,
                                      int num_proto_poses,
                                      const Layer2Options& options);

// A weighted mode of a distribution (mean-shift over pixel votes).
template <int D>
struct Mode {
  Eigen::Matrix<double, D, 1> value;
  double weight = 0.0;  // share of the votes
};

// Mean-shift with a Gaussian kernel of `bandwidth`, started from up to 16
// votes spread over the list; modes closer than bandwidth / 2 are merged.
// A mode's weight is the share of starts that reached it; modes come sorted
// by weight.
template <int D>
std::vector<Mode<D>> MeanShiftModes(
    const std::vector<Eigen::Matrix<double, D, 1>>& votes, double bandwidth,
    int max_modes = 8);

// Layer 2's estimate for one bin.
struct BinEstimate {
  int bin = 0;
  double probability = 0.0;           // layer 1's, renormalized over the top
  std::vector<Mode<4>> rotations;     // unit quaternions (w, x, y, z)
  std::vector<Mode<3>> translations;  // wrist positions, camera frame
  std::vector<double> proto_pose;     // distribution over proto-poses
  bool trained = true;                // false: the bin had no training data
  Eigen::Quaterniond BestRotation() const;
  Eigen::Vector3d BestTranslation() const;
  int BestProtoPose() const;
};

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
};

// The hierarchical pose distribution of one RoI.
struct PoseDistribution {
  std::vector<double> layer1;     // over all bins
  std::vector<BinEstimate> bins;  // the top bins, most likely first
  ReinitAblation ablation;        // how Sample draws from it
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
};

// ---- The model -------------------------------------------------------------

// Everything the runtime needs, in one versioned HDF5 file (format
// "handtrack.reinitializer", docs/formats.md). Stages of training write
// partial files of the same format (a segmenter, layer 1, a slice of layer-2
// bins); Merge joins them.
class ReinitModel {
 public:
  ReinitModel() = default;
  ReinitModel(RotationBins bins, std::vector<ProtoPose> proto_poses,
              int roi_size, float z_bg, std::string config_json);

  // Parts.
  std::optional<SegmenterForest> segmenter;
  SegmenterOptions segmenter_options;  // pixel sampling used in training
  std::optional<Layer1Classifier> layer1;
  std::vector<std::optional<BinPredictors>> layer2;  // per bin
  std::vector<bool> layer2_done;  // bins this file covers (may lack data)
  PixelSampling layer2_pixels;
  SamplingOptions sampling;
  RotationFrame rotation_frame = RotationFrame::kView;

  const RotationBins& bins() const { return bins_; }
  const std::vector<ProtoPose>& proto_poses() const { return proto_poses_; }
  int roi_size() const { return roi_size_; }
  float background_depth() const { return z_bg_; }
  const std::string& config_json() const { return config_json_; }
  void set_config_json(std::string json) { config_json_ = std::move(json); }

  // True when the segmenter, layer 1 and every bin are present.
  bool Complete() const;
  // What is missing, for error messages ("" when complete).
  std::string Missing() const;
  size_t MemoryBytes() const;

  // Inference on one RoI (its camera gives the per-pixel focal length and
  // back-projection). Deterministic for a seed. `ablation` replaces parts
  // by random sampling (Fig. 9 a).
  PoseDistribution Infer(const DepthImage& roi, const CameraIntrinsics& camera,
                         uint64_t seed,
                         const ReinitAblation& ablation = {}) const;
  // Layer 2's estimate for a given bin (e.g. the true one, to evaluate layer
  // 2 alone).
  BinEstimate EstimateBin(int bin, const DepthImage& roi,
                          const CameraIntrinsics& camera, uint64_t seed) const;
  // Draws full pose vectors (PoseLayout::Hand()): a bin by probability, a
  // rotation and translation mode by weight plus noise, a proto-pose, then
  // wrist angles within their limits and fingers from the proto-pose rules
  // (or, for the distribution's ablations, random parts instead). `bin` and
  // `proto_pose`, when given, receive the drawn bin and proto-pose.
  Eigen::VectorXd Sample(const PoseDistribution& distribution,
                         const Skeleton& skeleton, const JointLimits& limits,
                         Rng& rng, int* bin = nullptr,
                         int* proto_pose = nullptr) const;

  void Save(const std::filesystem::path& path) const;
  // Throws naming the file on a wrong format or version, damaged content
  // or parts inconsistent with each other.
  static ReinitModel Load(const std::filesystem::path& path);
  // Joins parts made from the same training set: the first part that has a
  // piece provides it; bins covered twice are an error.
  static ReinitModel Merge(const std::vector<ReinitModel>& parts,
                           const std::vector<std::string>& names);

 private:
  BinEstimate EstimateBin(int bin, const DepthImage& roi,
                          const CameraIntrinsics& camera,
                          const std::vector<PixelData::Pixel>& pixels) const;

  RotationBins bins_ = RotationBins::Default();
  std::vector<ProtoPose> proto_poses_;
  int roi_size_ = 64;
  float z_bg_ = 10.0f;
  std::string config_json_;
};

inline constexpr char kReinitFormat[] = "handtrack.reinitializer";
inline constexpr int kReinitVersion = 1;

}  // namespace handtrack
