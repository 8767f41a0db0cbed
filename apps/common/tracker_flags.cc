#include "common/tracker_flags.h"

#include <sstream>

#include "handtrack/render/depth_renderer.h"
#include "handtrack/util/error.h"

namespace handtrack {

namespace {

std::string Text(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

void AddTrackerFlags(cxxopts::Options& cli, const TrackerOptions& d) {
  const PsoOptions& pso = d.fitter.pso;
  // clang-format off
  cli.add_options("Tracker")
      ("config", "Tracker options from a run's config (a results folder's "
       "config.json, handtrack-track's <out>.config.json) or a JSON file of "
       "TrackerOptions; flags given here override it (docs/formats.md)",
       cxxopts::value<std::string>())
      ("backend", "Renderer: cpu, egl or auto",
       cxxopts::value<std::string>()->default_value(RenderBackendName(d.render.backend)))
      ("threads", "CPU renderer threads (0 = all cores)",
       cxxopts::value<int>()->default_value(std::to_string(d.render.num_threads)))
      ("particles", "PSO particles per frame",
       cxxopts::value<int>()->default_value(std::to_string(pso.particles)))
      ("generations", "PSO generations per frame",
       cxxopts::value<int>()->default_value(std::to_string(pso.generations)))
      ("inertia", "PSO inertia w (the standard constriction value: 0.7298)",
       cxxopts::value<double>()->default_value(Text(pso.inertia)))
      ("cognitive", "PSO pull towards a particle's own best, c1",
       cxxopts::value<double>()->default_value(Text(pso.cognitive)))
      ("social", "PSO pull towards the swarm's best, c2 (the standard "
       "constriction value: 1.4962)",
       cxxopts::value<double>()->default_value(Text(pso.social)))
      ("refine", "After the swarm: none, lm (Levenberg-Marquardt on the "
       "golden energy) or icp (ICP surface terms, then lm; docs/fitter.md)",
       cxxopts::value<std::string>()->default_value(RefinementName(d.fitter.refine)))
      ("refine-candidates", "Refine the bests of this many swarms; the "
       "lowest energy wins",
       cxxopts::value<int>()->default_value(std::to_string(d.fitter.refine_candidates)))
      ("refine-every", "Also refine the swarm's best every N generations "
       "(0 = only after the swarm)",
       cxxopts::value<int>()->default_value(std::to_string(d.fitter.refine_every)))
      ("refine-iterations", "Refinement steps tried per frame",
       cxxopts::value<int>()->default_value(std::to_string(d.fitter.lm.max_iterations)))
      ("no-rerandomize", "Fitter: no every-third-generation "
       "re-randomization (an ablation; docs/performance.md)")
      ("no-swarm-per-bin", "Fitter: reinitializer draws of all bins in "
       "one swarm per age (the paper's; default: a swarm per bin)")
      ("no-fill-holes", "RoI: no filling of sensor dropouts before the "
       "tile is sampled (the paper's; for noise-free input, docs/roi.md)")
      ("min-confidence", "Frames whose fit explains less of the hand's "
       "pixels are reported lost",
       cxxopts::value<double>()->default_value(Text(d.min_confidence)))
      ("side", "right, or left: a left hand, tracked mirrored with the "
       "right-hand model (hand/mirror.h)",
       cxxopts::value<std::string>()->default_value(HandSideName(d.side)))
      ("seed", "Seed: frame f is fitted with a seed drawn from (seed, f)",
       cxxopts::value<uint64_t>()->default_value(std::to_string(d.seed)));
  // clang-format on
}

TrackerOptions TrackerOptionsFromConfig(const OptionsJson& config,
                                        const std::string& source,
                                        const TrackerOptions& defaults) {
  TrackerOptions o = defaults;
  if (config.is_object() && config.contains("tracker")) {
    FromJson(config.at("tracker"), &o, source, "tracker");
  } else {
    FromJson(config, &o, source);
  }
  return o;
}

TrackerOptions TrackerOptionsFromFlags(const cxxopts::ParseResult& args,
                                       const TrackerOptions& defaults) {
  TrackerOptions o = defaults;
  std::string source;
  if (args.count("config")) {
    source = args["config"].as<std::string>();
    o = TrackerOptionsFromConfig(ReadJsonFile(source), source, defaults);
  }
  auto given = [&](const char* name) { return args.count(name) > 0; };
  if (given("backend")) {
    o.render.backend = ParseRenderBackend(args["backend"].as<std::string>());
  }
  if (given("threads")) o.render.num_threads = args["threads"].as<int>();
  PsoOptions& pso = o.fitter.pso;
  if (given("particles")) pso.particles = args["particles"].as<int>();
  if (given("generations")) pso.generations = args["generations"].as<int>();
  for (auto [name, field] : {std::pair{"inertia", &pso.inertia},
                             std::pair{"cognitive", &pso.cognitive},
                             std::pair{"social", &pso.social}}) {
    if (!given(name)) continue;
    const double v = args[name].as<double>();
    if (!(v >= 0)) HT_THROW("--", name, " must be >= 0, got ", v);
    *field = v;
  }
  if (given("refine")) {
    o.fitter.refine = ParseRefinement(args["refine"].as<std::string>());
  }
  if (given("refine-candidates")) {
    o.fitter.refine_candidates = args["refine-candidates"].as<int>();
  }
  if (given("refine-every")) {
    o.fitter.refine_every = args["refine-every"].as<int>();
  }
  if (given("refine-iterations")) {
    o.fitter.lm.max_iterations = args["refine-iterations"].as<int>();
  }
  if (given("no-rerandomize")) o.fitter.rerandomize = false;
  if (given("no-swarm-per-bin")) o.fitter.swarm_per_bin = false;
  if (given("no-fill-holes")) o.roi.fill_passes = 0;
  if (given("min-confidence")) {
    o.min_confidence = args["min-confidence"].as<double>();
  }
  if (given("side")) o.side = ParseHandSide(args["side"].as<std::string>());
  if (given("seed")) {
    o.seed = args["seed"].as<uint64_t>();
    o.fitter.pso.seed = o.seed;
  }
  const std::string problem = o.Validate();
  if (!problem.empty() && args.count("config")) {
    HT_THROW(source, ": tracker options: ", problem);
  }
  if (!problem.empty()) HT_THROW(problem);
  return o;
}

}  // namespace handtrack
