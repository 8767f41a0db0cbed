#pragma once

#include <cxxopts.hpp>
#include <string>

#include "handtrack/io/options_json.h"
#include "handtrack/track/tracker.h"

namespace handtrack {

// The tracker's command-line options, registered once for every tool that
// tracks or fits (handtrack-track; handtrack-bench synthetic, fingerpaint,
// track): --config, --backend, --threads, --particles, --generations,
// --inertia, --cognitive, --social, --no-rerandomize, --no-swarm-per-bin,
// --no-fill-holes, --min-confidence, --seed. The help shows `defaults`.
void AddTrackerFlags(cxxopts::Options& cli,
                     const TrackerOptions& defaults = TrackerOptions());

// `defaults`, then the tracker options of --config FILE (a run's config:
// its "tracker" object; or a bare TrackerOptions object), then every flag
// given on the command line. --seed seeds the tracker and its swarm. Throws
// naming the file or the flag on an invalid value.
TrackerOptions TrackerOptionsFromFlags(
    const cxxopts::ParseResult& args,
    const TrackerOptions& defaults = TrackerOptions());

// The tracker options of a run's config JSON (its "tracker" object, or the
// object itself), over `defaults`; `source` names the file in errors.
TrackerOptions TrackerOptionsFromConfig(const OptionsJson& config,
                                        const std::string& source,
                                        const TrackerOptions& defaults);

}  // namespace handtrack
