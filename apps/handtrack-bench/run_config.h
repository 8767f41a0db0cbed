#pragma once
// Pieces of the run configs (config.json) of handtrack-bench synthetic and
// fingerpaint.

#include <cxxopts.hpp>
#include <nlohmann/json.hpp>
#include <string>

#include "handtrack/io/options_json.h"
#include "handtrack/track/tracker.h"

namespace handtrack {
namespace bench {

// Every tracker option (config.json's "tracker"), so that --config
// <results>/config.json reruns with them.
inline nlohmann::json TrackerJson(const TrackerOptions& o) {
  return nlohmann::json::parse(ToJson(o).dump());
}

// --input (a `kind` benchmark folder), --out (the results folder), --model
// and --quiet, shared by the subcommands that write a results folder.
inline void AddResultsFolderFlags(cxxopts::Options& cli,
                                  const std::string& kind) {
  cli.add_options()("i,input", kind + " benchmark folder",
                    cxxopts::value<std::string>())(
      "o,out", "Results folder (must not exist; built as <out>.partial)",
      cxxopts::value<std::string>())(
      "m,model", "Reinitializer bundle (default: models/reinit/default.h5)",
      cxxopts::value<std::string>())("quiet", "No progress output");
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
