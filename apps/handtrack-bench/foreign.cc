// handtrack-bench foreign: the foreign-hand benchmark (issue 15). Tracks
// every sequence of a set built by `handtrack-make-benchmark foreign` with
// the hand a new user would have (--hand, default adult_medium) and, for
// comparison, with the subject's true model (<subject>/hand.glb), and
// reports mean joint error, frames under --good and frames with a hand
// found, per subject and sequence and summed per sequence kind.
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/app_main.h"
#include "common/tracker_flags.h"
#include "handtrack/dataset/fingerpaint_benchmark.h"
#include "handtrack/eval/results_folder.h"
#include "handtrack/eval/sequence_eval.h"
#include "handtrack/hand/kinematics.h"
#include "handtrack/hand/mesh_io.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/data_path.h"
#include "handtrack/io/depth_io.h"
#include "handtrack/track/calibration.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"
#include "run_config.h"
#include "subcommands.h"

namespace handtrack {
namespace bench {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::vector<std::string> SplitList(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream in(list);
  for (std::string s; std::getline(in, s, ',');) {
    if (!s.empty()) out.push_back(s);
  }
  return out;
}

// Sums of one group of runs (a subject, a sequence kind, all).
struct Tally {
  double error_sum = 0;  // metres, over frames with a hand
  long with_hand = 0, good = 0, frames = 0;
  void Add(const SequenceEvalResult& r) {
    for (double e : r.errors) {
      ++frames;
      if (!std::isfinite(e)) continue;
      error_sum += e;
      ++with_hand;
    }
    good += r.good;
  }
  std::string Cells() const {
    char s[128];
    std::snprintf(s, sizeof(s), "%.1f mm | %.1f %% | %.1f %%",
                  with_hand ? 1e3 * error_sum / double(with_hand) : NAN,
                  100.0 * double(good) / double(std::max(frames, 1L)),
                  100.0 * double(with_hand) / double(std::max(frames, 1L)));
    return s;
  }
};

}  // namespace

void Foreign(int argc, char** argv) {
  cxxopts::Options cli(
      "handtrack-bench foreign",
      "The foreign-hand benchmark: track every sequence of a set built by "
      "`handtrack-make-benchmark foreign` from automatic initialization, "
      "with --hand (the hand a new user starts with), with the subject's "
      "true model (<subject>/hand.glb) and with --hand calibrated on the "
      "sequence's first frames (docs/calibration.md); report mean joint "
      "error "
      "against the subject's own skeleton, frames under --good and frames "
      "with a hand found. Writes results.json, results.csv and summary.md. "
      "With --side left the set's frames and truth are mirrored into left "
      "hands.");
  // clang-format off
  cli.add_options()
      ("hand", "Hand the tracker is given: a .glb path or a name in models/hands/",
       cxxopts::value<std::string>()->default_value("adult_medium"))
      ("modes", "Runs per sequence, comma-separated: given (--hand as it is), "
       "true (the subject's true model), calibrated (--hand calibrated on the "
       "sequence's first --calibrate-frames frames, then tracked), sized "
       "(--hand scaled to the subject's true overall size: what a perfect "
       "size-only calibration would give)",
       cxxopts::value<std::string>()->default_value("given,true,calibrated"))
      ("calibrate-frames", "Calibrated runs: calibrate on the first N frames",
       cxxopts::value<int>()->default_value("100"))
      ("calibration-samples", "Calibrated runs: frames the shape is fitted to",
       cxxopts::value<int>()->default_value("16"))
      ("calibration-rounds", "Calibrated runs: shape steps",
       cxxopts::value<int>()->default_value("4"))
      ("calibration-digit-rounds", "Calibrated runs: rounds of the digit-length "
       "search with refits (docs/calibration.md, step 2b; 0 = off)",
       cxxopts::value<int>()->default_value("0"))
      ("calibration-local-rounds", "Calibrated runs: rounds of the digit-length "
       "search with each digit's own angles refitted (docs/calibration.md, "
       "step 2c; 0 = off)",
       cxxopts::value<int>()->default_value(
           std::to_string(CalibrationOptions().local_rounds)))
      ("calibration-width-rounds", "Calibrated runs: rounds of the width "
       "search with refits (docs/calibration.md, step 2d; 0 = off)",
       cxxopts::value<int>()->default_value(
           std::to_string(CalibrationOptions().width_rounds)))
      ("calibration-radius-rounds", "Calibrated runs: rounds of the "
       "digit-radius search with refits (docs/calibration.md, step 2e; 0 = "
       "off)",
       cxxopts::value<int>()->default_value(
           std::to_string(CalibrationOptions().radius_rounds)))
      ("no-hand-scale", "Calibrated runs: no wrist scale (hand against forearm)")
      ("no-digit-scales", "Calibrated runs: no per-digit scales")
      ("no-segment-scales", "Calibrated runs: no second-joint scales")
      ("subjects", "Only these subjects (comma-separated)",
       cxxopts::value<std::string>())
      ("sequences", "Only these sequences (comma-separated)",
       cxxopts::value<std::string>())
      ("frames", "Track only the first N frames of each sequence",
       cxxopts::value<int>())
      ("seeds", "Run every sequence and mode once per fitter seed, comma-separated "
       "(the tallies are over all of them: single runs move by millimetres "
       "with the seed); default: --seed",
       cxxopts::value<std::string>())
      ("good", "A frame is good when its mean joint error is below this, metres",
       cxxopts::value<double>()->default_value("0.03"));
  // clang-format on
  AddResultsFolderFlags(cli, "foreign-hand");
  AddTrackerFlags(cli);
  cxxopts::ParseResult args;
  if (!ParseOrHelp(cli, argc, argv, &args, {"input", "out"})) return;
  const fs::path input = args["input"].as<std::string>();
  const FingerpaintManifest manifest = ReadFingerpaintManifest(input);
  std::vector<std::string> subjects = manifest.subjects;
  if (args.count("subjects")) {
    subjects = SplitList(args["subjects"].as<std::string>());
    for (const auto& s : subjects) {
      if (std::find(manifest.subjects.begin(), manifest.subjects.end(), s) ==
          manifest.subjects.end()) {
        HT_THROW("--subjects: '", s, "' is not in ",
                 manifest.manifest.string());
      }
    }
  }
  std::vector<std::string> kinds = manifest.sequences;
  if (args.count("sequences")) {
    kinds = SplitList(args["sequences"].as<std::string>());
    for (const auto& k : kinds) {
      if (std::find(manifest.sequences.begin(), manifest.sequences.end(), k) ==
          manifest.sequences.end()) {
        HT_THROW("--sequences: '", k, "' is not in ",
                 manifest.manifest.string());
      }
    }
  }
  int frames = manifest.frames_per_sequence;
  if (args.count("frames")) {
    const int n = args["frames"].as<int>();
    if (n < 1) HT_THROW("--frames must be >= 1, got ", n);
    frames = std::min(frames, n);
  }
  const double good = args["good"].as<double>();
  if (!(good > 0)) HT_THROW("--good must be positive, got ", good);
  const std::vector<std::string> modes =
      SplitList(args["modes"].as<std::string>());
  for (const auto& m : modes) {
    if (m != "given" && m != "true" && m != "calibrated" && m != "sized") {
      HT_THROW("--modes: '", m, "' is not given, true, calibrated or sized");
    }
  }
  if (modes.empty()) HT_THROW("--modes names no run");
  std::vector<uint64_t> seeds;
  if (args.count("seeds")) {
    for (const std::string& t : SplitList(args["seeds"].as<std::string>())) {
      char* end = nullptr;
      errno = 0;
      const unsigned long long v = std::strtoull(t.c_str(), &end, 10);
      if (t.empty() || t[0] == '-' || *end != '\0' || errno != 0) {
        HT_THROW("--seeds: '", t, "' is not a non-negative integer");
      }
      if (std::find(seeds.begin(), seeds.end(), uint64_t(v)) != seeds.end()) {
        HT_THROW("--seeds: ", t, " is given twice");
      }
      seeds.push_back(uint64_t(v));
    }
    if (seeds.empty()) HT_THROW("--seeds names no seed");
  }
  auto has_mode = [&](const char* m) {
    return std::find(modes.begin(), modes.end(), m) != modes.end();
  };
  // Truth models are needed for the true runs and for the calibrated
  // runs' shape errors.
  const bool true_shape =
      has_mode("true") || has_mode("calibrated") || has_mode("sized");
  CalibrationOptions calibration;
  calibration.frames = args["calibration-samples"].as<int>();
  calibration.rounds = args["calibration-rounds"].as<int>();
  calibration.digit_rounds = args["calibration-digit-rounds"].as<int>();
  calibration.local_rounds = args["calibration-local-rounds"].as<int>();
  calibration.width_rounds = args["calibration-width-rounds"].as<int>();
  calibration.radius_rounds = args["calibration-radius-rounds"].as<int>();
  calibration.hand_scale = !args.count("no-hand-scale");
  calibration.digit_scales = !args.count("no-digit-scales");
  calibration.segment_scales = !args.count("no-segment-scales");
  const int calibrate_frames = args["calibrate-frames"].as<int>();
  if (calibrate_frames < 3) {
    HT_THROW("--calibrate-frames must be >= 3, got ", calibrate_frames);
  }
  {
    const std::string bad = calibration.Validate();
    if (!bad.empty()) HT_THROW("--calibration-samples: ", bad);
  }
  std::vector<FingerpaintSequence> sequences;
  for (const FingerpaintSequence& seq :
       FingerpaintSequences(manifest, subjects, frames)) {
    if (std::find(kinds.begin(), kinds.end(), seq.name) != kinds.end()) {
      sequences.push_back(seq);
    }
  }
  // Every input is checked before the long run starts.
  const fs::path given_path = ResolveHandMesh(args["hand"].as<std::string>());
  HandModel given = LoadHandModel(given_path);
  given.limits = DefaultJointLimits();
  std::map<std::string, HandModel> truth_models;
  if (true_shape) {
    for (const auto& s : subjects) {
      const fs::path glb = manifest.dir / s / "hand.glb";
      CheckFileExists(glb, "true model of subject '" + s + "'");
      truth_models[s] = LoadHandModel(glb);
      truth_models[s].limits = DefaultJointLimits();
    }
  }
  const fs::path model_path = args.count("model")
                                  ? fs::path(args["model"].as<std::string>())
                                  : DataDir() / "models/reinit/default.h5";
  const auto model =
      std::make_shared<const ReinitModel>(ReinitModel::Load(model_path));
  TrackerOptions options = TrackerOptionsFromFlags(args);
  options.render.background_depth = model->background_depth();
  if (seeds.empty()) seeds = {options.seed};  // no --seeds: --seed
  const float z_bg = model->background_depth();
  const ResultsFolder folder(args["out"].as<std::string>(), false);

  double seconds = 0;
  std::string summary;
  folder.Write([&] {
    const json config = {{"tool", "handtrack-bench foreign"},
                         {"input", input.string()},
                         {"model", model_path.string()},
                         {"hand", given_path.string()},
                         {"modes", modes},
                         {"calibrate_frames", calibrate_frames},
                         {"calibration_samples", calibration.frames},
                         {"calibration_rounds", calibration.rounds},
                         {"calibration_digit_rounds", calibration.digit_rounds},
                         {"calibration_local_rounds", calibration.local_rounds},
                         {"calibration_width_rounds", calibration.width_rounds},
                         {"calibration_radius_rounds", calibration.radius_rounds},
                         {"hand_scale", calibration.hand_scale},
                         {"digit_scales", calibration.digit_scales},
                         {"segment_scales", calibration.segment_scales},
                         {"subjects", subjects},
                         {"sequences", kinds},
                         {"frames_per_sequence", frames},
                         {"good", good},
                         {"seeds", seeds},
                         {"tracker", TrackerJson(options)}};
    folder.WriteConfig(config);
    const ProgressFn progress =
        args.count("quiet") ? ProgressFn() : MakeConsoleProgress("foreign");
    const long total =
        long(sequences.size() * modes.size() * seeds.size()) * frames;
    long done = 0;
    json results = json::array();
    std::string csv =
        "subject,sequence,hand,frames,mean_mm,median_mm,good_pct,found_pct,"
        "lost,ms_per_frame,size_error_pct,bone_error_mm,max_bone_error_mm,"
        "seed\n";
    // (mode, group) -> tally; groups: each kind, "all", each subject.
    std::map<std::pair<std::string, std::string>, Tally> tallies;
    const auto start = std::chrono::steady_clock::now();
    for (const FingerpaintSequence& seq : sequences) {
      std::vector<DepthImage> depth;
      for (int f = 0; f < seq.frames; ++f) {
        depth.push_back(ReadDepthPng16(seq.FramePath("depth", f), z_bg));
      }
      std::vector<Eigen::Matrix3Xd> truth = ReadFingerpaintTruth(seq);
      if (options.side == HandSide::kLeft) {
        // --side left: the set's right hands mirrored into left ones (seen
        // through the mirrored camera, which is the same camera when its
        // principal point is centred, as kinect_v2's is).
        for (DepthImage& d : depth) d = MirrorImage(d);
        for (Eigen::Matrix3Xd& t : truth) t.row(0) *= -1.0;
      }
      for (const std::string& mode : modes) {
        for (const uint64_t seed : seeds) {
          const HandModel& hand =
              mode == "true" ? truth_models.at(seq.subject) : given;
          TrackerOptions seeded = options;
          seeded.seed = seeded.fitter.pso.seed = seed;
          CalibrationOptions calibration_seeded = calibration;
          calibration_seeded.seed = seed;
          Tracker tracker(model, hand, manifest.camera, seeded);
          double size_error = NAN, bone_error = NAN, max_bone_error = NAN;
          nlohmann::json bones;  // calibrated runs: per-bone lengths, mm
          // A run with a shape (calibrated or sized): its size and digit bones
          // against the truth.
          auto shape_errors = [&](const Eigen::VectorXd& shape) {
            const HandModel& truth_model = truth_models.at(seq.subject);
            size_error =
                100.0 *
                (HandSizeRatio(hand, shape) / HandSizeRatio(truth_model) - 1);
            const std::vector<double> want = DigitBoneLengths(truth_model);
            const std::vector<double> got =
                DigitBoneLengths(BakeShape(hand, shape));
            bone_error = max_bone_error = 0;
            for (size_t b = 0; b < want.size(); ++b) {
              const double e = std::abs(want[b] - got[b]) * 1e3;
              bone_error += e / double(want.size());
              max_bone_error = std::max(max_bone_error, e);
            }
            return std::make_pair(want, got);
          };
          if (mode == "sized") {
            // The given hand uniformly scaled to the truth's size
            // (HandSizeRatio is linear in the global scale).
            Eigen::VectorXd shape = hand.layout().RestPose();
            shape.segment<3>(PoseLayout::kGlobalScale)
                .setConstant(HandSizeRatio(truth_models.at(seq.subject)) /
                             HandSizeRatio(hand));
            tracker.SetShape(shape);
            shape_errors(shape);
          }
          if (mode == "calibrated") {
            const long n = std::min<long>(calibrate_frames, long(depth.size()));
            const CalibrationResult c = CalibrateShape(
                &tracker, [&](long i) { return depth[i]; }, n,
                calibration_seeded);
            const HandModel& truth_model = truth_models.at(seq.subject);
            const auto [want, got] = shape_errors(c.shape);
            // What calibrating the size alone would give: the given hand's
            // bones scaled by the true size ratio.
            const double true_ratio =
                HandSizeRatio(truth_model) / HandSizeRatio(hand);
            std::vector<double> size_only = DigitBoneLengths(hand);
            for (double& b : size_only) b *= true_ratio;
            auto mm = [](std::vector<double> v) {
              for (double& x : v) x = std::round(x * 1e4) / 10.0;
              return v;
            };
            bones = {{"true", mm(want)},
                     {"calibrated", mm(got)},
                     {"given_at_true_size", mm(size_only)},
                     {"shape",
                      std::vector<double>(c.shape.data(),
                                          c.shape.data() + c.shape.size())},
                     {"digit_radii", c.digit_radii}};
          }
          SequenceEvalOptions eval;
          eval.good = good;
          const SequenceEvalResult r =
              EvaluateSequence(&tracker, depth, truth, eval,
                               [&](int, const TrackResult&, double) {
                                 if (progress) progress(++done, total);
                               });
          const std::string hand_name = mode == "given" ? hand.name : mode;
          const double n = double(seq.frames);
          const double found = 100.0 * double(r.FramesWithHand()) / n;
          const double ms = r.sum.total_ms / n;
          results.push_back({{"subject", seq.subject},
                             {"sequence", seq.name},
                             {"hand", hand_name},
                             {"frames", seq.frames},
                             {"mean_mm", r.MeanError() * 1e3},
                             {"median_mm", r.MedianError() * 1e3},
                             {"good_pct", 100.0 * double(r.good) / n},
                             {"found_pct", found},
                             {"lost", r.lost},
                             {"ms_per_frame", ms},
                             {"size_error_pct", size_error},
                             {"bone_error_mm", bone_error},
                             {"max_bone_error_mm", max_bone_error},
                             {"seed", seed}});
          if (!bones.is_null()) results.back()["bone_lengths_mm"] = bones;
          csv += StrCat(seq.subject, ",", seq.name, ",", hand_name, ",",
                        seq.frames, ",", r.MeanError() * 1e3, ",",
                        r.MedianError() * 1e3, ",", 100.0 * double(r.good) / n,
                        ",", found, ",", r.lost, ",", ms, ",", size_error, ",",
                        bone_error, ",", max_bone_error, ",", seed, "\n");
          for (const std::string& group :
               {seq.name, std::string("all"), "subject " + seq.subject}) {
            tallies[{mode, group}].Add(r);
          }
          if (args.count("quiet") == 0) std::fprintf(stderr, "\n");
          const std::string label =
              seeds.size() > 1 ? StrCat(hand_name, " s", seed) : hand_name;
          std::printf(
              "%-14s %-9s %-13s mean joint error %6.1f mm, %5.1f%% of frames "
              "under %.0f mm, hand found in %5.1f%%, %.1f ms per frame\n",
              seq.subject.c_str(), seq.name.c_str(), label.c_str(),
              r.MeanError() * 1e3, 100.0 * double(r.good) / n, good * 1e3,
              found, ms);
          if (mode == "calibrated" || mode == "sized") {
            std::printf(
                "%-14s %-9s %s size %+.1f%% from the truth, bones off "
                "by %.1f mm on average (at most %.1f mm)\n",
                seq.subject.c_str(), seq.name.c_str(), label.c_str(),
                size_error, bone_error, max_bone_error);
          }
          std::fflush(stdout);
        }
      }
    }
    // summary.md: per group, each mode's cells.
    summary = "| sequences |";
    std::string rule = "|---|";
    for (const std::string& m : modes) {
      const std::string name = m == "given" ? given.name : m;
      summary += StrCat(" ", name, ": mean joint error | under ", good * 1e3,
                        " mm | hand found |");
      rule += "---|---|---|";
    }
    summary += "\n" + rule + "\n";
    std::vector<std::string> groups = kinds;
    groups.push_back("all");
    for (const auto& s : subjects) groups.push_back("subject " + s);
    for (const std::string& g : groups) {
      summary += "| " + g + " |";
      for (const std::string& m : modes) {
        summary += " " + tallies[{m, g}].Cells() + " |";
      }
      summary += "\n";
    }
    WriteTextFile(folder.work() / "results.csv", csv);
    WriteTextFile(folder.work() / "summary.md", summary);
    seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
            .count();
    folder.WriteResults("foreign", config, "runs", results, seconds);
  });
  std::printf("\n%s\nresults in %s (%.0f s)\n", summary.c_str(),
              folder.out().c_str(), seconds);
}

}  // namespace bench
}  // namespace handtrack
