// handtrack-bench fingerpaint: the paper's FINGERPAINT evaluation. Every
// sequence is tracked from automatic initialization; the fitted model's
// part labels are rendered and compared with the painted labels: per frame
// the per-label accuracy (share of a label's ground-truth pixels inferred
// as that label) averaged over the labels present; curves of the share of
// frames above each accuracy threshold (the paper's Fig. 10).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "bench_common.h"
#include "common/app_main.h"
#include "common/swarm_options.h"
#include "handtrack/dataset/fingerpaint_benchmark.h"
#include "handtrack/hand/kinematics.h"
#include "handtrack/hand/mesh_io.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/data_path.h"
#include "handtrack/io/depth_io.h"
#include "handtrack/track/tracker.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"
#include "handtrack/util/logging.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace handtrack {
namespace {

// Labels scored: palm and the five digits (FingerpaintLabelNames() 2..7).
// The forearm is left out: the RoI keeps only a little of it, and the
// painted forearm runs out of the frame.
constexpr int kFirstScored = 2, kLastScored = 7;

struct Sequence {
  std::string subject, name;
  fs::path dir;
  int frames = 0;
};

// Per-label accuracy of `inferred` (FINGERPAINT labels) against `truth`,
// averaged over the scored labels present in `truth`; -1 when none is.
double LabelAccuracy(const LabelImage& truth, const LabelImage& inferred,
                     std::vector<double>* per_label) {
  long hit[8] = {0}, total[8] = {0};
  for (size_t p = 0; p < truth.size(); ++p) {
    const int l = truth.data()[p];
    if (l < kFirstScored || l > kLastScored) continue;
    ++total[l];
    hit[l] += inferred.data()[p] == l;
  }
  double sum = 0;
  int present = 0;
  per_label->assign(kLastScored - kFirstScored + 1, NAN);
  for (int l = kFirstScored; l <= kLastScored; ++l) {
    if (total[l] == 0) continue;
    const double a = double(hit[l]) / total[l];
    (*per_label)[l - kFirstScored] = a;
    sum += a;
    ++present;
  }
  return present > 0 ? sum / present : -1.0;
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
      ("i,input", "FINGERPAINT benchmark folder", cxxopts::value<std::string>())
      ("o,out", "Results folder (must not exist; built as <out>.partial)",
       cxxopts::value<std::string>())
      ("m,model", "Reinitializer bundle (default: models/reinit/default.h5)",
       cxxopts::value<std::string>())
      ("particles", "PSO particles", cxxopts::value<int>()->default_value("100"))
      ("generations", "PSO generations", cxxopts::value<int>()->default_value("30"))
      ("subjects", "Only these subjects (comma-separated)",
       cxxopts::value<std::string>())
      ("frames", "Track only the first N frames of each sequence",
       cxxopts::value<int>())
      ("quick", "Smoke test: the first subject, 8 frames per sequence, 32 "
       "particles x 10 generations")
      ("resume", "Continue an interrupted run from <out>.partial (finished "
       "sequences are kept; an unfinished one is tracked again)")
      ("no-rerandomize", "Fitter without every-third-generation re-randomization")
      ("no-fill-holes", "RoI without filling of sensor dropouts (the paper's)")
      ("backend", "Renderer: cpu, egl or auto",
       cxxopts::value<std::string>()->default_value("auto"))
      ("threads", "Renderer threads (0 = all cores)",
       cxxopts::value<int>()->default_value("0"))
      ("seed", "Fitter seed", cxxopts::value<uint64_t>()->default_value("1"))
      ("quiet", "No progress output");
  // clang-format on
  AddSwarmOptions(cli);
  cxxopts::ParseResult args;
  if (!ParseOrHelp(cli, argc, argv, &args)) return;
  if (!args.count("input")) HT_THROW("--input is required");
  if (!args.count("out")) HT_THROW("--out is required");
  const fs::path input = args["input"].as<std::string>();
  const fs::path out = args["out"].as<std::string>();
  const bool resume = args.count("resume") > 0;
  const fs::path partial = bench::StartResults(out, resume);
  const bool quick = args.count("quick") > 0;
  if (!fs::is_directory(input)) HT_THROW(input.string(), ": no such folder");
  const json manifest = bench::ReadJson(input / "manifest.json");
  if (manifest.value("format", "") != "handtrack.benchmark" ||
      manifest.value("kind", "") != "fingerpaint") {
    HT_THROW((input / "manifest.json").string(),
             ": not a FINGERPAINT benchmark (format handtrack.benchmark, kind "
             "fingerpaint)");
  }
  const CameraIntrinsics camera =
      bench::CameraFromJson(manifest.at("camera"), input / "manifest.json");
  std::vector<std::string> subjects =
      manifest.at("subjects").get<std::vector<std::string>>();
  if (args.count("subjects")) {
    std::vector<std::string> wanted;
    std::stringstream list(args["subjects"].as<std::string>());
    for (std::string s; std::getline(list, s, ',');) {
      if (std::find(subjects.begin(), subjects.end(), s) == subjects.end()) {
        HT_THROW("--subjects: '", s, "' is not in ",
                 (input / "manifest.json").string());
      }
      wanted.push_back(s);
    }
    subjects = wanted;
  }
  if (quick) subjects.resize(1);
  int frames_per_sequence = manifest.at("frames_per_sequence").get<int>();
  if (quick) frames_per_sequence = std::min(frames_per_sequence, 8);
  if (args.count("frames")) {
    frames_per_sequence =
        std::min(frames_per_sequence, std::max(1, args["frames"].as<int>()));
  }
  std::vector<Sequence> sequences;
  for (const auto& subject : subjects) {
    for (const auto& name :
         manifest.at("sequences").get<std::vector<std::string>>()) {
      Sequence s{subject, name, input / subject / name, frames_per_sequence};
      for (int f = 0; f < s.frames; ++f) {
        char file[32];
        std::snprintf(file, sizeof(file), "%06d.png", f);
        for (const char* kind : {"depth", "labels"}) {
          if (!fs::exists(s.dir / kind / file)) {
            HT_THROW("frame file ", (s.dir / kind / file).string(),
                     " is missing");
          }
        }
      }
      sequences.push_back(s);
    }
  }
  const fs::path model_path = args.count("model")
                                  ? fs::path(args["model"].as<std::string>())
                                  : DataDir() / "models/reinit/default.h5";
  const auto model =
      std::make_shared<const ReinitModel>(ReinitModel::Load(model_path));
  const float z_bg = model->background_depth();

  TrackerOptions options;
  options.render.backend =
      ParseRenderBackend(args["backend"].as<std::string>());
  options.render.num_threads = args["threads"].as<int>();
  options.fitter.pso.particles = quick ? 32 : args["particles"].as<int>();
  options.fitter.pso.generations = quick ? 10 : args["generations"].as<int>();
  ApplySwarmOptions(args, &options.fitter.pso);
  options.fitter.rerandomize = !args.count("no-rerandomize");
  if (args.count("no-fill-holes")) options.roi.fill_passes = 0;
  options.seed = args["seed"].as<uint64_t>();
  options.fitter.pso.seed = options.seed;

  // A fresh run that fails on bad input leaves nothing behind; an
  // interrupted one (killed) leaves <out>.partial for --resume.
  double seconds = 0;
  bench::WriteResultsFolder(partial, out, [&] {
    fs::create_directories(partial);
    const json config = {{"tool", "handtrack-bench fingerpaint"},
                         {"input", input.string()},
                         {"model", model_path.string()},
                         {"subjects", subjects},
                         {"frames_per_sequence", frames_per_sequence},
                         {"particles", options.fitter.pso.particles},
                         {"generations", options.fitter.pso.generations},
                         {"pso", bench::PsoJson(options.fitter.pso)},
                         {"rerandomize", options.fitter.rerandomize},
                         {"seed", options.seed},
                         {"fill_holes", options.roi.fill_passes > 0},
                         {"quick", quick}};
    bench::WriteRunConfig(partial, config, resume);

    const ProgressFn progress =
        args.count("quiet") ? ProgressFn() : MakeConsoleProgress("fingerpaint");
    const long total = long(sequences.size()) * frames_per_sequence;
    long done_total = 0;
    json results = json::array();
    std::ostringstream curves;
    curves << "subject,sequence,threshold,frames_above\n";
    const auto start = std::chrono::steady_clock::now();
    for (const Sequence& seq : sequences) {
      const fs::path dir = partial / seq.subject / seq.name;
      const fs::path csv_path = dir / "per_frame.csv";
      std::vector<double> accuracy;
      double track_ms = 0;
      long lost = 0;
      if (resume && fs::exists(dir / "done")) {
        // A finished sequence: read its accuracies back.
        std::ifstream in(csv_path);
        std::string line;
        std::getline(in, line);
        while (std::getline(in, line)) {
          std::stringstream row(line);
          std::string cell;
          std::getline(row, cell, ',');  // frame
          std::getline(row, cell, ',');
          accuracy.push_back(std::stod(cell));
          std::getline(row, cell, ',');
          lost += cell == "1";
          std::getline(row, cell, ',');
          track_ms += std::stod(cell);
        }
        if (int(accuracy.size()) != seq.frames) {
          HT_THROW(csv_path.string(), ": ", accuracy.size(),
                   " frames, expected ", seq.frames);
        }
        done_total += seq.frames;
        if (progress) progress(done_total, total);
      } else {
        fs::create_directories(dir);
        HandModel hand = LoadHandModel(ResolveHandMesh(seq.subject));
        Tracker tracker(model, hand, camera, options);
        std::ostringstream rows;
        // accuracy: the mean per-label accuracy; nan without a painted hand.
        rows << "frame,accuracy,lost,track_ms";
        for (int l = kFirstScored; l <= kLastScored; ++l) {
          rows << "," << FingerpaintLabelNames()[l];
        }
        rows << "\n";
        for (int f = 0; f < seq.frames; ++f) {
          char file[32];
          std::snprintf(file, sizeof(file), "%06d.png", f);
          const DepthImage depth =
              ReadDepthPng16(seq.dir / "depth" / file, z_bg);
          const LabelImage truth = ReadLabelPng(seq.dir / "labels" / file);
          if (truth.width() != depth.width() ||
              truth.height() != depth.height()) {
            HT_THROW((seq.dir / "labels" / file).string(), ": labels are ",
                     truth.width(), "x", truth.height(), ", the depth frame ",
                     depth.width(), "x", depth.height());
          }
          const TrackResult r = tracker.Track(depth);
          LabelImage inferred(depth.width(), depth.height(), 0);
          if (r.hand_found) {
            PoseBatch batch;
            batch.Append(SkinningMatrices(
                hand.skeleton,
                ForwardKinematics(hand.skeleton, hand.layout(), r.pose)));
            std::vector<DepthImage> depths;
            std::vector<LabelImage> labels;
            tracker.renderer().Render(RenderView::FullImage(camera), batch,
                                      &depths, &labels);
            inferred = labels[0];
            for (uint8_t& l : inferred.pixels())
              l = uint8_t(FingerpaintLabel(l));
          }
          std::vector<double> per_label;
          double a = LabelAccuracy(truth, inferred, &per_label);
          if (a < 0) a = NAN;  // no painted hand in view
          accuracy.push_back(a);
          lost += r.lost;
          track_ms += r.timings.total_ms;
          rows << f << "," << a << "," << r.lost << "," << r.timings.total_ms;
          for (double x : per_label) rows << "," << x;
          rows << "\n";
          if (progress) progress(++done_total, total);
        }
        WriteTextFile(csv_path, rows.str());
        WriteTextFile(dir / "done", "");
      }
      // Frames without a painted hand are left out of the shares.
      std::vector<double> scored;
      for (double a : accuracy) {
        if (!std::isnan(a)) scored.push_back(a);
      }
      auto above = [&](double t) {
        long n = 0;
        for (double a : scored) n += a > t;
        return scored.empty() ? 0.0 : double(n) / scored.size();
      };
      for (int i = 0; i <= 100; ++i) {
        curves << seq.subject << "," << seq.name << "," << i / 100.0 << ","
               << above(i / 100.0) << "\n";
      }
      double mean = 0;
      for (double a : scored) mean += a;
      mean = scored.empty() ? 0.0 : mean / scored.size();
      results.push_back({{"subject", seq.subject},
                         {"sequence", seq.name},
                         {"frames", seq.frames},
                         {"scored_frames", scored.size()},
                         {"mean_accuracy", mean},
                         {"frames_above_0.5", above(0.5)},
                         {"lost", lost},
                         {"ms_per_frame", track_ms / seq.frames}});
      std::printf(
          "%-14s %-9s %d frames: mean label accuracy %.3f, %.1f%% of frames "
          "above 0.5, %ld lost, %.1f ms per frame\n",
          seq.subject.c_str(), seq.name.c_str(), seq.frames, mean,
          100 * above(0.5), lost, track_ms / seq.frames);
    }
    WriteTextFile(partial / "curves.csv", curves.str());
    seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
            .count();
    WriteTextFile(partial / "results.json", json{{"benchmark", "fingerpaint"},
                                                 {"config", config},
                                                 {"sequences", results},
                                                 {"seconds", seconds}}
                                                    .dump(2) +
                                                "\n");
  });
  std::printf("results in %s (%.0f s)\n", out.c_str(), seconds);
}

}  // namespace handtrack
