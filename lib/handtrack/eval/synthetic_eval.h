#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "handtrack/dataset/synthetic_benchmark.h"
#include "handtrack/eval/ablation.h"
#include "handtrack/eval/metrics.h"
#include "handtrack/reinit/reinit_model.h"

namespace handtrack {

// What every variant of a SYNTHETIC run fits.
struct SyntheticEvalInputs {
  std::shared_ptr<const ReinitModel> model;
  HandModel hand;
  CameraIntrinsics camera;
  std::vector<SyntheticFrame> frames;
};

// One variant's results (results.json's "variants" entries).
struct SyntheticVariantResult {
  std::string name;
  long frames = 0;
  int particles = 0, generations = 0;
  ErrorCurves curves;
  // Shares of frames with mean joint error < 30 mm by starting pose.
  double perturbed_under_30mm = 0, random_under_30mm = 0;
  // Convergence runs: per threshold ("10mm" .. "50mm") the share of frames
  // under it after each generation; null otherwise.
  nlohmann::json convergence;
  double seconds = 0;

  nlohmann::json Json() const;
};

// Fits every frame of `inputs` on its own (Reset, then Track from its
// starting pose; frame index f seeds it) with `variant` and writes into
// `dir`: joint_errors.csv, per_frame.csv and curves.csv, plus
// generation_errors.csv and convergence.csv when the variant records
// positions. With `resume`, the frames complete in dir's CSVs are kept and
// only the others fitted; `log` hears how many. `on_frame` is called after
// each frame.
SyntheticVariantResult EvaluateSyntheticVariant(
    const SyntheticEvalInputs& inputs, const TrackerVariant& variant,
    const std::filesystem::path& dir, bool resume,
    const std::function<void(const std::string&)>& log = nullptr,
    const std::function<void()>& on_frame = nullptr);

}  // namespace handtrack
