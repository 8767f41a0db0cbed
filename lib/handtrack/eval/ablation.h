#pragma once

#include <string>
#include <vector>

#include "handtrack/track/tracker.h"

namespace handtrack {

// One configuration of an ablation study, named for its results folder.
struct TrackerVariant {
  std::string name;
  TrackerOptions options;
};

// The variants of the paper's Fig. 9 ablations over `base`:
//   none         "full" alone;
//   reinit       (a) the full reinitializer, each of its parts replaced by
//                random sampling (random_L1, random_R, random_T, random_P),
//                no reinitializer;
//   particles    (b) swarm sizes 10, 25, 50, 100, 200 (quick: 10, 50), with
//                and without the reinitializer;
//   optimizer    (c) cumulative: full, no splicing, no ageing, no
//                re-randomization; then the full fitter with each
//                refinement after the swarm `base` does not use
//                (no_refine, refine_lm, refine_icp, in this order);
//   convergence  (d) the full fitter recording every generation's best pose.
// Throws on any other name.
std::vector<TrackerVariant> AblationVariants(const std::string& ablate,
                                             bool quick,
                                             const TrackerOptions& base);

}  // namespace handtrack
