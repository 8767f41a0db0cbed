// handtrack-bench speed: per-stage times of the tracker at several swarm
// sizes and on every renderer backend that can be created here.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "common/app_main.h"
#include "handtrack/eval/sequence_eval.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"
#include "handtrack/util/output.h"
#include "sequence_input.h"
#include "subcommands.h"

namespace handtrack {
namespace bench {
namespace {

// --settings: "PARTICLESxGENERATIONS,...".
std::vector<std::pair<int, int>> ParseSettings(const std::string& text) {
  std::vector<std::pair<int, int>> settings;
  std::stringstream list(text);
  for (std::string item; std::getline(list, item, ',');) {
    int p = 0, g = 0;
    char x = 0;
    std::stringstream one(item);
    if (!(one >> p >> x >> g) || x != 'x' || p < 1 || g < 1) {
      HT_THROW("--settings: '", item, "' is not PARTICLESxGENERATIONS");
    }
    settings.emplace_back(p, g);
  }
  return settings;
}

}  // namespace

void Speed(int argc, char** argv) {
  cxxopts::Options cli(
      "handtrack-bench speed",
      "Per-stage timing table of the tracker (RoI, reinitializer, fitting) "
      "on a generated 'combined' sequence, for the paper's settings and "
      "reduced ones, on each renderer backend available.");
  // clang-format off
  cli.add_options()
      ("m,model", "Reinitializer bundle (default: models/reinit/default.h5)",
       cxxopts::value<std::string>())
      ("frames", "Frames per setting", cxxopts::value<int>()->default_value("60"))
      ("settings", "PARTICLESxGENERATIONS list",
       cxxopts::value<std::string>()->default_value("100x30,64x16,50x20"))
      ("backends", "Renderer backends to try (comma-separated)",
       cxxopts::value<std::string>()->default_value("cpu,egl"))
      ("threads", "CPU renderer threads (0 = all cores)",
       cxxopts::value<int>()->default_value("0"))
      ("csv", "Also write the table as CSV here", cxxopts::value<std::string>());
  // clang-format on
  cxxopts::ParseResult args;
  if (!ParseOrHelp(cli, argc, argv, &args)) return;
  const auto settings = ParseSettings(args["settings"].as<std::string>());
  const auto model = LoadReinitModel(
      args.count("model") ? args["model"].as<std::string>() : "");
  const GeneratorInputs in =
      SequenceInputs("kinect_v2", "camera", "adult_medium", *model);
  FingerpaintOptions fo;
  fo.frames = args["frames"].as<int>();
  if (fo.frames < 1) HT_THROW("--frames must be >= 1, got ", fo.frames);
  if (args.count("csv")) CheckWritable(args["csv"].as<std::string>(), "--csv");
  const std::vector<Eigen::VectorXd> poses =
      FingerpaintSequencePoses(in, in.model, fo, 2, 0);
  const std::vector<DepthImage> frames =
      RenderSequenceFrames(in, in.model, poses, fo.seed, 0);
  const std::vector<Eigen::Matrix3Xd> truth = TruthKeypoints(in.model, poses);
  std::ostringstream csv;
  csv << "backend,particles,generations,roi_ms,reinit_ms,fit_ms,total_ms,fps,"
         "mean_joint_error_mm\n";
  std::printf("%-8s %9s %11s %8s %9s %8s %9s %6s %10s\n", "backend",
              "particles", "generations", "roi ms", "reinit ms", "fit ms",
              "total ms", "fps", "error mm");
  std::stringstream backends(args["backends"].as<std::string>());
  for (std::string backend; std::getline(backends, backend, ',');) {
    for (const auto& [p, g] : settings) {
      TrackerOptions to;
      to.render = in.render;
      to.render.num_threads = args["threads"].as<int>();
      to.fitter.pso.particles = p;
      to.fitter.pso.generations = g;
      std::unique_ptr<Tracker> tracker;
      try {
        to.render.backend = ParseRenderBackend(backend);
        tracker = std::make_unique<Tracker>(model, in.model, in.camera, to);
      } catch (const Error& e) {
        std::printf("%-8s not available here: %s\n", backend.c_str(), e.what());
        break;
      }
      const SequenceEvalResult s =
          EvaluateSequence(tracker.get(), frames, truth, {});
      // Frames without a hand count as 10 cm off.
      double error = 0;
      for (double e : s.errors) error += std::isfinite(e) ? e : 0.1;
      const double n = double(frames.size());
      const TrackTimings& t = s.sum;
      const std::string name = tracker->renderer().Name();
      std::printf("%-8s %9d %11d %8.2f %9.2f %8.2f %9.2f %6.1f %10.1f\n",
                  name.c_str(), p, g, t.roi_ms / n, t.reinit_ms / n,
                  t.fit_ms / n, t.total_ms / n, 1000.0 * n / t.total_ms,
                  1e3 * error / n);
      csv << name << "," << p << "," << g << "," << t.roi_ms / n << ","
          << t.reinit_ms / n << "," << t.fit_ms / n << "," << t.total_ms / n
          << "," << 1000.0 * n / t.total_ms << "," << 1e3 * error / n << "\n";
    }
  }
  if (args.count("csv")) {
    WriteTextFile(args["csv"].as<std::string>(), csv.str());
  }
}

}  // namespace bench
}  // namespace handtrack
