#pragma once

#include <string>
#include <vector>

#include "handtrack/reinit/reinit_model.h"
#include "handtrack/train/reinit_data.h"

namespace handtrack {

// Wrist-depth bands (metres) of the per-depth layer-1 accuracy:
// [0, 1), [1, 2), [2, 3), [3, inf).
inline constexpr double kWristDepthBands[] = {0.0, 1.0, 2.0, 3.0, 1e9};
inline constexpr int kNumWristDepthBands = 4;

struct ReinitEvalOptions {
  // Best-of-K: K poses drawn per frame; a frame counts when one of them has
  // its rotation within max_angle_deg degrees and its wrist within max_dist
  // metres of the truth.
  int samples = 100;
  double max_angle_deg = 30;
  double max_dist = 0.05;
  int threads = 0;          // accuracy pass workers (0 = all cores)
  int timing_frames = 300;  // frames timed on one thread
  // Overrides of the model's settings (ApplyReinitEvalOverrides): test
  // pixels per RoI of per-pixel models (0 = the model's); sampling noise
  // (negative = the model's); layer-2 bins per RoI (0 = the model's).
  int test_pixels = 0;
  double rotation_noise_deg = -1;
  double translation_noise = -1;
  int top_bins = 0;
};

// The paper's Table 2 and its layer-2 experiments for one model.
struct ReinitEvalResult {
  std::string model;  // layer-1 kind: ferns, forest, jungle or cnn
  int count = 0, depth = 0, width = 0;
  double memory_mb = 0;
  double top1 = 0, top5 = 0;                // shares of frames, layer-1 bin
  double train_s = -1, train_peak_mb = -1;  // from the model; -1 unknown
  double layer1_ms = 0;                     // mean, one thread
  std::vector<double> top1_by_depth;        // per kWristDepthBands band
  std::vector<long> frames_by_depth;
  // Layer 2 (zero unless has_layer2): median errors of the top-1 bin's and
  // of the true bin's best estimate, proto-pose accuracy, best-of-K share,
  // inference and per-draw times.
  bool has_layer2 = false;
  double rot_err_deg = 0, trans_err_cm = 0, proto_acc = 0;
  double oracle_rot_err_deg = 0, oracle_trans_err_cm = 0, oracle_proto_acc = 0;
  double best_of_k = 0;
  double infer_ms = 0, draw_us = 0;
};

// Applies the options' overrides of test pixels and sampling to `model`.
void ApplyReinitEvalOverrides(const ReinitEvalOptions& options,
                              ReinitModel* model);

// Evaluates `model` (which must have layer 1 and match the RoI size of
// `data`, a set read in the model's rotation frame) on every sample of
// `data`. Frame i is evaluated with a seed drawn from (12345, i), so the
// accuracies do not depend on options.threads.
ReinitEvalResult EvaluateReinit(const ReinitModel& model,
                                const ReinitData& data,
                                const ReinitEvalOptions& options);

}  // namespace handtrack
