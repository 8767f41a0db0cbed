#include "handtrack/eval/fingerpaint_eval.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "handtrack/eval/label_accuracy.h"
#include "handtrack/hand/kinematics.h"
#include "handtrack/io/depth_io.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"

namespace handtrack {

namespace fs = std::filesystem;

namespace {

std::vector<double> Scored(const std::vector<double>& accuracy) {
  std::vector<double> scored;
  for (double a : accuracy) {
    if (!std::isnan(a)) scored.push_back(a);
  }
  return scored;
}

// The fitted hand's FINGERPAINT labels over the full frame (background
// where no hand was found).
LabelImage InferredLabels(Tracker& tracker, const HandModel& hand,
                          const CameraIntrinsics& camera, const TrackResult& r,
                          int width, int height) {
  LabelImage inferred(width, height, 0);
  if (!r.hand_found) return inferred;
  PoseBatch batch;
  batch.Append(SkinningMatrices(
      hand.skeleton, ForwardKinematics(hand.skeleton, hand.layout(), r.pose)));
  std::vector<DepthImage> depths;
  std::vector<LabelImage> labels;
  tracker.renderer().Render(RenderView::FullImage(camera), batch, &depths,
                            &labels);
  inferred = labels[0];
  for (uint8_t& l : inferred.pixels()) l = uint8_t(FingerpaintLabel(l));
  return inferred;
}

}  // namespace

double FingerpaintSequenceResult::Above(double t) const {
  const std::vector<double> scored = Scored(accuracy);
  long n = 0;
  for (double a : scored) n += a > t;
  return scored.empty() ? 0.0 : double(n) / scored.size();
}

double FingerpaintSequenceResult::MeanAccuracy() const {
  const std::vector<double> scored = Scored(accuracy);
  double mean = 0;
  for (double a : scored) mean += a;
  return scored.empty() ? 0.0 : mean / scored.size();
}

long FingerpaintSequenceResult::ScoredFrames() const {
  return long(Scored(accuracy).size());
}

std::string FingerpaintSequenceResult::CurveRows(
    const FingerpaintSequence& seq) const {
  std::ostringstream curves;
  for (int i = 0; i <= 100; ++i) {
    curves << seq.subject << "," << seq.name << "," << i / 100.0 << ","
           << Above(i / 100.0) << "\n";
  }
  return curves.str();
}

nlohmann::json FingerpaintSequenceResult::Json(
    const FingerpaintSequence& seq) const {
  return {{"subject", seq.subject},
          {"sequence", seq.name},
          {"frames", seq.frames},
          {"scored_frames", ScoredFrames()},
          {"mean_accuracy", MeanAccuracy()},
          {"frames_above_0.5", Above(0.5)},
          {"lost", lost},
          {"ms_per_frame", track_ms / seq.frames}};
}

FingerpaintSequenceResult EvaluateFingerpaintSequence(
    const std::shared_ptr<const ReinitModel>& model, const HandModel& hand,
    const CameraIntrinsics& camera, const TrackerOptions& options,
    const FingerpaintSequence& seq, const fs::path& dir,
    const std::function<void()>& on_frame) {
  fs::create_directories(dir);
  Tracker tracker(model, hand, camera, options);
  const float z_bg = model->background_depth();
  FingerpaintSequenceResult out;
  std::ostringstream rows;
  // accuracy: the mean per-label accuracy; nan without a painted hand.
  rows << "frame,accuracy,lost,track_ms";
  for (int l = kFirstScoredLabel; l <= kLastScoredLabel; ++l) {
    rows << "," << FingerpaintLabelNames()[l];
  }
  rows << "\n";
  for (int f = 0; f < seq.frames; ++f) {
    const DepthImage depth = ReadDepthPng16(seq.FramePath("depth", f), z_bg);
    const LabelImage truth = ReadLabelPng(seq.FramePath("labels", f));
    if (truth.width() != depth.width() || truth.height() != depth.height()) {
      HT_THROW(seq.FramePath("labels", f).string(), ": labels are ",
               truth.width(), "x", truth.height(), ", the depth frame ",
               depth.width(), "x", depth.height());
    }
    const TrackResult r = tracker.Track(depth);
    const LabelImage inferred =
        InferredLabels(tracker, hand, camera, r, depth.width(), depth.height());
    std::vector<double> per_label;
    double a = LabelAccuracy(truth, inferred, &per_label);
    if (a < 0) a = NAN;  // no painted hand in view
    out.accuracy.push_back(a);
    out.lost += r.lost;
    out.track_ms += r.timings.total_ms;
    rows << f << "," << a << "," << r.lost << "," << r.timings.total_ms;
    for (double x : per_label) rows << "," << x;
    rows << "\n";
    if (on_frame) on_frame();
  }
  WriteTextFile(dir / "per_frame.csv", rows.str());
  WriteTextFile(dir / "done", "");
  return out;
}

FingerpaintSequenceResult ReadFingerpaintSequenceResult(
    const fs::path& csv_path, int frames) {
  FingerpaintSequenceResult out;
  std::ifstream in(csv_path);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::string cell;
    std::getline(row, cell, ',');  // frame
    std::getline(row, cell, ',');
    out.accuracy.push_back(std::stod(cell));
    std::getline(row, cell, ',');
    out.lost += cell == "1";
    std::getline(row, cell, ',');
    out.track_ms += std::stod(cell);
  }
  if (int(out.accuracy.size()) != frames) {
    HT_THROW(csv_path.string(), ": ", out.accuracy.size(), " frames, expected ",
             frames);
  }
  return out;
}

}  // namespace handtrack
