#pragma once

#include <cxxopts.hpp>
#include <sstream>
#include <string>

#include "handtrack/track/model_fitter.h"
#include "handtrack/util/error.h"

namespace handtrack {

// --inertia, --cognitive, --social: the model fitter's PSO coefficients
// (FitterOptions::DefaultPso, docs/fitter.md), for the tools that fit.
inline void AddSwarmOptions(cxxopts::Options& cli) {
  const PsoOptions d = FitterOptions::DefaultPso();
  auto text = [](double v) {
    std::ostringstream s;
    s << v;
    return s.str();
  };
  cli.add_options("PSO")(
      "inertia", "PSO inertia w (the standard constriction value: 0.7298)",
      cxxopts::value<double>()->default_value(text(d.inertia)))(
      "cognitive", "PSO pull towards a particle's own best, c1",
      cxxopts::value<double>()->default_value(text(d.cognitive)))(
      "social",
      "PSO pull towards the swarm's best, c2 (the standard constriction "
      "value: 1.4962)",
      cxxopts::value<double>()->default_value(text(d.social)));
}

inline void ApplySwarmOptions(const cxxopts::ParseResult& args,
                              PsoOptions* pso) {
  pso->inertia = args["inertia"].as<double>();
  pso->cognitive = args["cognitive"].as<double>();
  pso->social = args["social"].as<double>();
  for (const char* name : {"inertia", "cognitive", "social"}) {
    const double v = args[name].as<double>();
    if (!(v >= 0)) HT_THROW("--", name, " must be >= 0, got ", v);
  }
}

}  // namespace handtrack
