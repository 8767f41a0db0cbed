// handtrack-bench fingerpaint: the paper's FINGERPAINT evaluation. Every
// sequence is tracked from automatic initialization and the fitted hand's
// part labels are scored against the painted labels (LabelAccuracy); curves
// of the share of frames above each accuracy threshold (the paper's
// Fig. 10).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/app_main.h"
#include "common/tracker_flags.h"
#include "handtrack/eval/fingerpaint_eval.h"
#include "handtrack/eval/results_folder.h"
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
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// --subjects (each in the manifest), or all; --quick: the first.
std::vector<std::string> Subjects(const cxxopts::ParseResult& args,
                                  const FingerpaintManifest& manifest,
                                  bool quick) {
  std::vector<std::string> subjects = manifest.subjects;
  if (args.count("subjects")) {
    std::vector<std::string> wanted;
    std::stringstream list(args["subjects"].as<std::string>());
    for (std::string s; std::getline(list, s, ',');) {
      if (std::find(subjects.begin(), subjects.end(), s) == subjects.end()) {
        HT_THROW("--subjects: '", s, "' is not in ",
                 manifest.manifest.string());
      }
      wanted.push_back(s);
    }
    subjects = wanted;
  }
  if (quick) subjects.resize(1);
  return subjects;
}

}  // namespace

void Fingerpaint(int argc, char** argv) {
  cxxopts::Options cli(
      "handtrack-bench fingerpaint",
      "The paper's FINGERPAINT evaluation: track every sequence of a "
      "FINGERPAINT set (handtrack-make-benchmark fingerpaint) from automatic "
      "initialization, render the fitted hand's part labels and score them "
      "against the painted labels (per-label accuracy of palm and digits, "
      "averaged per frame); write per-frame CSVs, curves of the share of "
      "frames above each accuracy threshold per subject and sequence, and "
      "results.json.");
  // clang-format off
  cli.add_options()
      ("subjects", "Only these subjects (comma-separated)",
       cxxopts::value<std::string>())
      ("frames", "Track only the first N frames of each sequence",
       cxxopts::value<int>())
      ("quick", "Smoke test: the first subject, 8 frames per sequence, 32 "
       "particles x 10 generations unless given")
      ("resume", "Continue an interrupted run from <out>.partial (finished "
       "sequences are kept; an unfinished one is tracked again)");
  // clang-format on
  AddResultsFolderFlags(cli, "FINGERPAINT");
  AddTrackerFlags(cli);
  cxxopts::ParseResult args;
  if (!ParseOrHelp(cli, argc, argv, &args, {"input", "out"})) return;
  const fs::path input = args["input"].as<std::string>();
  const ResultsFolder folder(args["out"].as<std::string>(),
                             args.count("resume") > 0);
  const bool quick = args.count("quick") > 0;
  const FingerpaintManifest manifest = ReadFingerpaintManifest(input);
  const std::vector<std::string> subjects = Subjects(args, manifest, quick);
  int frames_per_sequence = manifest.frames_per_sequence;
  if (quick) frames_per_sequence = std::min(frames_per_sequence, 8);
  if (args.count("frames")) {
    const int frames = args["frames"].as<int>();
    if (frames < 1) HT_THROW("--frames must be >= 1, got ", frames);
    frames_per_sequence = std::min(frames_per_sequence, frames);
  }
  const std::vector<FingerpaintSequence> sequences =
      FingerpaintSequences(manifest, subjects, frames_per_sequence);
  const fs::path model_path = args.count("model")
                                  ? fs::path(args["model"].as<std::string>())
                                  : DataDir() / "models/reinit/default.h5";
  const auto model =
      std::make_shared<const ReinitModel>(ReinitModel::Load(model_path));
  const TrackerOptions options = TrackerOptionsFromFlags(
      args, quick ? QuickTrackerOptions() : TrackerOptions());

  // A fresh run that fails on bad input leaves nothing behind; an
  // interrupted one (killed) leaves <out>.partial for --resume.
  double seconds = 0;
  folder.Write([&] {
    const json config = {{"tool", "handtrack-bench fingerpaint"},
                         {"input", input.string()},
                         {"model", model_path.string()},
                         {"subjects", subjects},
                         {"frames_per_sequence", frames_per_sequence},
                         {"quick", quick},
                         {"tracker", TrackerJson(options)}};
    folder.WriteConfig(config);
    const ProgressFn progress =
        args.count("quiet") ? ProgressFn() : MakeConsoleProgress("fingerpaint");
    const long total = long(sequences.size()) * frames_per_sequence;
    long done = 0;
    json results = json::array();
    std::string curves = "subject,sequence,threshold,frames_above\n";
    const auto start = std::chrono::steady_clock::now();
    for (const FingerpaintSequence& seq : sequences) {
      const fs::path dir = folder.work() / seq.subject / seq.name;
      FingerpaintSequenceResult r;
      if (folder.resume() && fs::exists(dir / "done")) {
        r = ReadFingerpaintSequenceResult(dir / "per_frame.csv", seq.frames);
        done += seq.frames;
        if (progress) progress(done, total);
      } else {
        const HandModel hand = LoadHandModel(ResolveHandMesh(seq.subject));
        r = EvaluateFingerpaintSequence(model, hand, manifest.camera, options,
                                        seq, dir, [&] {
                                          if (progress) progress(++done, total);
                                        });
      }
      curves += r.CurveRows(seq);
      results.push_back(r.Json(seq));
      std::printf(
          "%-14s %-9s %d frames: mean label accuracy %.3f, %.1f%% of frames "
          "above 0.5, %ld lost, %.1f ms per frame\n",
          seq.subject.c_str(), seq.name.c_str(), seq.frames, r.MeanAccuracy(),
          100 * r.Above(0.5), r.lost, r.track_ms / seq.frames);
    }
    WriteTextFile(folder.work() / "curves.csv", curves);
    seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
            .count();
    folder.WriteResults("fingerpaint", config, "sequences", results, seconds);
  });
  std::printf("results in %s (%.0f s)\n", folder.out().c_str(), seconds);
}

}  // namespace bench
}  // namespace handtrack
