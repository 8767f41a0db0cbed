// handtrack-bench dataset: track a sequence in a public dataset's layout (or
// ours) and report the metrics papers on those datasets report, in the
// dataset's joint convention: mean 3D joint error, per-joint error and the
// share of frames whose largest joint error is below eps (0-80 mm), with
// and without per-joint offsets fitted on the first frames
// (docs/datasets.md).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "common/app_main.h"
#include "common/tracker_flags.h"
#include "handtrack/eval/metrics.h"
#include "handtrack/eval/results_folder.h"
#include "handtrack/hand/mesh_io.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/data_path.h"
#include "handtrack/io/datasets/joint_map.h"
#include "handtrack/io/datasets/public_dataset.h"
#include "handtrack/reinit/reinit_model.h"
#include "handtrack/track/tracker.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"
#include "handtrack/util/logging.h"
#include "handtrack/util/output.h"
#include "run_config.h"
#include "subcommands.h"

namespace handtrack {
namespace bench {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr double kMaxEps = 0.08;  // metres: the curves' range
// The 14 of NYU's 36 joints that the literature reports (Tompson et al.'s
// evaluation as DeepPrior and later papers use it).
constexpr char kNyu14[] =
    "F1_KNU3_A,F1_KNU2_B,F2_KNU3_A,F2_KNU2_B,F3_KNU3_A,F3_KNU2_B,F4_KNU3_A,"
    "F4_KNU2_B,TH_KNU3_A,TH_KNU3_B,TH_KNU2_B,PALM_1,PALM_2,PALM_3";

// The metrics of one joint map over frames [begin, end).
struct DatasetScore {
  std::string variant;                  // "as_given" or "fitted_offsets"
  std::vector<Eigen::VectorXd> errors;  // per frame; empty: no estimate
  ErrorCurves curves;
  double mean_mm = 0;  // over frames with an estimate
  long frames = 0, without = 0;
  Eigen::VectorXd per_joint_mm;

  json Json(const std::vector<std::string>& names) const {
    json joints = json::object();
    for (size_t j = 0; j < names.size(); ++j) {
      joints[names[j]] = per_joint_mm[long(j)];
    }
    auto at = [&](int mm) { return curves.worst_case[size_t(mm)]; };
    return {{"variant", variant},
            {"frames", frames},
            {"frames_without_estimate", without},
            {"mean_joint_error_mm", mean_mm},
            {"max_error_below_20mm", at(20)},
            {"max_error_below_30mm", at(30)},
            {"max_error_below_40mm", at(40)},
            {"max_error_below_80mm", at(80)},
            {"per_joint_mm", joints}};
  }
};

DatasetScore Score(const std::string& variant, const JointMap& map,
                   const std::vector<int>& eval, bool offsets,
                   const std::vector<Eigen::Matrix3Xd>& estimates,
                   const std::function<Eigen::Matrix3Xd(long)>& truth,
                   long begin, long end) {
  DatasetScore s;
  s.variant = variant;
  const long n = long(eval.size());
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(n);
  double total = 0;
  for (long f = begin; f < end; ++f) {
    ++s.frames;
    if (estimates[size_t(f)].cols() == 0) {
      ++s.without;
      s.errors.emplace_back();
      continue;
    }
    const Eigen::Matrix3Xd mapped = map.Apply(estimates[size_t(f)], offsets);
    const Eigen::Matrix3Xd true_joints = truth(f);
    s.errors.push_back(
        JointErrors(mapped(Eigen::all, eval), true_joints(Eigen::all, eval)));
    sum += s.errors.back();
    total += s.errors.back().mean();
  }
  const long with = s.frames - s.without;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  s.mean_mm = with ? 1000 * total / double(with) : nan;
  s.per_joint_mm = with ? Eigen::VectorXd(1000 * sum / double(with))
                        : Eigen::VectorXd::Constant(n, nan);
  s.curves = ComputeErrorCurves(s.errors, kMaxEps, 0.001);
  return s;
}

}  // namespace

void Dataset(int argc, char** argv) {
  cxxopts::Options cli(
      "handtrack-bench dataset",
      "Track an annotated sequence in a public dataset's layout (nyu, icvl, "
      "msra, hands2017, fpha) or ours (handtrack) frame after frame, map "
      "our 21 keypoints to the dataset's joints (configs/joints/) and report "
      "the literature's metrics: mean 3D joint error, per-joint error and "
      "the share of frames whose largest joint error is below eps, 0-80 mm "
      "(per_frame.csv, per_joint.csv, curves.csv, results.json). With "
      "--fit-offsets N the first N frames fit per-joint offsets in the hand "
      "frame (joint_map_fitted.yaml) and the rest are scored with and "
      "without them.");
  // clang-format off
  cli.add_options()
      ("dataset", "Layout: nyu, icvl, msra, hands2017, fpha or handtrack",
       cxxopts::value<std::string>())
      ("gt", "Annotation file when not in --input under its usual name",
       cxxopts::value<std::string>())
      ("c,camera", "Camera (default: the dataset's; ours: the manifest's)",
       cxxopts::value<std::string>())
      ("kinect", "NYU: which Kinect (1-3)",
       cxxopts::value<int>()->default_value("1"))
      ("joints", "Joint map (name in configs/joints/ or YAML; default: the "
       "dataset's)", cxxopts::value<std::string>())
      ("fit-offsets", "Fit per-joint offsets on the first N frames and score "
       "the rest with and without them (0 = no fit)",
       cxxopts::value<long>()->default_value("0"))
      ("fit-max-error", "Frames whose mean joint error before offsets is above "
       "this (mm) are tracking failures and left out of the fit",
       cxxopts::value<double>()->default_value("20"))
      ("eval-joints", "Score only these joints of the convention, "
       "comma-separated, or nyu14 (the 14 NYU joints papers report)",
       cxxopts::value<std::string>())
      ("hand", "Hand mesh", cxxopts::value<std::string>()->default_value("adult_medium"))
      ("count", "Evaluate only the first N frames", cxxopts::value<long>())
      ("resume", "Rerun into an interrupted run's <out>.partial (same settings)");
  // clang-format on
  AddResultsFolderFlags(cli, "dataset sequence");
  AddTrackerFlags(cli);
  cxxopts::ParseResult args;
  if (!ParseOrHelp(cli, argc, argv, &args, {"dataset", "input", "out"})) {
    return;
  }
  const DatasetLayout layout =
      ParseDatasetLayout(args["dataset"].as<std::string>());
  const fs::path input = args["input"].as<std::string>();
  const int kinect = args["kinect"].as<int>();
  if (kinect < 1 || kinect > 3) {
    HT_THROW("--kinect must be 1, 2 or 3, got ", kinect);
  }
  const long fit = args["fit-offsets"].as<long>();
  if (fit < 0) HT_THROW("--fit-offsets must be >= 0, got ", fit);
  const double fit_max_mm = args["fit-max-error"].as<double>();
  if (!(fit_max_mm > 0)) {
    HT_THROW("--fit-max-error must be positive, got ", fit_max_mm);
  }
  const ResultsFolder folder(args["out"].as<std::string>(),
                             args.count("resume") > 0);
  const fs::path model_path = args.count("model")
                                  ? fs::path(args["model"].as<std::string>())
                                  : DataDir() / "models/reinit/default.h5";
  const fs::path hand_path = ResolveHandMesh(args["hand"].as<std::string>());
  const auto model =
      std::make_shared<const ReinitModel>(ReinitModel::Load(model_path));
  const CameraIntrinsics camera = DatasetInputCamera(
      layout, input,
      args.count("camera") ? args["camera"].as<std::string>() : "");
  DatasetReadOptions read;
  if (args.count("gt")) read.annotations = args["gt"].as<std::string>();
  read.nyu_kinect = kinect;
  read.z_bg = model->background_depth();
  RegisterInput(input);
  if (!read.annotations.empty()) RegisterInput(read.annotations);
  const DatasetReader reader = DatasetReader::Open(layout, input, camera, read);
  if (!reader.has_joints()) {
    HT_THROW(input.string(), ": has no annotations to score against (--gt)");
  }
  const std::string convention = layout == DatasetLayout::kHandtrack
                                     ? reader.convention()
                                     : DatasetLayoutName(layout);
  const JointMap map = ResolveJointMap(
      args.count("joints") ? args["joints"].as<std::string>() : convention);
  // Our 21 keypoints may be scored in another convention: their truth goes
  // through that convention's shipped map, as handtrack-convert writes it.
  std::optional<JointConversion> truth_map;
  if (DatasetJointNames(ParseDatasetLayout(map.dataset)) !=
      DatasetJointNames(ParseDatasetLayout(convention))) {
    if (convention != "handtrack") {
      HT_THROW("--joints maps to ", map.dataset, "'s joints but ",
               input.string(), " holds ", convention, "'s");
    }
    truth_map.emplace(convention, map.dataset);
  }
  long count = reader.size();
  if (args.count("count")) {
    if (args["count"].as<long>() < 1) HT_THROW("--count must be >= 1");
    count = std::min(count, args["count"].as<long>());
  }
  if (fit >= count) {
    HT_THROW("--fit-offsets ", fit, " leaves no frame to score (", count,
             " frames)");
  }
  const TrackerOptions options = TrackerOptionsFromFlags(args);
  const HandModel hand = LoadHandModel(hand_path);
  const std::vector<std::string>& all_names =
      DatasetJointNames(ParseDatasetLayout(map.dataset));
  // The joints scored: all, or --eval-joints (the papers' subsets).
  std::vector<int> eval;
  std::vector<std::string> names;
  if (args.count("eval-joints")) {
    std::string list = args["eval-joints"].as<std::string>();
    if (list == "nyu14") list = kNyu14;
    std::stringstream in(list);
    for (std::string name; std::getline(in, name, ',');) {
      const auto it = std::find(all_names.begin(), all_names.end(), name);
      if (it == all_names.end()) {
        HT_THROW("--eval-joints: '", name, "' is not a joint of ", map.dataset);
      }
      eval.push_back(int(it - all_names.begin()));
      names.push_back(name);
    }
    if (eval.empty()) HT_THROW("--eval-joints names no joint");
  } else {
    names = all_names;
    for (size_t j = 0; j < names.size(); ++j) eval.push_back(int(j));
  }
  auto truth = [&](long f) {
    return truth_map ? (*truth_map)(reader.Joints(f)) : reader.Joints(f);
  };

  double seconds = 0;
  folder.Write([&] {
    const json config = {
        {"tool", "handtrack-bench dataset"},
        {"dataset", DatasetLayoutName(layout)},
        {"input", input.string()},
        {"annotations", reader.annotations().string()},
        {"camera", camera.name},
        {"kinect", kinect},
        {"convention", convention},
        {"scored_in", map.dataset},
        {"joints",
         args.count("joints") ? args["joints"].as<std::string>() : convention},
        {"eval_joints", names},
        {"fit_offsets", fit},
        {"fit_max_error_mm", fit_max_mm},
        {"model", model_path.string()},
        {"hand", hand_path.string()},
        {"frames", count},
        {"tracker", TrackerJson(options)}};
    folder.WriteConfig(config);
    const ProgressFn progress =
        args.count("quiet") ? ProgressFn() : MakeConsoleProgress("dataset");
    const auto start = std::chrono::steady_clock::now();
    Tracker tracker(model, hand, camera, options);
    std::vector<Eigen::Matrix3Xd> estimates(static_cast<size_t>(count));
    for (long f = 0; f < count; ++f) {
      const TrackResult r = tracker.Track(reader.Read(f));
      if (r.hand_found && r.joints.cols() == 21)
        estimates[size_t(f)] = r.joints;
      if (progress) progress(f + 1, count);
    }
    std::vector<DatasetScore> scores;
    long fit_used = 0;
    JointMap fitted = map;
    if (fit > 0) {
      std::vector<Eigen::Matrix3Xd> truths;
      for (long f = 0; f < fit; ++f) truths.push_back(truth(f));
      const std::vector<Eigen::Matrix3Xd> train(estimates.begin(),
                                                estimates.begin() + fit);
      const long used =
          FitJointOffsets(train, truths, &fitted, fit_max_mm * 1e-3);
      fit_used = used;
      if (used == 0) {
        HT_THROW("--fit-offsets: none of the first ", fit,
                 " frames has a hand within --fit-max-error ", fit_max_mm,
                 " mm");
      }
      std::printf("offsets fitted on %ld of the first %ld frames\n", used, fit);
      SaveJointMap(fitted, folder.work() / "joint_map_fitted.yaml");
    }
    scores.push_back(
        Score("as_given", map, eval, true, estimates, truth, fit, count));
    if (fit > 0) {
      scores.push_back(Score("fitted_offsets", fitted, eval, true, estimates,
                             truth, fit, count));
    }
    // Per frame, joint and threshold, one column per variant.
    std::string frames_csv = "frame,id,estimate", joints_csv = "joint",
                curves_csv = "eps_mm";
    for (const DatasetScore& s : scores) {
      frames_csv += ",mean_mm_" + s.variant + ",max_mm_" + s.variant;
      joints_csv += ",mean_mm_" + s.variant;
      curves_csv += ",max_below_" + s.variant;
    }
    for (long f = fit; f < count; ++f) {
      const bool has = estimates[size_t(f)].cols() > 0;
      frames_csv += "\n" + std::to_string(f) + "," + reader.Name(f) + "," +
                    (has ? "1" : "0");
      for (const DatasetScore& s : scores) {
        const Eigen::VectorXd& e = s.errors[size_t(f - fit)];
        frames_csv +=
            has ? StrCat(",", 1000 * e.mean(), ",", 1000 * e.maxCoeff())
                : std::string(",,");
      }
    }
    for (size_t j = 0; j < names.size(); ++j) {
      joints_csv += "\n" + names[j];
      for (const DatasetScore& s : scores) {
        joints_csv += StrCat(",", s.per_joint_mm[long(j)]);
      }
    }
    for (size_t e = 0; e < scores[0].curves.eps.size(); ++e) {
      curves_csv += StrCat("\n", std::lround(1000 * scores[0].curves.eps[e]));
      for (const DatasetScore& s : scores) {
        curves_csv += StrCat(",", s.curves.worst_case[e]);
      }
    }
    WriteTextFile(folder.work() / "per_frame.csv", frames_csv + "\n");
    WriteTextFile(folder.work() / "per_joint.csv", joints_csv + "\n");
    WriteTextFile(folder.work() / "curves.csv", curves_csv + "\n");
    json results = json::array();
    for (const DatasetScore& s : scores) {
      results.push_back(s.Json(names));
      if (s.variant == "fitted_offsets") {
        results.back()["offsets_fitted_on_frames"] = fit_used;
      }
      std::printf(
          "%-15s %s, %ld frames (%ld without a hand): mean joint error %.2f "
          "mm; frames with max error < 20 / 30 / 40 / 80 mm: %.1f / %.1f / "
          "%.1f / %.1f%%\n",
          s.variant.c_str(), map.dataset.c_str(), s.frames, s.without,
          s.mean_mm, 100 * s.curves.worst_case[20],
          100 * s.curves.worst_case[30], 100 * s.curves.worst_case[40],
          100 * s.curves.worst_case[80]);
    }
    seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
            .count();
    folder.WriteResults("dataset", config, "variants", results, seconds);
  });
  std::printf("results in %s (%.0f s)\n", folder.out().c_str(), seconds);
}

}  // namespace bench
}  // namespace handtrack
