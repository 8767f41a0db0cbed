#pragma once

#include <Eigen/Core>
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
#include "handtrack/reinit/layer1.h"
#include "handtrack/reinit/layer2.h"
#include "handtrack/reinit/pose_distribution.h"
#include "handtrack/reinit/predictors.h"
#include "handtrack/reinit/rotation_frame.h"
#include "handtrack/reinit/segmenter.h"

namespace handtrack {

class Rng;

// The paper's two-layer reinitializer (docs/reinitializer.md), the runtime
// half: layer 1 predicts a distribution over the 128 global rotation bins
// from the RoI; for each bin, layer 2 holds a rotation-refinement jungle, an
// offset-translation jungle and a proto-pose jungle, trained only on that
// bin's images. Inference evaluates layer 2 for the top bins and yields a
// hierarchical pose distribution to draw full pose vectors from. Training
// lives in handtrack/train/.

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
  // back-projection). Deterministic for a seed, whatever `num_threads` (the
  // top bins' layer-2 estimates run on up to that many; 0 = all cores).
  // `ablation` replaces parts by random sampling (Fig. 9 a).
  PoseDistribution Infer(const DepthImage& roi, const CameraIntrinsics& camera,
                         uint64_t seed, const ReinitAblation& ablation = {},
                         int num_threads = 1) const;
  // Layer 2's estimate for a given bin (e.g. the true one, to evaluate layer
  // 2 alone).
  BinEstimate EstimateBin(int bin, const DepthImage& roi,
                          const CameraIntrinsics& camera, uint64_t seed) const;
  // Draws a full pose vector: SamplePose with this model's bins,
  // proto-poses and sampling options.
  Eigen::VectorXd Sample(const PoseDistribution& distribution,
                         const Skeleton& skeleton, const JointLimits& limits,
                         Rng& rng, int* bin = nullptr,
                         int* proto_pose = nullptr) const;

  void Save(const std::filesystem::path& path) const;
  // Throws naming the file on a wrong format or version, damaged content
  // or parts inconsistent with each other.
  static ReinitModel Load(const std::filesystem::path& path);
  // Joins parts made from one generator stream (the same training set, or
  // sets of one generator configuration and seed that differ only in their
  // sample count, e.g. layer 1 on 500k samples and layer 2 on the first
  // 100k of them): the first part that has a
  // piece provides it; bins covered twice are an error. With `replace`, a
  // later part's segmenter, layer 1 or layer-2 bins replace an earlier
  // part's instead (with that stage's configuration), so that one stage of
  // a complete model can be swapped; everything else is checked as without.
  static ReinitModel Merge(const std::vector<ReinitModel>& parts,
                           const std::vector<std::string>& names,
                           bool replace = false);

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
