// handtrack-bench synthetic: the paper's SYNTHETIC evaluation. Every frame
// is fitted on its own from its starting pose (no temporal information),
// with the reinitializer; curves of the share of frames / joints under an
// error threshold, per variant of the fitter (the paper's Fig. 9).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "common/app_main.h"
#include "common/tracker_flags.h"
#include "handtrack/eval/results_folder.h"
#include "handtrack/eval/synthetic_eval.h"
#include "handtrack/hand/mesh_io.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/data_path.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"
#include "handtrack/util/logging.h"
#include "run_config.h"
#include "subcommands.h"

namespace handtrack {
namespace bench {

namespace fs = std::filesystem;
using nlohmann::json;

void Synthetic(int argc, char** argv) {
  cxxopts::Options cli(
      "handtrack-bench synthetic",
      "The paper's SYNTHETIC evaluation: fit every frame of a SYNTHETIC set "
      "(handtrack-make-benchmark synthetic) on its own from its starting pose "
      "with the reinitializer, and write per-frame results, curves of the "
      "share of frames whose mean ('average') or largest ('worst case') "
      "joint error is below eps and of all joints below eps, for eps from 0 "
      "to 100 mm, and results.json. --ablate repeats it over variants of "
      "the reinitializer or the fitter (Fig. 9 a-c), or records the share "
      "of frames correct after every generation (Fig. 9 d).");
  // clang-format off
  cli.add_options()
      ("hand", "Hand mesh (default: the benchmark's)", cxxopts::value<std::string>())
      ("ablate", "none, reinit (Fig. 9 a), particles (Fig. 9 b), optimizer "
       "(Fig. 9 c) or convergence (Fig. 9 d)",
       cxxopts::value<std::string>()->default_value("none"))
      ("count", "Evaluate only the first N frames", cxxopts::value<long>())
      ("quick", "Smoke test: the first 10 frames, 32 particles x 10 "
       "generations unless given, fewer variants")
      ("resume", "Continue an interrupted run from <out>.partial");
  // clang-format on
  AddResultsFolderFlags(cli, "SYNTHETIC");
  AddTrackerFlags(cli);
  cxxopts::ParseResult args;
  if (!ParseOrHelp(cli, argc, argv, &args, {"input", "out"})) return;
  const fs::path input = args["input"].as<std::string>();
  const ResultsFolder folder(args["out"].as<std::string>(),
                             args.count("resume") > 0);
  const bool quick = args.count("quick") > 0;

  SyntheticBenchmark benchmark = ReadSyntheticBenchmark(input);
  long count = long(benchmark.frames.size());
  if (quick) count = std::min(count, 10L);
  if (args.count("count")) {
    if (args["count"].as<long>() < 1) {
      HT_THROW("--count must be >= 1, got ", args["count"].as<long>());
    }
    count = std::min(count, args["count"].as<long>());
  }
  benchmark.frames.resize(count);
  const fs::path hand_path = ResolveHandMesh(
      args.count("hand") ? args["hand"].as<std::string>() : benchmark.hand);
  const fs::path model_path = args.count("model")
                                  ? fs::path(args["model"].as<std::string>())
                                  : DataDir() / "models/reinit/default.h5";
  SyntheticEvalInputs inputs;
  inputs.hand = LoadHandModel(hand_path);
  inputs.model =
      std::make_shared<const ReinitModel>(ReinitModel::Load(model_path));
  inputs.camera = benchmark.camera;
  inputs.frames = std::move(benchmark.frames);
  const TrackerOptions base = TrackerOptionsFromFlags(
      args, quick ? QuickTrackerOptions() : TrackerOptions());
  const std::string ablate = args["ablate"].as<std::string>();
  const std::vector<TrackerVariant> variants =
      AblationVariants(ablate, quick, base);

  // A fresh run that fails on bad input leaves nothing behind; an
  // interrupted one (killed) leaves <out>.partial for --resume.
  double seconds = 0;
  folder.Write([&] {
    const json config = {{"tool", "handtrack-bench synthetic"},
                         {"input", input.string()},
                         {"model", model_path.string()},
                         {"hand", hand_path.string()},
                         {"ablate", ablate},
                         {"frames", count},
                         {"quick", quick},
                         {"tracker", TrackerJson(base)}};
    folder.WriteConfig(config);
    const ProgressFn progress =
        args.count("quiet") ? ProgressFn() : MakeConsoleProgress("synthetic");
    const long total = long(variants.size()) * count;
    long done = 0;
    json results = json::array();
    const auto start = std::chrono::steady_clock::now();
    for (const TrackerVariant& v : variants) {
      const SyntheticVariantResult r = EvaluateSyntheticVariant(
          inputs, v, folder.work() / v.name, folder.resume(),
          [](const std::string& line) {
            std::fprintf(stderr, "%s\n", line.c_str());
          },
          [&] {
            if (progress) progress(++done, total);
          });
      results.push_back(r.Json());
      std::printf(
          "%-34s %ld frames: %.1f%% of frames with mean joint error < 30 mm "
          "(perturbed starts %.1f%%, random %.1f%%), worst case %.1f%%, "
          "joints %.1f%%; %.0f s\n",
          v.name.c_str(), count, 100 * r.curves.AverageAt(0.03),
          100 * r.perturbed_under_30mm, 100 * r.random_under_30mm,
          100 * r.curves.worst_case[30], 100 * r.curves.joints[30], r.seconds);
    }
    seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
            .count();
    folder.WriteResults("synthetic", config, "variants", results, seconds);
  });
  std::printf("results in %s (%.0f s)\n", folder.out().c_str(), seconds);
}

}  // namespace bench
}  // namespace handtrack
