#include "handtrack/eval/sequence_eval.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "handtrack/hand/kinematics.h"
#include "handtrack/util/error.h"

namespace handtrack {

double EnergyOnFittedTile(Tracker& tracker, const HandModel& hand,
                          const Eigen::VectorXd& pose, const TrackResult& r) {
  if (!r.hand_found) return NAN;
  PoseBatch batch;
  batch.Append(SkinningMatrices(hand.skeleton,
                                ForwardKinematics(hand.skeleton, hand.layout(),
                                                  tracker.WorkingPose(pose))));
  std::vector<float> energy;
  tracker.renderer().Energies(r.roi.View(tracker.camera()), batch, r.roi.tile,
                              &energy);
  return energy.front();
}

std::vector<Eigen::Matrix3Xd> TruthKeypoints(
    const HandModel& model, const std::vector<Eigen::VectorXd>& poses) {
  std::vector<Eigen::Matrix3Xd> out;
  out.reserve(poses.size());
  for (const Eigen::VectorXd& pose : poses) {
    out.push_back(KeypointPositions(
        ForwardKinematics(model.skeleton, model.layout(), pose)));
  }
  return out;
}

double MeanJointError(const TrackResult& r, const Eigen::Matrix3Xd& truth) {
  return r.hand_found ? (r.joints - truth).colwise().norm().mean()
                      : std::numeric_limits<double>::infinity();
}

void AddTimings(const TrackTimings& t, TrackTimings* sum) {
  sum->roi_ms += t.roi_ms;
  sum->reinit_ms += t.reinit_ms;
  sum->fit_ms += t.fit_ms;
  sum->refine_ms += t.refine_ms;
  sum->refine_iterations += t.refine_iterations;
  sum->total_ms += t.total_ms;
}

namespace {

std::vector<double> Finite(const std::vector<double>& v) {
  std::vector<double> out;
  for (double e : v) {
    if (std::isfinite(e)) out.push_back(e);
  }
  return out;
}

}  // namespace

double SequenceEvalResult::MeanError() const {
  const std::vector<double> finite = Finite(errors);
  if (finite.empty()) return NAN;
  double s = 0;
  for (double x : finite) s += x;
  return s / double(finite.size());
}

double SequenceEvalResult::MedianError() const {
  std::vector<double> finite = Finite(errors);
  if (finite.empty()) return NAN;
  std::nth_element(finite.begin(), finite.begin() + finite.size() / 2,
                   finite.end());
  return finite[finite.size() / 2];
}

long SequenceEvalResult::FramesWithHand() const {
  return long(Finite(errors).size());
}

SequenceEvalResult EvaluateSequence(Tracker* tracker,
                                    const std::vector<DepthImage>& frames,
                                    const std::vector<Eigen::Matrix3Xd>& truth,
                                    const SequenceEvalOptions& options,
                                    const SequenceFrameFn& on_frame) {
  HT_CHECK(truth.size() == frames.size(), "EvaluateSequence: ", frames.size(),
           " frames, ", truth.size(), " ground truths");
  SequenceEvalResult out;
  const auto start = std::chrono::steady_clock::now();
  for (int f = 0; f < int(frames.size()); ++f) {
    const TrackResult r = tracker->Track(frames[f]);
    const double e = MeanJointError(r, truth[f]);
    out.errors.push_back(e);
    out.lost += r.lost;
    out.not_found += !r.hand_found;
    out.good += e < options.good;
    if (options.jump_at >= 0 && f >= options.jump_at && out.recovered < 0 &&
        e < options.good) {
      out.recovered = f - options.jump_at;
    }
    AddTimings(r.timings, &out.sum);
    if (on_frame) on_frame(f, r, e);
  }
  out.wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  return out;
}

}  // namespace handtrack
