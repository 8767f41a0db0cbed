// handtrack-bench track: tracks a generated FINGERPAINT-style sequence
// (optionally with a forced loss: the hand jumps and turns over) and
// reports joint errors, losses, recovery and per-stage times.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "common/app_main.h"
#include "common/tracker_flags.h"
#include "handtrack/eval/sequence_eval.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/data_path.h"
#include "handtrack/util/error.h"
#include "handtrack/util/output.h"
#include "sequence_input.h"
#include "subcommands.h"

namespace handtrack {
namespace bench {
namespace {

namespace fs = std::filesystem;

void AddFlags(cxxopts::Options& cli) {
  // clang-format off
  cli.add_options()
      ("m,model", "Reinitializer bundle (default: models/reinit/default.h5)",
       cxxopts::value<std::string>())
      ("sequence", "global, poses or combined",
       cxxopts::value<std::string>()->default_value("combined"))
      ("frames", "Frames to track", cxxopts::value<int>()->default_value("300"))
      ("distance", "Mean hand distance, metres",
       cxxopts::value<double>()->default_value("0.7"))
      ("sequence-seed", "Seed of the generated sequence",
       cxxopts::value<uint64_t>()->default_value("3003"))
      ("jump-at", "Forced loss: from this frame on the hand is --jump metres "
       "to the side and turned over (-1 = none)",
       cxxopts::value<int>()->default_value("-1"))
      ("jump", "Forced loss: sideways jump, metres",
       cxxopts::value<double>()->default_value("0.3"))
      ("roi-size", "RoI tile size S (must match the model)",
       cxxopts::value<int>()->default_value("64"))
      ("no-ages", "Ablation: one swarm, no particle ages")
      ("no-finger-adjust", "Ablation: no per-generation finger adjustments")
      ("no-reinit", "Ablation: no reinitializer draws (perturbations and "
       "splices only; needs a tracked start)")
      ("good", "A frame is good when its mean joint error is below this, metres",
       cxxopts::value<double>()->default_value("0.03"))
      ("csv", "Append a result row to this CSV", cxxopts::value<std::string>())
      ("per-frame", "Print every frame's error")
      ("tracker-hand", "Hand mesh the tracker is given, a .glb path or a name "
       "in models/hands/ (default: --hand, the one the sequence is rendered "
       "with): e.g. the same shape with fewer triangles",
       cxxopts::value<std::string>());
  // clang-format on
  AddSceneFlags(cli);
  AddTrackerFlags(cli);
}

// The shared tracker flags (and --config), then this tool's ablations; the
// tracker renders like the sequence, with the model's background depth.
TrackerOptions Options(const cxxopts::ParseResult& args, float z_bg) {
  TrackerOptions to = TrackerOptionsFromFlags(args);
  to.render.background_depth = z_bg;
  to.roi.size = args["roi-size"].as<int>();
  to.fitter.pso.use_ages = !args.count("no-ages");
  to.fitter.adjust_fingers = !args.count("no-finger-adjust");
  to.use_reinitializer = !args.count("no-reinit");
  const std::string problem = to.Validate();
  if (!problem.empty()) HT_THROW(problem);
  return to;
}

// Frames from --jump-at on: the hand --jump metres to the side, turned over.
void ForceLoss(const cxxopts::ParseResult& args, const PoseLayout& layout,
               std::vector<Eigen::VectorXd>* poses) {
  const int jump_at = args["jump-at"].as<int>();
  for (int f = std::max(jump_at, 0); jump_at >= 0 && f < int(poses->size());
       ++f) {
    Eigen::VectorXd& pose = (*poses)[f];
    pose.segment<3>(layout.kTranslation) -=
        Eigen::Vector3d(args["jump"].as<double>(), 0, 0);
    layout.SetRotation(
        Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY())) *
            layout.Rotation(pose),
        &pose);
  }
}

// --per-frame: a frame's error, the rotation and wrist errors and the
// golden energy of the true pose.
void PrintFrame(Tracker& tracker, const HandModel& hand, int f,
                const TrackResult& r, double e, const Eigen::VectorXd& truth) {
  const PoseLayout& layout = hand.layout();
  const double truth_energy = EnergyOnFittedTile(tracker, hand, truth, r);
  double rot_deg = NAN, wrist_mm = NAN;
  if (r.hand_found) {
    rot_deg = layout.Rotation(r.pose).angularDistance(layout.Rotation(truth)) *
              180.0 / M_PI;
    wrist_mm =
        (PoseLayout::Translation(r.pose) - PoseLayout::Translation(truth))
            .norm() *
        1e3;
  }
  std::printf(
      "frame %4d: error %7.1f mm (rotation %5.1f deg, wrist %5.1f mm), "
      "energy %.1f (truth %.1f), confidence %.2f, %6.1f ms%s%s\n",
      f, e * 1e3, rot_deg, wrist_mm, r.energy, truth_energy, r.confidence,
      r.timings.total_ms, r.lost ? ", lost: " : "",
      r.lost ? r.reason.c_str() : "");
}

void PrintSummary(const cxxopts::ParseResult& args, const std::string& kind,
                  const std::string& hand, const FingerpaintOptions& fo,
                  const TrackerOptions& to, const SequenceEvalResult& s) {
  const int n = fo.frames;
  const double good = args["good"].as<double>();
  const int jump_at = args["jump-at"].as<int>();
  std::printf(
      "%s sequence, %d frames, %s at %.2f m, %d particles x %d generations, "
      "%dx%d RoI\n",
      kind.c_str(), n, hand.c_str(), fo.distance, to.fitter.pso.particles,
      to.fitter.pso.generations, to.roi.size, to.roi.size);
  std::printf(
      "mean joint error %.1f mm (median %.1f, over %ld frames with a hand); "
      "%.1f%% of frames under %.0f mm; %ld lost, %ld without a hand found\n",
      s.MeanError() * 1e3, s.MedianError() * 1e3, s.FramesWithHand(),
      100.0 * s.good / n, good * 1e3, s.lost, s.not_found);
  if (jump_at >= 0 && s.recovered >= 0) {
    std::printf("forced loss at frame %d: back under %.0f mm after %d frames\n",
                jump_at, good * 1e3, s.recovered);
  } else if (jump_at >= 0) {
    std::printf("forced loss at frame %d: not back under %.0f mm\n", jump_at,
                good * 1e3);
  }
  const TrackTimings& t = s.sum;
  std::printf(
      "ms per frame: roi %.2f, reinit %.2f, fit %.2f (of it refine %.2f, "
      "%.1f steps), total %.2f (%.1f fps; wall %.1f s)\n",
      t.roi_ms / n, t.reinit_ms / n, t.fit_ms / n, t.refine_ms / n,
      double(t.refine_iterations) / n, t.total_ms / n, 1000.0 * n / t.total_ms,
      s.wall_s);
}

void AppendCsv(const cxxopts::ParseResult& args, const std::string& kind,
               const std::string& hand, const TrackerOptions& to,
               const SequenceEvalResult& s) {
  const fs::path csv = args["csv"].as<std::string>();
  const bool header = !fs::exists(csv);
  if (csv.has_parent_path()) fs::create_directories(csv.parent_path());
  std::ofstream out(csv, std::ios::app);
  if (header) {
    out << "sequence,frames,hand,particles,generations,roi,ablation,"
           "mean_mm,median_mm,good_pct,lost,not_found,recovery_frames,"
           "roi_ms,reinit_ms,fit_ms,total_ms,fps\n";
  }
  std::string ablation;
  for (const char* a :
       {"no-ages", "no-finger-adjust", "no-rerandomize", "no-reinit"}) {
    if (args.count(a)) ablation += std::string(ablation.empty() ? "" : "+") + a;
  }
  const long n = long(s.errors.size());
  const TrackTimings& t = s.sum;
  out << kind << "," << n << "," << hand << "," << to.fitter.pso.particles
      << "," << to.fitter.pso.generations << "," << to.roi.size << ","
      << (ablation.empty() ? "none" : ablation) << "," << s.MeanError() * 1e3
      << "," << s.MedianError() * 1e3 << "," << 100.0 * s.good / n << ","
      << s.lost << "," << s.not_found << "," << s.recovered << ","
      << t.roi_ms / n << "," << t.reinit_ms / n << "," << t.fit_ms / n << ","
      << t.total_ms / n << "," << 1000.0 * n / t.total_ms << "\n";
  if (!out) HT_THROW("cannot write ", csv.string());
}

}  // namespace

void Track(int argc, char** argv) {
  cxxopts::Options cli(
      "handtrack-bench track",
      "Track a generated sequence of the FINGERPAINT kind (global, poses or "
      "combined motion) rendered with the camera's noise, and report the "
      "mean joint error against the ground truth, the share of frames under "
      "--good metres, frames lost, recovery after a forced loss and "
      "milliseconds per stage.");
  AddFlags(cli);
  cxxopts::ParseResult args;
  if (!ParseOrHelp(cli, argc, argv, &args)) return;
  const std::string kinds[] = {"global", "poses", "combined"};
  const std::string kind = args["sequence"].as<std::string>();
  const int sequence = int(std::find(std::begin(kinds), std::end(kinds), kind) -
                           std::begin(kinds));
  if (sequence == 3) {
    HT_THROW("--sequence must be global, poses or combined, not '", kind, "'");
  }
  if (args.count("csv")) {
    // Appended to, so an existing CSV is fine; checked before the long run.
    const fs::path csv = args["csv"].as<std::string>();
    if (!fs::is_regular_file(csv)) CheckWritable(csv, "--csv");
  }
  const auto model = LoadReinitModel(
      args.count("model") ? args["model"].as<std::string>() : "");
  GeneratorInputs in = SequenceInputs(args["camera"].as<std::string>(),
                                      args["noise"].as<std::string>(),
                                      args["hand"].as<std::string>(), *model);
  // The tracker's hand: the rendered one unless --tracker-hand names
  // another mesh (a level of detail, another shape).
  HandModel tracked = in.model;
  if (args.count("tracker-hand")) {
    tracked =
        LoadHandModel(ResolveHandMesh(args["tracker-hand"].as<std::string>()));
    tracked.limits = in.limits;
  }
  const TrackerOptions to0 = Options(args, in.render.background_depth);
  std::string hand =
      ResolveHandMesh(args["hand"].as<std::string>()).stem().string() +
      (to0.side == HandSide::kLeft ? "_left" : "");
  if (args.count("tracker-hand")) {
    hand += " (tracked as " +
            ResolveHandMesh(args["tracker-hand"].as<std::string>())
                .stem()
                .string() +
            ")";
  }
  const TrackerOptions to = Options(args, in.render.background_depth);
  in.render.backend = to.render.backend;
  in.render.num_threads = to.render.num_threads;

  FingerpaintOptions fo;
  fo.frames = args["frames"].as<int>();
  fo.seed = args["sequence-seed"].as<uint64_t>();
  fo.distance = args["distance"].as<double>();
  const std::string bad = fo.Validate();
  if (!bad.empty()) HT_THROW(bad);
  std::vector<Eigen::VectorXd> poses =
      FingerpaintSequencePoses(in, in.model, fo, sequence, 0);
  ForceLoss(args, in.model.layout(), &poses);
  // --side left: the left twin, the mirrored hand at the mirrored poses.
  const bool left = to.side == HandSide::kLeft;
  const HandModel rendered = left ? MirrorHandModel(in.model) : in.model;
  if (left) {
    for (Eigen::VectorXd& pose : poses) pose = MirrorPose(pose);
  }
  std::fprintf(stderr, "rendering %d frames...\n", fo.frames);
  const std::vector<DepthImage> frames =
      RenderSequenceFrames(in, rendered, poses, fo.seed, 0);

  Tracker tracker(model, tracked, in.camera, to);
  if (args.count("no-reinit"))
    tracker.SetPose(poses[0]);  // a pose of `rendered`
  SequenceEvalOptions options;
  options.good = args["good"].as<double>();
  options.jump_at = args["jump-at"].as<int>();
  const bool per_frame = args.count("per-frame") > 0;
  const SequenceEvalResult s = EvaluateSequence(
      &tracker, frames, TruthKeypoints(rendered, poses), options,
      [&](int f, const TrackResult& r, double e) {
        if (per_frame) {
          PrintFrame(tracker, tracked, f, r, e, poses[f]);
        } else if (f % 10 == 9 || f + 1 == fo.frames) {
          std::fprintf(stderr, "\rtracked %d/%d frames", f + 1, fo.frames);
        }
      });
  std::fprintf(stderr, "\n");
  PrintSummary(args, kind, hand, fo, to, s);
  if (args.count("csv")) AppendCsv(args, kind, hand, to, s);
}

}  // namespace bench
}  // namespace handtrack
