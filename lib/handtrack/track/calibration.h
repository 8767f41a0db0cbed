#pragma once

// Per-user hand shape calibration (issue 15; docs/calibration.md). The
// tracker's pose vector already carries a global scale per model axis and
// a relative scale per joint (the paper's theta); calibration estimates
// those from the user's own frames and then freezes them, as hmodel
// (Tkach et al. 2016) and Taylor et al. (2014) estimate a user's shape
// before tracking with it:
//   1. track the frames with the starting hand at each of start_scales
//      and keep the pass whose fits explain the most; its confidently
//      tracked frames, `frames` of them spread over the input, are fitted
//      to;
//   2. the overall size: for each global scale on a grid, every frame's
//      pose refitted with it (a pose fitted with a hand of the wrong size
//      compensates with depth and curl, so held poses cannot tell the
//      size); the best, refined on a finer grid;
//   2d. the width (global x scale) against the length, the same way;
//   2e. the digits' radii together (a mesh change, not a scale), the
//      same way;
//   2b. each digit's length in turn, the same way: candidate factors, every
//      pose refitted, the best kept;
//   2c. each digit's length in turn, with only that digit's angles refitted
//      per frame (a finger fitted too short straightens, one too long
//      curls: the compensation is in the digit's own angles), then the
//      overall size again about the result;
//   3. `rounds` times: a shape step -- PSO over the shape parameters
//      minimizing the golden energy summed over those frames, their poses
//      held -- then a pose step -- each frame's pose refitted by the model
//      fitter with the new shape, starting from its previous pose.
// Shape parameters: the global scale along the model's x (palm width) and
// y (length) axes (z, the thickness, follows their geometric mean), and
// per digit the scale of its first and of its second joint (the whole
// digit, and its two distal bones against the proximal one), within the
// joint limits' scale range.

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "handtrack/optim/pso.h"
#include "handtrack/track/tracker.h"
#include "handtrack/util/logging.h"

namespace handtrack {

struct CalibrationOptions {
  int frames = 24;              // frames the shape is fitted to
  double min_confidence = 0.6;  // first pass: frames tracked at least so
  int rounds = 4;               // shape step + pose step
  // Rounds of the width search (step 2d, after the size): the global x
  // scale (palm width, and the digits' widths across the hand) times each
  // of `width_factors`, the length held, every pose refitted; the best
  // kept.
  int width_rounds = 0;
  std::vector<double> width_factors = {0.92, 0.96, 1.04, 1.08};
  // Rounds of the radius search (step 2e, after the size and width): the
  // digits' radii together (ScaleDigitRadii) times each of
  // `radius_factors`, every pose refitted; the best kept. The tracker
  // then tracks the hand with those radii (Tracker::SetHand).
  int radius_rounds = 0;
  std::vector<double> radius_factors = {0.88, 0.94, 1.06, 1.12};
  // Rounds of the digit search (step 2b): each digit's length times each
  // of `digit_factors`, every pose refitted; the best kept.
  int digit_rounds = 0;
  std::vector<double> digit_factors = {0.88, 0.94, 1.06, 1.12};
  // Rounds of the digit search with local refits (step 2c): each digit's
  // length times each of `local_factors`, in every frame only that digit's
  // angles refitted (a small swarm from the frame's pose, the same seeds
  // for every candidate), the best kept; then the overall size searched
  // again about the result (full refits, as step 2's fine grid).
  int local_rounds = 0;
  std::vector<double> local_factors = {0.88, 0.94, 0.97, 1.03, 1.06, 1.12};
  int local_particles = 24;  // of each frame's digit swarm
  int local_generations = 12;
  int particles = 48;  // of the shape step's swarm
  int generations = 40;
  // Bounds of the global scale along x and y; the digits' scales stay in
  // the hand's joint limits (or [0.8, 1.25] where those are unbounded).
  double global_scale_min = 0.6;
  double global_scale_max = 1.5;
  // The overall size is searched on this grid over [min, max], then at
  // +-0.3 and +-0.6 steps about the best, every pose refitted each time.
  double scale_step = 0.05;
  // The first pass runs once per starting size (global scale); the one
  // whose fits explain the most of the observed hand's pixels is kept (the
  // tracker's confidence counts the rendered hand's pixels too, which
  // favours the larger sizes).
  std::vector<double> start_scales = {1.0, 0.8, 1.15};
  // The wrist joint's scale: the hand (palm and digits) against the
  // forearm, whose size the global scale sets.
  bool hand_scale = true;
  bool digit_scales = true;    // per digit, the first joint's scale
  bool segment_scales = true;  // per digit, the second joint's scale
  uint64_t seed = 1;

  std::string Validate() const;  // empty when valid, else the problem
};

struct CalibrationResult {
  // A PoseLayout::Hand() vector whose scale entries are the calibrated
  // shape (Tracker::SetShape); angles and translation are the rest pose's.
  Eigen::VectorXd shape;
  std::vector<long> frames;  // indices of the frames fitted to
  long frames_tracked = 0;   // first pass: confidently tracked
  double energy_start = 0;   // summed golden energy at the starting size
  std::vector<double> round_energy;  // after each round's pose step
  double size_ratio = 1;             // HandSizeRatio of the result
  // The digits' radius factors (thumb .. little) of the hand the tracker
  // is left with, against the given hand (ScaleDigitRadii).
  std::vector<double> digit_radii = std::vector<double>(5, 1.0);
};

// Calibrates `tracker`'s hand on frames 0 .. count - 1 (`frame(i)` gives
// frame i; each is read once, in order). Throws when no frame, or fewer
// than three, is tracked confidently ("no hand found in any frame"). The
// tracker is left reset, tracking with the calibrated shape.
// Deterministic for options.seed.
CalibrationResult CalibrateShape(Tracker* tracker,
                                 const std::function<DepthImage(long)>& frame,
                                 long count, const CalibrationOptions& options,
                                 const ProgressFn& progress = nullptr);

// `hand` with each digit's radius (its mesh's distance from the bones'
// axes) times factors[digit] (thumb .. little; 1 keeps it), its length
// kept: every vertex moves away from or toward each digit bone it is
// skinned to, by its skinning weight, so the digits' bases blend into the
// palm. The skeleton is unchanged.
HandModel ScaleDigitRadii(const HandModel& hand,
                          const std::vector<double>& factors);

// `hand` with `shape`'s scales baked into its rest pose: joints moved as
// the scaled rest pose puts them (rest rotations kept, so the frames stay
// rigid), vertices skinned with the scaled rest pose. Tracking the result
// with unit scales equals tracking `hand` with `shape`.
HandModel BakeShape(const HandModel& hand, const Eigen::VectorXd& shape);

}  // namespace handtrack
