#pragma once
// Pieces of the run configs (config.json) of handtrack-bench synthetic and
// fingerpaint.

#include <nlohmann/json.hpp>

#include "handtrack/io/options_json.h"
#include "handtrack/track/tracker.h"

namespace handtrack {
namespace bench {

// The swarm's coefficients (config.json's "pso").
inline nlohmann::json PsoJson(const PsoOptions& o) {
  return {{"inertia", o.inertia},
          {"cognitive", o.cognitive},
          {"social", o.social},
          {"max_age", o.use_ages ? o.max_age : 0},
          {"rerandomize_every", o.rerandomize_every},
          {"rerandomize_fraction", o.rerandomize_fraction},
          {"mutate_fraction", o.mutate_fraction}};
}

// Every tracker option (config.json's "tracker"), so that --config
// <results>/config.json reruns with them.
inline nlohmann::json TrackerJson(const TrackerOptions& o) {
  return nlohmann::json::parse(ToJson(o).dump());
}

// --quick's defaults: a smaller swarm, 32 particles x 10 generations.
inline TrackerOptions QuickTrackerOptions() {
  TrackerOptions o;
  o.fitter.pso.particles = 32;
  o.fitter.pso.generations = 10;
  return o;
}

}  // namespace bench
}  // namespace handtrack
