#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "handtrack/dataset/fingerpaint_benchmark.h"
#include "handtrack/reinit/reinit_model.h"
#include "handtrack/track/tracker.h"

namespace handtrack {

// One FINGERPAINT sequence's scores.
struct FingerpaintSequenceResult {
  // Per frame: the mean per-label accuracy (LabelAccuracy); NaN where no
  // painted hand is in view.
  std::vector<double> accuracy;
  long lost = 0;
  double track_ms = 0;  // summed over the frames

  // Share of the frames with a painted hand whose accuracy is above `t`.
  double Above(double t) const;
  double MeanAccuracy() const;  // over frames with a painted hand
  long ScoredFrames() const;
  // curves.csv rows "subject,sequence,threshold,frames_above" for the
  // thresholds 0, 0.01, ..., 1.
  std::string CurveRows(const FingerpaintSequence& seq) const;
  // results.json's "sequences" entry.
  nlohmann::json Json(const FingerpaintSequence& seq) const;
};

// Tracks `seq` from automatic initialization, renders the fitted hand's
// part labels over each full frame and scores them against the painted
// labels; writes dir/per_frame.csv and then dir/done. Throws naming the
// file when a label image does not match its depth frame. `on_frame` is
// called after each frame.
FingerpaintSequenceResult EvaluateFingerpaintSequence(
    const std::shared_ptr<const ReinitModel>& model, const HandModel& hand,
    const CameraIntrinsics& camera, const TrackerOptions& options,
    const FingerpaintSequence& seq, const std::filesystem::path& dir,
    const std::function<void()>& on_frame = nullptr);

// The scores of a sequence EvaluateFingerpaintSequence finished, read back
// from its per_frame.csv; throws unless it has `frames` frames.
FingerpaintSequenceResult ReadFingerpaintSequenceResult(
    const std::filesystem::path& csv_path, int frames);

}  // namespace handtrack
