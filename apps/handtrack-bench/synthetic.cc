// handtrack-bench synthetic: the paper's SYNTHETIC evaluation. Every frame
// is fitted on its own from its starting pose (no temporal information),
// with the reinitializer; curves of the share of frames / joints under an
// error threshold, per variant of the fitter (the paper's Fig. 9 (b), (c)).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "bench_common.h"
#include "common/app_main.h"
#include "common/swarm_options.h"
#include "handtrack/eval/metrics.h"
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

using bench::CameraFromJson;
using bench::ReadJson;
using bench::Vector;

struct Variant {
  std::string name;
  TrackerOptions options;
};

struct Frame {
  long index = 0;
  fs::path depth;
  std::string start;  // "perturbed" or "random"
  Eigen::VectorXd start_pose;
  Eigen::Matrix3Xd joints;
};

// The benchmark's frames and ground truth; throws naming the file on
// anything missing or malformed.
std::vector<Frame> ReadSynthetic(const fs::path& dir, json* manifest) {
  if (!fs::is_directory(dir)) HT_THROW(dir.string(), ": no such folder");
  *manifest = ReadJson(dir / "manifest.json");
  if (manifest->value("format", "") != "handtrack.benchmark" ||
      manifest->value("kind", "") != "synthetic") {
    HT_THROW((dir / "manifest.json").string(),
             ": not a SYNTHETIC benchmark (format handtrack.benchmark, kind "
             "synthetic)");
  }
  const fs::path truth_path = dir / "ground_truth.jsonl";
  std::ifstream in(truth_path);
  if (!in) HT_THROW(truth_path.string(), ": cannot open");
  std::vector<Frame> frames;
  std::string line;
  long line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty()) continue;
    try {
      const json j = json::parse(line);
      Frame f;
      f.index = j.at("frame").get<long>();
      f.depth = dir / j.at("depth").get<std::string>();
      f.start = j.at("start").get<std::string>();
      f.start_pose = Vector(j.at("start_pose"), "start_pose");
      const json& joints = j.at("joints");
      f.joints.resize(3, joints.size());
      for (size_t k = 0; k < joints.size(); ++k) {
        for (int a = 0; a < 3; ++a) f.joints(a, k) = joints[k][a].get<double>();
      }
      if (!fs::exists(f.depth))
        HT_THROW("frame file ", f.depth.string(), " is missing");
      frames.push_back(std::move(f));
    } catch (const Error& e) {
      HT_THROW(truth_path.string(), ":", line_number, ": ", e.what());
    } catch (const std::exception& e) {
      HT_THROW(truth_path.string(), ":", line_number, ": ", e.what());
    }
  }
  if (frames.empty()) HT_THROW(truth_path.string(), ": no frames");
  const long count = manifest->value("count", long(frames.size()));
  if (count != long(frames.size())) {
    HT_THROW(truth_path.string(), ": ", frames.size(),
             " frames, the manifest says ", count);
  }
  return frames;
}

const char kFrameHeader[] =
    "frame,start,hand_found,lost,mean_mm,max_mm,energy,confidence,roi_ms,"
    "reinit_ms,fit_ms";

// Rows "frame,v1,v2,..." of a CSV with `width` values each (any width when
// width < 0), by frame; a header, short or unreadable lines are skipped.
std::map<long, std::vector<double>> ReadFrameRows(const fs::path& path,
                                                  int width) {
  std::map<long, std::vector<double>> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::string cell;
    std::getline(row, cell, ',');
    long frame = 0;
    std::vector<double> v;
    try {
      size_t used = 0;
      frame = std::stol(cell, &used);
      if (used != cell.size()) continue;
      while (std::getline(row, cell, ',')) v.push_back(std::stod(cell));
    } catch (const std::exception&) {
      continue;
    }
    if (width >= 0 && !v.empty() && int(v.size()) != width) continue;
    out[frame] = std::move(v);
  }
  return out;
}

// Frames an interrupted run finished (for --resume): the rows of
// joint_errors.csv and per_frame.csv (and, for convergence runs, of
// generation_errors.csv with `generations` values) that are complete in
// all of them, by frame. The files are rewritten with just those rows, so
// a line cut off by the interruption is dropped and its frame computed
// again.
std::map<long, Eigen::VectorXd> RecoverDone(
    const fs::path& errors_path, const fs::path& frames_path, int num_joints,
    const fs::path& generations_path, int generations,
    std::map<long, std::vector<double>>* generation_errors) {
  std::map<long, std::vector<double>> errors =
      ReadFrameRows(errors_path, num_joints);
  std::map<long, std::vector<double>> by_generation;
  if (!generations_path.empty()) {
    by_generation = ReadFrameRows(generations_path, generations);
  }
  std::map<long, std::string> rows;
  auto frame_of = [](const std::string& line, long* frame) {
    try {
      size_t used = 0;
      *frame = std::stol(line, &used);
      return used > 0;
    } catch (const std::exception&) {
      return false;
    }
  };
  {
    std::ifstream in(frames_path);
    std::string line;
    const long columns =
        std::count(std::begin(kFrameHeader), std::end(kFrameHeader), ',');
    while (std::getline(in, line)) {
      long frame = 0;
      if (!frame_of(line, &frame)) continue;
      if (std::count(line.begin(), line.end(), ',') != columns) continue;
      rows[frame] = line;
    }
  }
  std::map<long, Eigen::VectorXd> done;
  std::ostringstream e_out, f_out, g_out;
  e_out << "frame,joint_errors_m...\n";
  f_out << kFrameHeader << "\n";
  g_out << "frame,mean_error_m_per_generation...\n";
  for (auto& [frame, e] : errors) {
    const auto it = rows.find(frame);
    if (it == rows.end()) continue;
    const auto g = by_generation.find(frame);
    if (!generations_path.empty()) {
      if (g == by_generation.end()) continue;
      (*generation_errors)[frame] = g->second;
      g_out << frame;
      for (double v : g->second) g_out << "," << v;
      g_out << "\n";
    }
    done[frame] = Eigen::Map<Eigen::VectorXd>(e.data(), long(e.size()));
    e_out << frame;
    for (double v : e) e_out << "," << v;
    e_out << "\n";
    f_out << it->second << "\n";
  }
  WriteTextFile(errors_path, e_out.str());
  WriteTextFile(frames_path, f_out.str());
  if (!generations_path.empty()) WriteTextFile(generations_path, g_out.str());
  return done;
}

std::vector<Variant> Variants(const std::string& ablate, bool quick,
                              const TrackerOptions& base) {
  std::vector<Variant> out;
  if (ablate == "none") {
    out.push_back({"full", base});
  } else if (ablate == "particles") {
    // Fig. 9 (b): swarm sizes with and without the reinitializer.
    const std::vector<int> sizes = quick
                                       ? std::vector<int>{10, 50}
                                       : std::vector<int>{10, 25, 50, 100, 200};
    for (bool reinit : {true, false}) {
      for (int p : sizes) {
        Variant v{StrCat(p, reinit ? "_reinit" : "_no_reinit"), base};
        v.options.fitter.pso.particles = p;
        v.options.use_reinitializer = reinit;
        out.push_back(v);
      }
    }
  } else if (ablate == "optimizer") {
    // Fig. 9 (c), cumulative: full, - splicing, - ageing, - re-randomization.
    Variant v{"full", base};
    out.push_back(v);
    v.name = "no_splice";
    v.options.fitter.splice_share = 0.0;
    out.push_back(v);
    v.name = "no_splice_no_ages";
    v.options.fitter.pso.use_ages = false;
    out.push_back(v);
    v.name = "no_splice_no_ages_no_rerandomize";
    v.options.fitter.rerandomize = false;
    out.push_back(v);
  } else if (ablate == "reinit") {
    // Fig. 9 (a): the full reinitializer, each of its parts replaced by
    // random sampling, and no reinitializer.
    out.push_back({"full", base});
    for (int part = 0; part < 4; ++part) {
      Variant v{"", base};
      ReinitAblation& a = v.options.reinit_ablation;
      (part == 0   ? a.random_bins
       : part == 1 ? a.random_rotation
       : part == 2 ? a.random_translation
                   : a.random_proto_pose) = true;
      v.name = "random_" + a.Name();
      out.push_back(v);
    }
    Variant none{"no_reinit", base};
    none.options.use_reinitializer = false;
    out.push_back(none);
  } else if (ablate == "convergence") {
    // Fig. 9 (d): the full fitter, keeping the best pose of every
    // generation.
    Variant v{"full", base};
    v.options.fitter.pso.record_positions = true;
    out.push_back(v);
  } else {
    HT_THROW(
        "--ablate must be none, reinit, particles, optimizer or convergence, "
        "not '",
        ablate, "'");
  }
  return out;
}

}  // namespace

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
      ("i,input", "SYNTHETIC benchmark folder", cxxopts::value<std::string>())
      ("o,out", "Results folder (must not exist; built as <out>.partial)",
       cxxopts::value<std::string>())
      ("m,model", "Reinitializer bundle (default: models/reinit/default.h5)",
       cxxopts::value<std::string>())
      ("hand", "Hand mesh (default: the benchmark's)", cxxopts::value<std::string>())
      ("ablate", "none, reinit (Fig. 9 a), particles (Fig. 9 b), optimizer "
       "(Fig. 9 c) or convergence (Fig. 9 d)",
       cxxopts::value<std::string>()->default_value("none"))
      ("particles", "PSO particles", cxxopts::value<int>()->default_value("100"))
      ("generations", "PSO generations", cxxopts::value<int>()->default_value("30"))
      ("no-fill-holes", "RoI without filling of sensor dropouts (the "
       "paper's; docs/roi.md)")
      ("count", "Evaluate only the first N frames", cxxopts::value<long>())
      ("quick", "Smoke test: the first 10 frames, 32 particles x 10 "
       "generations, fewer variants")
      ("resume", "Continue an interrupted run from <out>.partial")
      ("backend", "Renderer: cpu, egl or auto",
       cxxopts::value<std::string>()->default_value("auto"))
      ("threads", "Renderer threads (0 = all cores)",
       cxxopts::value<int>()->default_value("0"))
      ("seed", "Fitter seed (frame f uses a seed drawn from (seed, f))",
       cxxopts::value<uint64_t>()->default_value("1"))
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

  json manifest;
  std::vector<Frame> frames = ReadSynthetic(input, &manifest);
  long count = long(frames.size());
  if (quick) count = std::min(count, 10L);
  if (args.count("count")) count = std::min(count, args["count"].as<long>());
  frames.resize(count);
  const CameraIntrinsics camera =
      CameraFromJson(manifest.at("camera"), input / "manifest.json");
  const std::string hand_name =
      args.count("hand") ? args["hand"].as<std::string>()
                         : manifest.value("hand", std::string("adult_medium"));
  const fs::path hand_path = ResolveHandMesh(hand_name);
  HandModel hand = LoadHandModel(hand_path);
  const fs::path model_path = args.count("model")
                                  ? fs::path(args["model"].as<std::string>())
                                  : DataDir() / "models/reinit/default.h5";
  const auto model =
      std::make_shared<const ReinitModel>(ReinitModel::Load(model_path));

  TrackerOptions base;
  base.render.backend = ParseRenderBackend(args["backend"].as<std::string>());
  base.render.num_threads = args["threads"].as<int>();
  base.fitter.pso.particles = quick ? 32 : args["particles"].as<int>();
  base.fitter.pso.generations = quick ? 10 : args["generations"].as<int>();
  ApplySwarmOptions(args, &base.fitter.pso);
  base.seed = args["seed"].as<uint64_t>();
  if (args.count("no-fill-holes")) base.roi.fill_passes = 0;
  base.fitter.pso.seed = base.seed;
  const std::string ablate = args["ablate"].as<std::string>();
  const std::vector<Variant> variants = Variants(ablate, quick, base);

  // A fresh run that fails on bad input leaves nothing behind; an
  // interrupted one (killed) leaves <out>.partial for --resume.
  double seconds = 0;
  bench::WriteResultsFolder(partial, out, [&] {
    fs::create_directories(partial);
    const json config = {{"tool", "handtrack-bench synthetic"},
                         {"input", input.string()},
                         {"model", model_path.string()},
                         {"hand", hand_path.string()},
                         {"ablate", ablate},
                         {"frames", count},
                         {"particles", base.fitter.pso.particles},
                         {"generations", base.fitter.pso.generations},
                         {"pso", bench::PsoJson(base.fitter.pso)},
                         {"seed", base.seed},
                         {"fill_holes", base.roi.fill_passes > 0},
                         {"quick", quick}};
    bench::WriteRunConfig(partial, config, resume);

    const ProgressFn progress =
        args.count("quiet") ? ProgressFn() : MakeConsoleProgress("synthetic");
    const long total = long(variants.size()) * count;
    long done_total = 0;
    json results = json::array();
    const auto start = std::chrono::steady_clock::now();
    for (const Variant& v : variants) {
      const fs::path dir = partial / v.name;
      fs::create_directories(dir);
      const fs::path errors_path = dir / "joint_errors.csv";
      const fs::path frames_path = dir / "per_frame.csv";
      const bool convergence = v.options.fitter.pso.record_positions;
      const int generations = v.options.fitter.pso.generations;
      const fs::path generations_path =
          convergence ? dir / "generation_errors.csv" : fs::path();
      std::map<long, Eigen::VectorXd> done;
      std::map<long, std::vector<double>> done_generations;
      if (resume && fs::exists(errors_path)) {
        done = RecoverDone(errors_path, frames_path,
                           int(frames.front().joints.cols()), generations_path,
                           generations, &done_generations);
      }
      if (!done.empty()) {
        std::fprintf(stderr, "resuming %s: %zu of %ld frames done\n",
                     v.name.c_str(), done.size(), count);
      }
      // Rows of frames already done stay; the files are appended to.
      const bool fresh = !(resume && fs::exists(errors_path));
      std::ofstream errors_out(errors_path,
                               fresh ? std::ios::trunc : std::ios::app);
      std::ofstream frames_out(frames_path,
                               fresh ? std::ios::trunc : std::ios::app);
      std::ofstream generations_out;
      if (convergence) {
        generations_out.open(generations_path,
                             fresh ? std::ios::trunc : std::ios::app);
      }
      if (fresh) {
        errors_out << "frame,joint_errors_m...\n";
        frames_out << kFrameHeader << "\n";
        if (convergence)
          generations_out << "frame,mean_error_m_per_generation...\n";
      }
      Tracker tracker(model, hand, camera, v.options);
      const auto variant_start = std::chrono::steady_clock::now();
      std::vector<Eigen::VectorXd> errors(count);
      // Mean joint error after each generation (convergence runs; empty
      // where no hand was found).
      std::vector<std::vector<double>> generation_errors(count);
      long perturbed = 0, perturbed_ok = 0, random = 0, random_ok = 0;
      for (long k = 0; k < count; ++k) {
        const Frame& f = frames[k];
        if (auto it = done.find(f.index); it != done.end()) {
          errors[k] = it->second;
          if (convergence) generation_errors[k] = done_generations[f.index];
        } else {
          const DepthImage depth =
              ReadDepthImage(f.depth, model->background_depth());
          tracker.Reset();
          tracker.set_frame_index(f.index);
          tracker.SetPose(f.start_pose);
          const TrackResult r = tracker.Track(depth);
          if (r.hand_found) errors[k] = JointErrors(r.joints, f.joints);
          if (convergence) {
            for (const Eigen::Matrix3Xd& j : r.generation_joints) {
              generation_errors[k].push_back(JointErrors(j, f.joints).mean());
            }
            generations_out << f.index;
            for (double e : generation_errors[k]) generations_out << "," << e;
            generations_out << "\n";
            generations_out.flush();
            if (!generations_out) HT_THROW("cannot write ", dir.string());
          }
          errors_out << f.index;
          for (int j = 0; j < errors[k].size(); ++j)
            errors_out << "," << errors[k][j];
          errors_out << "\n";
          const double mean_mm =
              errors[k].size() ? errors[k].mean() * 1e3 : NAN;
          const double max_mm =
              errors[k].size() ? errors[k].maxCoeff() * 1e3 : NAN;
          frames_out << f.index << "," << f.start << "," << r.hand_found << ","
                     << r.lost << "," << mean_mm << "," << max_mm << ","
                     << r.energy << "," << r.confidence << ","
                     << r.timings.roi_ms << "," << r.timings.reinit_ms << ","
                     << r.timings.fit_ms << "\n";
          errors_out.flush();
          frames_out.flush();
          if (!errors_out || !frames_out)
            HT_THROW("cannot write ", dir.string());
        }
        const bool ok = errors[k].size() > 0 && errors[k].mean() < 0.03;
        (f.start == "random" ? random : perturbed) += 1;
        (f.start == "random" ? random_ok : perturbed_ok) += ok;
        if (progress) progress(++done_total, total);
      }
      const ErrorCurves curves = ComputeErrorCurves(errors, 0.1, 0.001);
      WriteTextFile(dir / "curves.csv", curves.ToCsv());
      json convergence_json;
      if (convergence) {
        // Share of frames whose mean joint error is under each threshold
        // after each generation (frames without a hand count as wrong).
        const std::vector<int> thresholds_mm = {10, 20, 30, 40, 50};
        std::ostringstream csv;
        csv << "generation";
        for (int t : thresholds_mm) csv << ",under_" << t << "mm";
        csv << "\n";
        json shares = json::object();
        for (int t : thresholds_mm) shares[StrCat(t, "mm")] = json::array();
        for (int g = 0; g < generations; ++g) {
          csv << g + 1;
          for (int t : thresholds_mm) {
            long ok = 0;
            for (const auto& e : generation_errors) {
              ok += g < int(e.size()) && e[g] < t * 1e-3;
            }
            const double share = double(ok) / double(count);
            csv << "," << share;
            shares[StrCat(t, "mm")].push_back(share);
          }
          csv << "\n";
        }
        WriteTextFile(dir / "convergence.csv", csv.str());
        convergence_json = shares;
      }
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() -
                                        variant_start)
              .count();
      auto share = [](long a, long b) { return b > 0 ? double(a) / b : 0.0; };
      const json r = {{"variant", v.name},
                      {"frames", count},
                      {"particles", v.options.fitter.pso.particles},
                      {"generations", v.options.fitter.pso.generations},
                      {"average_under_30mm", curves.AverageAt(0.03)},
                      {"perturbed_under_30mm", share(perturbed_ok, perturbed)},
                      {"random_under_30mm", share(random_ok, random)},
                      {"worst_case_under_30mm", curves.worst_case[30]},
                      {"joints_under_30mm", curves.joints[30]},
                      {"seconds", seconds}};
      results.push_back(r);
      if (convergence) results.back()["convergence"] = convergence_json;
      std::printf(
          "%-34s %ld frames: %.1f%% of frames with mean joint error < 30 mm "
          "(perturbed starts %.1f%%, random %.1f%%), worst case %.1f%%, "
          "joints %.1f%%; %.0f s\n",
          v.name.c_str(), count, 100 * curves.AverageAt(0.03),
          100 * share(perturbed_ok, perturbed), 100 * share(random_ok, random),
          100 * curves.worst_case[30], 100 * curves.joints[30], seconds);
    }
    seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
            .count();
    WriteTextFile(partial / "results.json", json{{"benchmark", "synthetic"},
                                                 {"config", config},
                                                 {"variants", results},
                                                 {"seconds", seconds}}
                                                    .dump(2) +
                                                "\n");
  });
  std::printf("results in %s (%.0f s)\n", out.c_str(), seconds);
}

}  // namespace handtrack
