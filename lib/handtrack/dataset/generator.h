#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "handtrack/dataset/training_set.h"
#include "handtrack/geometry/rotation_bins.h"
#include "handtrack/hand/hand_model.h"
#include "handtrack/hand/pose_prior.h"
#include "handtrack/image/sensor_noise.h"
#include "handtrack/render/depth_renderer.h"
#include "handtrack/util/logging.h"

namespace handtrack {

struct GeneratorOptions {
  long count = 100000;          // samples
  int roi_size = 64;            // S_train: stored RoI tiles are S x S
  uint64_t seed = 1;            // sample i depends only on (seed, i)
  double box_expand_px = 10.0;  // tight hand box grows by U(0, this) per side
  int min_hand_pixels = 30;     // fewer visible hand pixels: redraw the pose
  int max_attempts = 32;        // redraws before giving up on a sample
  int batch_size = 64;          // samples rendered per renderer call
  // With GeneratorInputs::hands: the share of samples rendered with
  // `model` itself instead of a random hand.
  double base_share = 0.0;
  // Also store each sample's full noisy frame (16-bit mm) and part labels,
  // the hand/arm segmenter's training data (large: ~650 kB per sample).
  bool full_frames = false;
  PosePriorOptions prior;

  std::string Validate(int num_proto_poses) const;
};

// Everything a generation run reads.
struct GeneratorInputs {
  HandModel model;
  // Shape-varied data (issue 15, docs/reinitializer.md "Many hands"): when
  // non-empty, sample i is drawn and rendered with hands[ShapeOfSample(seed,
  // i, hands.size(), base_share)] (`model` where that is -1), and its
  // keypoints are that hand's.
  // All must share `model`'s skeleton layout (21 joints).
  std::vector<HandModel> hands;
  CameraIntrinsics camera;
  SensorNoise noise = SensorNoise::None();
  JointLimits limits;
  std::vector<ProtoPose> proto_poses;
  RendererOptions render;  // backend, z_bg, threads
};

struct GeneratorSummary {
  long samples = 0;
  long redraws = 0;  // poses drawn again for too few visible hand pixels
  double seconds = 0.0;
  std::string BriefReport() const;
};

// Which of `num_hands` hands sample `index` of a set made with `seed` uses:
// -1 (the base model) with probability `base_share`, else uniform; depends
// only on (seed, index).
int ShapeOfSample(uint64_t seed, long index, int num_hands,
                  double base_share = 0.0);

// Generates samples [begin, end) in consecutive batches and hands each batch
// to `sink(first_index, samples)` in index order. Per sample: a pose from
// the prior, a full-frame render with part labels, sensor noise, the RoI box
// (tight around the hand's pixels, not the forearm's, each side expanded by
// U(0, box_expand_px), then squared about its centre) and its S x S
// nearest-neighbour resampling, the 21 keypoints, the rotation bin. The
// result for index i depends only on (seed, i): not on threads, batches or
// the range.
GeneratorSummary GenerateSamples(
    const GeneratorInputs& inputs, const GeneratorOptions& options, long begin,
    long end,
    const std::function<void(long first, const std::vector<TrainingSample>&)>&
        sink,
    const ProgressFn& progress = nullptr);

// Which part of the set a run produces: samples [Begin(count), End(count)).
struct Shard {
  int index = 0;  // k in [0, count)
  int count = 1;  // N
  long Begin(long total) const { return total * index / count; }
  long End(long total) const { return total * (index + 1) / count; }
  std::string Validate() const;
};

// Generates shard `shard` of options.count samples into an HDF5 training
// set at `path` (written under a temporary name, renamed when complete).
// `config_json` is stored as the file's effective configuration. The file
// in progress is "<path>.partial", flushed after every batch and kept if
// the run is interrupted; with `resume`, a run continues such a file made
// with the same configuration, giving the file an uninterrupted run gives.
GeneratorSummary GenerateTrainingSet(const GeneratorInputs& inputs,
                                     const GeneratorOptions& options,
                                     const std::string& config_json,
                                     const std::filesystem::path& path,
                                     const ProgressFn& progress = nullptr,
                                     const Shard& shard = Shard(),
                                     bool resume = false);

}  // namespace handtrack
