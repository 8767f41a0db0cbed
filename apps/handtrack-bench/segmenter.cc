// handtrack-bench segmenter: a model's hand/arm segmenter on the full
// frames of a held-out set.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>

#include "common/app_main.h"
#include "handtrack/eval/segmenter_eval.h"
#include "handtrack/reinit/reinit_model.h"
#include "handtrack/util/error.h"
#include "subcommands.h"

namespace handtrack {
namespace bench {

namespace fs = std::filesystem;

void Segmenter(int argc, char** argv) {
  cxxopts::Options cli(
      "handtrack-bench segmenter",
      "Evaluate a model's hand/arm segmenter on the full frames of a "
      "held-out set (made with handtrack-generate --full-frames): the share "
      "of foreground pixels labelled correctly, per class and overall.");
  // clang-format off
  cli.add_options()
      ("m,model", "Model file with a segmenter", cxxopts::value<std::string>())
      ("d,data", "Held-out set with full frames (.h5)", cxxopts::value<std::string>())
      ("count", "Evaluate only the first N frames", cxxopts::value<long>())
      ("stride", "Evaluate every STRIDE-th pixel in x and y",
       cxxopts::value<int>()->default_value("2"))
      ("threads", "Worker threads (0 = all cores)",
       cxxopts::value<int>()->default_value("0"));
  // clang-format on
  cxxopts::ParseResult args;
  if (!ParseOrHelp(cli, argc, argv, &args, {"model", "data"})) return;
  const fs::path model_path = args["model"].as<std::string>();
  const ReinitModel model = ReinitModel::Load(model_path);
  if (!model.segmenter) HT_THROW(model_path.string(), ": has no segmenter");
  const fs::path data_path = args["data"].as<std::string>();
  const TrainingSetReader reader(data_path);
  if (!reader.info().full_frames) {
    HT_THROW(data_path.string(),
             ": has no full frames (generate it with --full-frames)");
  }
  SegmenterEvalOptions options;
  if (args.count("count")) {
    options.count = args["count"].as<long>();
    if (options.count < 1) {
      HT_THROW("--count must be >= 1, got ", options.count);
    }
  }
  options.stride = args["stride"].as<int>();
  if (options.stride < 1 || options.stride > 64) {
    HT_THROW("--stride must be in [1, 64], got ", options.stride);
  }
  options.threads = args["threads"].as<int>();
  const SegmenterEvalResult r =
      EvaluateSegmenter(*model.segmenter, reader, options);
  auto pct = [](long a, long b) { return b > 0 ? 100.0 * a / b : 0.0; };
  const long* h = r.correct;
  const long* t = r.total;
  std::printf(
      "%s on %ld frames of %s: %.1f%% of %ld foreground pixels correct "
      "(hand %.1f%% of %ld, arm %.1f%% of %ld; majority class %.1f%%)\n",
      model_path.filename().c_str(), r.frames, data_path.filename().c_str(),
      pct(h[0] + h[1], t[0] + t[1]), t[0] + t[1], pct(h[1], t[1]), t[1],
      pct(h[0], t[0]), t[0], pct(std::max(t[0], t[1]), t[0] + t[1]));
}

}  // namespace bench
}  // namespace handtrack
