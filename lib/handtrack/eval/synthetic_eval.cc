#include "handtrack/eval/synthetic_eval.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "handtrack/eval/sequence_eval.h"
#include "handtrack/io/depth_io.h"
#include "handtrack/track/tracker.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"

namespace handtrack {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const char kFrameHeader[] =
    "frame,start,hand_found,lost,mean_mm,max_mm,energy,confidence,roi_ms,"
    "reinit_ms,fit_ms,truth_energy";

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

// Rows of per_frame.csv with all their columns, by frame.
std::map<long, std::string> ReadFrameLines(const fs::path& path) {
  std::map<long, std::string> rows;
  std::ifstream in(path);
  std::string line;
  const long columns =
      std::count(std::begin(kFrameHeader), std::end(kFrameHeader), ',');
  while (std::getline(in, line)) {
    long frame = 0;
    try {
      size_t used = 0;
      frame = std::stol(line, &used);
      if (used == 0) continue;
    } catch (const std::exception&) {
      continue;
    }
    if (std::count(line.begin(), line.end(), ',') != columns) continue;
    rows[frame] = line;
  }
  return rows;
}

// Frames an interrupted run finished (for resume): the rows of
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
  const std::map<long, std::string> rows = ReadFrameLines(frames_path);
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

// Share of frames whose mean joint error is under each threshold after
// each generation (frames without a hand count as wrong), as CSV and JSON.
json Convergence(const std::vector<std::vector<double>>& generation_errors,
                 int generations, std::string* csv_text) {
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
      const double share = double(ok) / double(generation_errors.size());
      csv << "," << share;
      shares[StrCat(t, "mm")].push_back(share);
    }
    csv << "\n";
  }
  *csv_text = csv.str();
  return shares;
}

// The per-frame CSVs of one variant, appended to as frames are fitted.
class FrameWriter {
 public:
  FrameWriter(const fs::path& dir, bool fresh, bool convergence)
      : dir_(dir), convergence_(convergence) {
    const auto mode = fresh ? std::ios::trunc : std::ios::app;
    errors_.open(dir / "joint_errors.csv", mode);
    frames_.open(dir / "per_frame.csv", mode);
    if (convergence_) generations_.open(dir / "generation_errors.csv", mode);
    if (fresh) {
      errors_ << "frame,joint_errors_m...\n";
      frames_ << kFrameHeader << "\n";
      if (convergence_) {
        generations_ << "frame,mean_error_m_per_generation...\n";
      }
    }
  }

  void Write(const SyntheticFrame& f, const TrackResult& r, double truth_energy,
             const Eigen::VectorXd& errors,
             const std::vector<double>& generation_errors) {
    if (convergence_) {
      generations_ << f.index;
      for (double e : generation_errors) generations_ << "," << e;
      generations_ << "\n";
      generations_.flush();
      if (!generations_) HT_THROW("cannot write ", dir_.string());
    }
    errors_ << f.index;
    for (int j = 0; j < errors.size(); ++j) errors_ << "," << errors[j];
    errors_ << "\n";
    const double mean_mm = errors.size() ? errors.mean() * 1e3 : NAN;
    const double max_mm = errors.size() ? errors.maxCoeff() * 1e3 : NAN;
    frames_ << f.index << "," << f.start << "," << r.hand_found << "," << r.lost
            << "," << mean_mm << "," << max_mm << "," << r.energy << ","
            << r.confidence << "," << r.timings.roi_ms << ","
            << r.timings.reinit_ms << "," << r.timings.fit_ms << ","
            << truth_energy << "\n";
    errors_.flush();
    frames_.flush();
    if (!errors_ || !frames_) HT_THROW("cannot write ", dir_.string());
  }

 private:
  fs::path dir_;
  bool convergence_;
  std::ofstream errors_, frames_, generations_;
};

}  // namespace

json SyntheticVariantResult::Json() const {
  json r = {{"variant", name},
            {"frames", frames},
            {"particles", particles},
            {"generations", generations},
            {"average_under_30mm", curves.AverageAt(0.03)},
            {"perturbed_under_30mm", perturbed_under_30mm},
            {"random_under_30mm", random_under_30mm},
            {"worst_case_under_30mm", curves.worst_case[30]},
            {"joints_under_30mm", curves.joints[30]},
            {"seconds", seconds}};
  if (!convergence.is_null()) r["convergence"] = convergence;
  return r;
}

SyntheticVariantResult EvaluateSyntheticVariant(
    const SyntheticEvalInputs& inputs, const TrackerVariant& variant,
    const fs::path& dir, bool resume,
    const std::function<void(const std::string&)>& log,
    const std::function<void()>& on_frame) {
  const std::vector<SyntheticFrame>& frames = inputs.frames;
  const long count = long(frames.size());
  fs::create_directories(dir);
  const fs::path errors_path = dir / "joint_errors.csv";
  const bool convergence = variant.options.fitter.pso.record_positions;
  const int generations = variant.options.fitter.pso.generations;
  std::map<long, Eigen::VectorXd> done;
  std::map<long, std::vector<double>> done_generations;
  // Rows of frames already done stay; the files are appended to.
  const bool fresh = !(resume && fs::exists(errors_path));
  if (!fresh) {
    done = RecoverDone(errors_path, dir / "per_frame.csv",
                       int(frames.front().joints.cols()),
                       convergence ? dir / "generation_errors.csv" : fs::path(),
                       generations, &done_generations);
  }
  if (!done.empty() && log) {
    log(StrCat("resuming ", variant.name, ": ", done.size(), " of ", count,
               " frames done"));
  }
  FrameWriter writer(dir, fresh, convergence);
  Tracker tracker(inputs.model, inputs.hand, inputs.camera, variant.options);
  const auto start = std::chrono::steady_clock::now();
  std::vector<Eigen::VectorXd> errors(count);
  // Mean joint error after each generation (convergence runs; empty where
  // no hand was found).
  std::vector<std::vector<double>> generation_errors(count);
  long perturbed = 0, perturbed_ok = 0, random = 0, random_ok = 0;
  for (long k = 0; k < count; ++k) {
    const SyntheticFrame& f = frames[k];
    if (auto it = done.find(f.index); it != done.end()) {
      errors[k] = it->second;
      if (convergence) generation_errors[k] = done_generations[f.index];
    } else {
      const DepthImage depth =
          ReadDepthImage(f.depth, inputs.model->background_depth());
      tracker.Reset();
      tracker.set_frame_index(f.index);
      tracker.SetPose(f.start_pose);
      const TrackResult r = tracker.Track(depth);
      if (r.hand_found) errors[k] = JointErrors(r.joints, f.joints);
      // NaN without a true pose (older benchmarks' ground truth).
      const double truth_energy =
          f.pose.size() == inputs.hand.layout().Size()
              ? EnergyOnFittedTile(tracker, inputs.hand, f.pose, r)
              : NAN;
      if (convergence) {
        for (const Eigen::Matrix3Xd& j : r.generation_joints) {
          generation_errors[k].push_back(JointErrors(j, f.joints).mean());
        }
      }
      writer.Write(f, r, truth_energy, errors[k], generation_errors[k]);
    }
    const bool ok = errors[k].size() > 0 && errors[k].mean() < 0.03;
    (f.start == "random" ? random : perturbed) += 1;
    (f.start == "random" ? random_ok : perturbed_ok) += ok;
    if (on_frame) on_frame();
  }
  SyntheticVariantResult out;
  out.name = variant.name;
  out.frames = count;
  out.particles = variant.options.fitter.pso.particles;
  out.generations = generations;
  out.curves = ComputeErrorCurves(errors, 0.1, 0.001);
  WriteTextFile(dir / "curves.csv", out.curves.ToCsv());
  if (convergence) {
    std::string csv;
    out.convergence = Convergence(generation_errors, generations, &csv);
    WriteTextFile(dir / "convergence.csv", csv);
  }
  out.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  auto share = [](long a, long b) { return b > 0 ? double(a) / b : 0.0; };
  out.perturbed_under_30mm = share(perturbed_ok, perturbed);
  out.random_under_30mm = share(random_ok, random);
  return out;
}

}  // namespace handtrack
