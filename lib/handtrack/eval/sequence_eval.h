#pragma once

#include <Eigen/Core>
#include <functional>
#include <vector>

#include "handtrack/hand/hand_model.h"
#include "handtrack/track/tracker.h"

namespace handtrack {

// The ground-truth keypoints (camera frame, metres) of `poses`.
std::vector<Eigen::Matrix3Xd> TruthKeypoints(
    const HandModel& model, const std::vector<Eigen::VectorXd>& poses);

// Mean joint error (metres) of a tracked frame against `truth`; +inf when
// no hand was found. (Computed as the per-frame figures of handtrack-bench
// track and speed always were; JointErrors(...).mean() may differ from it
// in the last bit.)
double MeanJointError(const TrackResult& r, const Eigen::Matrix3Xd& truth);

// The golden energy of `pose` (of `hand`, the tracker's model) on the RoI
// tile `tracker` fitted for `r`, in its working frame (mirrored for a left
// hand): against r.energy it tells a search failure (the true pose scores
// lower) from the energy's. NaN when no hand was found.
double EnergyOnFittedTile(Tracker& tracker, const HandModel& hand,
                          const Eigen::VectorXd& pose, const TrackResult& r);

// Adds `t` to `sum`, stage by stage.
void AddTimings(const TrackTimings& t, TrackTimings* sum);

struct SequenceEvalOptions {
  double good = 0.03;  // metres: a frame is good under this mean error
  // A forced loss from this frame on (-1 = none): recovery counts the
  // frames from it to the first good one.
  int jump_at = -1;
};

struct SequenceEvalResult {
  std::vector<double> errors;  // per frame, MeanJointError
  long lost = 0, not_found = 0, good = 0;
  int recovered = -1;  // frames from jump_at to a good frame; -1 never
  TrackTimings sum;    // per-stage times summed over the frames
  double wall_s = 0;   // the whole run, callbacks included

  // Mean and median (metres) over the frames with a hand; NaN if none.
  double MeanError() const;
  double MedianError() const;
  long FramesWithHand() const;
};

// Called after each frame with its index, result and mean joint error.
using SequenceFrameFn =
    std::function<void(int frame, const TrackResult& r, double error)>;

// Tracks `frames` in order with `tracker` (its state carries over between
// frames) and scores frame f against truth[f].
SequenceEvalResult EvaluateSequence(Tracker* tracker,
                                    const std::vector<DepthImage>& frames,
                                    const std::vector<Eigen::Matrix3Xd>& truth,
                                    const SequenceEvalOptions& options,
                                    const SequenceFrameFn& on_frame = nullptr);

}  // namespace handtrack
