// handtrack-bench: measurements of the toolchain's parts on held-out data.
// `handtrack-bench reinit` evaluates reinitializer models (the paper's
// Table 2 and its layer-2 experiments).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <sstream>

#include "common/app_main.h"
#include "common/swarm_options.h"
#include "handtrack/dataset/fingerpaint_benchmark.h"
#include "handtrack/dataset/training_set.h"
#include "handtrack/geometry/rotation.h"
#include "handtrack/hand/hand_shape.h"
#include "handtrack/hand/kinematics.h"
#include "handtrack/hand/mesh_io.h"
#include "handtrack/hand/pose_layout.h"
#include "handtrack/hand/skeleton.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/data_path.h"
#include "handtrack/reinit/reinit_model.h"
#include "handtrack/track/tracker.h"
#include "handtrack/train/reinit_data.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"
#include "handtrack/util/memory.h"
#include "handtrack/util/parallel.h"
#include "handtrack/util/random.h"

namespace handtrack {
void Synthetic(int argc, char** argv);    // synthetic.cc
void Fingerpaint(int argc, char** argv);  // fingerpaint.cc
}  // namespace handtrack

namespace fs = std::filesystem;
using namespace handtrack;
using nlohmann::json;

namespace {

struct Row {
  std::string file, model;
  int count = 0, depth = 0, width = 0;
  double memory_mb = 0, top1 = 0, top5 = 0;
  double train_s = -1, train_peak_mb = -1;
  double layer1_ms = 0;
  // Layer 2 (NaN-free only when the model has it).
  bool has_layer2 = false;
  double rot_err_deg = 0, trans_err_cm = 0, proto_acc = 0;
  double oracle_rot_err_deg = 0, oracle_trans_err_cm = 0, oracle_proto_acc = 0;
  double best_of_k = 0;
  double infer_ms = 0, draw_us = 0;
  std::vector<double> top1_by_depth;  // per kDepthBands band
  std::vector<long> frames_by_depth;
};

// Wrist-depth bands (metres) of the per-depth layer-1 accuracy.
const double kDepthBands[] = {0.0, 1.0, 2.0, 3.0, 1e9};
constexpr int kNumBands = 4;
int DepthBand(double z) {
  int b = 0;
  while (b + 1 < kNumBands && z >= kDepthBands[b + 1]) ++b;
  return b;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / double(v.size());
}

Row Evaluate(const fs::path& path, const fs::path& data_path, long count,
             std::map<RotationFrame, ReinitData>* cache, int samples,
             double max_angle_deg, double max_dist, int threads,
             int timing_frames, int test_pixels,
             const SamplingOptions& sampling_overrides,
             const Skeleton& skeleton, const JointLimits& limits) {
  ReinitModel model = ReinitModel::Load(path);
  if (sampling_overrides.rotation_noise_deg >= 0) {
    model.sampling.rotation_noise_deg = sampling_overrides.rotation_noise_deg;
  }
  if (sampling_overrides.translation_noise >= 0) {
    model.sampling.translation_noise = sampling_overrides.translation_noise;
  }
  if (sampling_overrides.top_bins > 0) {
    model.sampling.top_bins = sampling_overrides.top_bins;
  }
  if (test_pixels > 0) {
    if (model.layer1) model.layer1->set_test_pixels(test_pixels);
    model.layer2_pixels.test_pixels = test_pixels;
  }
  if (!cache->count(model.rotation_frame)) {
    (*cache)[model.rotation_frame] =
        ReinitData::Read(data_path, model.rotation_frame, 0, count);
    if (cache->at(model.rotation_frame).size() == 0) {
      HT_THROW(data_path.string(), ": no samples");
    }
  }
  const ReinitData& data = cache->at(model.rotation_frame);
  if (!model.layer1) HT_THROW(path.string(), ": has no layer 1");
  if (model.roi_size() != data.rois[0].width()) {
    HT_THROW(path.string(), ": expects ", model.roi_size(), "x",
             model.roi_size(), " RoIs, the data has ", data.rois[0].width());
  }
  Row row;
  row.file = path.filename().string();
  const Layer1Classifier& l1 = *model.layer1;
  row.model = Layer1KindName(l1.kind());
  row.count = l1.Count();
  row.depth = l1.Depth();
  row.width = l1.Width();
  row.memory_mb = double(l1.MemoryBytes()) / 1e6;
  const json config = json::parse(model.config_json(), nullptr, false);
  if (config.is_object() && config.contains("timings") &&
      config["timings"].contains("layer1")) {
    row.train_s = config["timings"]["layer1"].get<double>();
    if (config.contains("peak_memory")) {
      row.train_peak_mb = config["peak_memory"].value("layer1", 0.0) / 1e6;
    }
  }
  row.has_layer2 = false;
  for (bool d : model.layer2_done) row.has_layer2 = row.has_layer2 || d;

  const long n = data.size();
  std::vector<int> top1(n, 0), top5(n, 0), proto_ok(n, 0),
      oracle_proto_ok(n, 0), best(n, 0);
  std::vector<double> rot(n, 0), trans(n, 0), oracle_rot(n, 0),
      oracle_trans(n, 0);
  ParallelFor(0, n, threads, [&](long i, int) {
    const uint64_t seed = MixSeed(12345, uint64_t(i));
    if (!row.has_layer2) {
      Rng rng(seed);
      const auto p =
          l1.Predict(data.rois[i], float(data.cameras[i].fx), data.z_bg, rng);
      std::vector<int> order(p.size());
      std::iota(order.begin(), order.end(), 0);
      std::partial_sort(order.begin(), order.begin() + 5, order.end(),
                        [&](int a, int b) { return p[a] > p[b]; });
      top1[i] = order[0] == data.bins[i];
      top5[i] = std::find(order.begin(), order.begin() + 5, data.bins[i]) !=
                order.begin() + 5;
      return;
    }
    const PoseDistribution d = model.Infer(data.rois[i], data.cameras[i], seed);
    std::vector<int> order(d.layer1.size());
    std::iota(order.begin(), order.end(), 0);
    std::partial_sort(order.begin(), order.begin() + 5, order.end(),
                      [&](int a, int b) { return d.layer1[a] > d.layer1[b]; });
    top1[i] = order[0] == data.bins[i];
    top5[i] = std::find(order.begin(), order.begin() + 5, data.bins[i]) !=
              order.begin() + 5;
    const BinEstimate& e = d.bins[0];
    rot[i] =
        RotationAngle(e.BestRotation(), data.camera_rotations[i]) * 180 / M_PI;
    trans[i] = (e.BestTranslation() - data.wrists[i]).norm() * 100;
    proto_ok[i] = e.BestProtoPose() == data.proto_poses[i];
    const BinEstimate o =
        model.EstimateBin(data.bins[i], data.rois[i], data.cameras[i], seed);
    oracle_rot[i] =
        RotationAngle(o.BestRotation(), data.camera_rotations[i]) * 180 / M_PI;
    oracle_trans[i] = (o.BestTranslation() - data.wrists[i]).norm() * 100;
    oracle_proto_ok[i] = o.BestProtoPose() == data.proto_poses[i];
    Rng rng(seed, 2);
    for (int k = 0; k < samples; ++k) {
      const Eigen::VectorXd theta = model.Sample(d, skeleton, limits, rng);
      const double a = RotationAngle(PoseLayout::Rotation(theta).normalized(),
                                     data.camera_rotations[i]) *
                       180 / M_PI;
      const double t = (PoseLayout::Translation(theta) - data.wrists[i]).norm();
      if (a <= max_angle_deg && t <= max_dist) {
        best[i] = 1;
        break;
      }
    }
  });
  auto share = [n](const std::vector<int>& v) {
    long s = 0;
    for (int x : v) s += x;
    return double(s) / double(n);
  };
  row.top1 = share(top1);
  row.top1_by_depth.assign(kNumBands, 0.0);
  row.frames_by_depth.assign(kNumBands, 0);
  for (long i = 0; i < n; ++i) {
    const int b = DepthBand(data.wrists[i].z());
    row.top1_by_depth[b] += top1[i];
    ++row.frames_by_depth[b];
  }
  for (int b = 0; b < kNumBands; ++b) {
    if (row.frames_by_depth[b] > 0) {
      row.top1_by_depth[b] /= double(row.frames_by_depth[b]);
    }
  }
  row.top5 = share(top5);
  if (row.has_layer2) {
    row.rot_err_deg = Median(rot);
    row.trans_err_cm = Median(trans);
    row.proto_acc = share(proto_ok);
    row.oracle_rot_err_deg = Median(oracle_rot);
    row.oracle_trans_err_cm = Median(oracle_trans);
    row.oracle_proto_acc = share(oracle_proto_ok);
    row.best_of_k = share(best);
  }
  // Timing on one thread.
  using Clock = std::chrono::steady_clock;
  const long frames = std::min<long>(timing_frames, n);
  std::vector<double> l1_ms, infer_ms, draw_us;
  for (long i = 0; i < frames; ++i) {
    Rng rng(i);
    auto t0 = Clock::now();
    l1.Predict(data.rois[i], float(data.cameras[i].fx), data.z_bg, rng);
    l1_ms.push_back(
        std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    if (!row.has_layer2) continue;
    t0 = Clock::now();
    const PoseDistribution d = model.Infer(data.rois[i], data.cameras[i], i);
    infer_ms.push_back(
        std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    t0 = Clock::now();
    for (int k = 0; k < 10; ++k) model.Sample(d, skeleton, limits, rng);
    draw_us.push_back(
        std::chrono::duration<double, std::micro>(Clock::now() - t0).count() /
        10);
  }
  row.layer1_ms = Mean(l1_ms);
  row.infer_ms = Mean(infer_ms);
  row.draw_us = Mean(draw_us);
  return row;
}

void Reinit(int argc, char** argv) {
  cxxopts::Options cli(
      "handtrack-bench reinit",
      "Evaluate reinitializer models on a held-out training set: layer-1 "
      "top-1 / top-5 bin accuracy, model memory and training time (the "
      "paper's Table 2); with layer 2, rotation / translation / proto-pose "
      "quality and the share of frames with a sampled pose near the truth.");
  // clang-format off
  cli.add_options()
      ("m,model", "Model file(s) (handtrack-train output); one row each",
       cxxopts::value<std::vector<std::string>>())
      ("d,data", "Held-out training set (.h5)", cxxopts::value<std::string>())
      ("count", "Evaluate only the first N samples", cxxopts::value<long>())
      ("samples", "K: poses drawn per frame for best-of-K",
       cxxopts::value<int>()->default_value("100"))
      ("max-angle", "Best-of-K: rotation within this many degrees",
       cxxopts::value<double>()->default_value("30"))
      ("max-dist", "Best-of-K: translation within this many metres",
       cxxopts::value<double>()->default_value("0.05"))
      ("timing-frames", "Frames timed on one thread",
       cxxopts::value<int>()->default_value("300"))
      ("test-pixels", "Per-pixel models: evaluate this many pixels per RoI "
       "instead of the model's setting (0 = the model's)",
       cxxopts::value<int>()->default_value("0"))
      ("rotation-noise", "Sampling: per-axis rotation sigma in degrees "
       "(negative = the model's)", cxxopts::value<double>()->default_value("-1"))
      ("translation-noise", "Sampling: per-axis translation sigma in metres "
       "(negative = the model's)", cxxopts::value<double>()->default_value("-1"))
      ("top-bins", "Layer-2 bins evaluated per RoI (0 = the model's)",
       cxxopts::value<int>()->default_value("0"))
      ("csv", "Also write the table as CSV here", cxxopts::value<std::string>())
      ("threads", "Worker threads for the accuracy pass (0 = all cores)",
       cxxopts::value<int>()->default_value("0"));
  // clang-format on
  cxxopts::ParseResult args;
  if (!ParseOrHelp(cli, argc, argv, &args)) return;
  if (!args.count("model")) HT_THROW("--model is required");
  if (!args.count("data")) HT_THROW("--data is required");
  const fs::path data_path = args["data"].as<std::string>();
  const long count = args.count("count") ? args["count"].as<long>() : -1;
  std::map<RotationFrame, ReinitData> cache;
  const Skeleton skeleton = BuildSkeleton(DefaultHandShape());
  const JointLimits limits = DefaultJointLimits();
  SamplingOptions overrides;
  overrides.rotation_noise_deg = args["rotation-noise"].as<double>();
  overrides.translation_noise = args["translation-noise"].as<double>();
  overrides.top_bins = args["top-bins"].as<int>();
  std::vector<Row> rows;
  for (const auto& m : args["model"].as<std::vector<std::string>>()) {
    rows.push_back(
        Evaluate(m, data_path, count, &cache, args["samples"].as<int>(),
                 args["max-angle"].as<double>(), args["max-dist"].as<double>(),
                 args["threads"].as<int>(), args["timing-frames"].as<int>(),
                 args["test-pixels"].as<int>(), overrides, skeleton, limits));
  }
  const int k = args["samples"].as<int>();
  std::printf("%ld held-out frames of %s\n", cache.begin()->second.size(),
              data_path.filename().c_str());
  std::printf("%-24s %-7s %5s %5s %5s %9s %7s %7s %9s %9s %8s\n", "file",
              "model", "count", "depth", "width", "memory", "top-1", "top-5",
              "train", "peak mem", "L1 ms");
  for (const Row& r : rows) {
    std::printf(
        "%-24s %-7s %5d %5d %5d %7.1fMB %6.1f%% %6.1f%% %8.0fs %7.0fMB "
        "%8.3f\n",
        r.file.c_str(), r.model.c_str(), r.count, r.depth, r.width, r.memory_mb,
        100 * r.top1, 100 * r.top5, r.train_s, r.train_peak_mb, r.layer1_ms);
  }
  for (const Row& r : rows) {
    std::printf("%s top-1 by wrist depth:", r.file.c_str());
    for (int b = 0; b < kNumBands; ++b) {
      std::printf(
          " %s%.0f-%s m: %.1f%% (%ld)", b > 0 ? "| " : "", kDepthBands[b],
          b + 1 < kNumBands ? std::to_string(int(kDepthBands[b + 1])).c_str()
                            : "",
          100 * r.top1_by_depth[b], r.frames_by_depth[b]);
    }
    std::printf("\n");
  }
  for (const Row& r : rows) {
    if (!r.has_layer2) continue;
    std::printf(
        "%s layer 2 (top-1 bin / true bin): rotation %.1f / %.1f deg, "
        "translation %.1f / %.1f cm (medians), proto-pose %.1f%% / %.1f%%; "
        "best of %d within %.0f deg and %.0f cm: %.1f%%; inference %.2f ms, "
        "draw %.1f us\n",
        r.file.c_str(), r.rot_err_deg, r.oracle_rot_err_deg, r.trans_err_cm,
        r.oracle_trans_err_cm, 100 * r.proto_acc, 100 * r.oracle_proto_acc, k,
        args["max-angle"].as<double>(), 100 * args["max-dist"].as<double>(),
        100 * r.best_of_k, r.infer_ms, r.draw_us);
  }
  if (args.count("csv")) {
    std::ostringstream csv;
    csv << "file,model,count,depth,width,memory_mb,top1,top5,train_s,"
           "train_peak_mb,layer1_ms,rotation_err_deg,translation_err_cm,"
           "proto_acc,true_bin_rotation_err_deg,true_bin_translation_err_cm,"
           "true_bin_proto_acc,best_of_k,k,infer_ms,draw_us\n";
    for (const Row& r : rows) {
      csv << r.file << ',' << r.model << ',' << r.count << ',' << r.depth << ','
          << r.width << ',' << r.memory_mb << ',' << r.top1 << ',' << r.top5
          << ',' << r.train_s << ',' << r.train_peak_mb << ',' << r.layer1_ms;
      if (r.has_layer2) {
        csv << ',' << r.rot_err_deg << ',' << r.trans_err_cm << ','
            << r.proto_acc << ',' << r.oracle_rot_err_deg << ','
            << r.oracle_trans_err_cm << ',' << r.oracle_proto_acc << ','
            << r.best_of_k << ',' << k << ',' << r.infer_ms << ',' << r.draw_us;
      } else {
        csv << ",,,,,,,,,,";
      }
      csv << '\n';
    }
    WriteTextFile(args["csv"].as<std::string>(), csv.str());
  }
}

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
  if (!ParseOrHelp(cli, argc, argv, &args)) return;
  if (!args.count("model")) HT_THROW("--model is required");
  if (!args.count("data")) HT_THROW("--data is required");
  const fs::path model_path = args["model"].as<std::string>();
  const ReinitModel model = ReinitModel::Load(model_path);
  if (!model.segmenter) HT_THROW(model_path.string(), ": has no segmenter");
  const fs::path data_path = args["data"].as<std::string>();
  TrainingSetReader reader(data_path);
  const TrainingSetInfo& info = reader.info();
  if (!info.full_frames) {
    HT_THROW(data_path.string(),
             ": has no full frames (generate it with --full-frames)");
  }
  const long count = args.count("count")
                         ? std::min(args["count"].as<long>(), info.count)
                         : info.count;
  const int stride = std::max(1, args["stride"].as<int>());
  std::vector<long> hits(2 * count, 0), totals(2 * count, 0);
  for (long b = 0; b < count; b += 64) {
    const auto samples = reader.Read(b, std::min(64L, count - b));
    ParallelFor(
        0, long(samples.size()), args["threads"].as<int>(), [&](long k, int) {
          const auto& s = samples[k];
          const long f = b + k;
          std::vector<Eigen::Vector2i> pixels;
          std::vector<int> truth;
          for (int y = 0; y < s.frame_depth.height(); y += stride) {
            for (int x = 0; x < s.frame_depth.width(); x += stride) {
              const uint8_t l = s.frame_labels(x, y);
              if (s.frame_depth(x, y) >= info.background_depth ||
                  l == kLabelBackground) {
                continue;
              }
              pixels.emplace_back(x, y);
              truth.push_back(l >= kLabelPalm ? 1 : 0);
            }
          }
          const std::vector<double> p =
              HandProbabilities(*model.segmenter, s.frame_depth, info.camera,
                                info.background_depth, pixels);
          for (size_t i = 0; i < p.size(); ++i) {
            hits[2 * f + truth[i]] += int(p[i] > 0.5) == truth[i];
            ++totals[2 * f + truth[i]];
          }
        });
  }
  long h[2] = {0, 0}, t[2] = {0, 0};
  for (long f = 0; f < count; ++f) {
    for (int c = 0; c < 2; ++c) {
      h[c] += hits[2 * f + c];
      t[c] += totals[2 * f + c];
    }
  }
  auto pct = [](long a, long b) { return b > 0 ? 100.0 * a / b : 0.0; };
  std::printf(
      "%s on %ld frames of %s: %.1f%% of %ld foreground pixels correct "
      "(hand %.1f%% of %ld, arm %.1f%% of %ld; majority class %.1f%%)\n",
      model_path.filename().c_str(), count, data_path.filename().c_str(),
      pct(h[0] + h[1], t[0] + t[1]), t[0] + t[1], pct(h[1], t[1]), t[1],
      pct(h[0], t[0]), t[0], pct(std::max(t[0], t[1]), t[0] + t[1]));
}

// Tracks a generated FINGERPAINT-style sequence (optionally with a forced
// loss: the hand jumps and turns over) and reports joint errors, losses,
// recovery and per-stage times.
void Track(int argc, char** argv) {
  cxxopts::Options cli(
      "handtrack-bench track",
      "Track a generated sequence of the FINGERPAINT kind (global, poses or "
      "combined motion) rendered with the camera's noise, and report the "
      "mean joint error against the ground truth, the share of frames under "
      "--good metres, frames lost, recovery after a forced loss and "
      "milliseconds per stage.");
  // clang-format off
  cli.add_options()
      ("m,model", "Reinitializer bundle (default: models/reinit/default.h5)",
       cxxopts::value<std::string>())
      ("hand", "Hand mesh: a .glb path or a name in models/hands/",
       cxxopts::value<std::string>()->default_value("adult_medium"))
      ("c,camera", "Camera (name or YAML path)",
       cxxopts::value<std::string>()->default_value("kinect_v2"))
      ("noise", "camera (the camera's noise model) or none",
       cxxopts::value<std::string>()->default_value("camera"))
      ("sequence", "global, poses or combined",
       cxxopts::value<std::string>()->default_value("combined"))
      ("frames", "Frames to track", cxxopts::value<int>()->default_value("300"))
      ("distance", "Mean hand distance, metres",
       cxxopts::value<double>()->default_value("0.7"))
      ("seed", "Sequence seed", cxxopts::value<uint64_t>()->default_value("3003"))
      ("jump-at", "Forced loss: from this frame on the hand is --jump metres "
       "to the side and turned over (-1 = none)",
       cxxopts::value<int>()->default_value("-1"))
      ("jump", "Forced loss: sideways jump, metres",
       cxxopts::value<double>()->default_value("0.3"))
      ("particles", "PSO particles", cxxopts::value<int>()->default_value("100"))
      ("generations", "PSO generations", cxxopts::value<int>()->default_value("30"))
      ("roi-size", "RoI tile size S (must match the model)",
       cxxopts::value<int>()->default_value("64"))
      ("no-ages", "Ablation: one swarm, no particle ages")
      ("no-finger-adjust", "Ablation: no per-generation finger adjustments")
      ("no-rerandomize", "Ablation: no every-third-generation re-randomization")
      ("no-reinit", "Ablation: no reinitializer draws (perturbations and "
       "splices only; needs a tracked start)")
      ("no-swarm-per-bin", "Ablation (the paper's fitter): reinitializer "
       "draws of all bins share one swarm per age")
      ("no-fill-holes", "Ablation (the paper's RoI): no filling of sensor "
       "dropouts")
      ("good", "A frame is good when its mean joint error is below this, metres",
       cxxopts::value<double>()->default_value("0.03"))
      ("backend", "Renderer: cpu, egl or auto",
       cxxopts::value<std::string>()->default_value("cpu"))
      ("threads", "Renderer threads (0 = all cores)",
       cxxopts::value<int>()->default_value("0"))
      ("csv", "Append a result row to this CSV", cxxopts::value<std::string>())
      ("per-frame", "Print every frame's error");
  // clang-format on
  AddSwarmOptions(cli);
  cxxopts::ParseResult args;
  if (!ParseOrHelp(cli, argc, argv, &args)) return;
  const std::string kinds[] = {"global", "poses", "combined"};
  const std::string kind = args["sequence"].as<std::string>();
  const int sequence = int(std::find(std::begin(kinds), std::end(kinds), kind) -
                           std::begin(kinds));
  if (sequence == 3) {
    HT_THROW("--sequence must be global, poses or combined, not '", kind, "'");
  }
  const fs::path model_path = args.count("model")
                                  ? fs::path(args["model"].as<std::string>())
                                  : DataDir() / "models/reinit/default.h5";
  auto model =
      std::make_shared<const ReinitModel>(ReinitModel::Load(model_path));

  GeneratorInputs in;
  const fs::path camera_path = ResolveConfig(args["camera"].as<std::string>(),
                                             "configs/cameras", "camera");
  in.camera = LoadCamera(camera_path);
  in.noise = ResolveSensorNoise(camera_path, args["noise"].as<std::string>());
  in.limits = DefaultJointLimits();
  in.proto_poses = DefaultProtoPoses();
  const fs::path hand_path = ResolveHandMesh(args["hand"].as<std::string>());
  in.model = LoadHandModel(hand_path);
  in.model.limits = in.limits;
  in.render.backend = ParseRenderBackend(args["backend"].as<std::string>());
  in.render.num_threads = args["threads"].as<int>();
  in.render.background_depth = model->background_depth();

  FingerpaintOptions fo;
  fo.frames = args["frames"].as<int>();
  fo.seed = args["seed"].as<uint64_t>();
  fo.distance = args["distance"].as<double>();
  const std::string bad = fo.Validate();
  if (!bad.empty()) HT_THROW(bad);
  std::vector<Eigen::VectorXd> poses =
      FingerpaintSequencePoses(in, in.model, fo, sequence, 0);
  const int jump_at = args["jump-at"].as<int>();
  const PoseLayout& layout = in.model.layout();
  for (int f = std::max(jump_at, 0); jump_at >= 0 && f < fo.frames; ++f) {
    poses[f].segment<3>(layout.kTranslation) -=
        Eigen::Vector3d(args["jump"].as<double>(), 0, 0);
    layout.SetRotation(
        Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY())) *
            layout.Rotation(poses[f]),
        &poses[f]);
  }
  std::fprintf(stderr, "rendering %d frames...\n", fo.frames);
  const std::vector<DepthImage> frames =
      RenderSequenceFrames(in, in.model, poses, fo.seed, 0);

  TrackerOptions to;
  to.render = in.render;
  to.roi.size = args["roi-size"].as<int>();
  to.fitter.pso.particles = args["particles"].as<int>();
  to.fitter.pso.generations = args["generations"].as<int>();
  ApplySwarmOptions(args, &to.fitter.pso);
  to.fitter.pso.use_ages = !args.count("no-ages");
  to.fitter.adjust_fingers = !args.count("no-finger-adjust");
  to.fitter.rerandomize = !args.count("no-rerandomize");
  to.use_reinitializer = !args.count("no-reinit");
  to.fitter.swarm_per_bin = !args.count("no-swarm-per-bin");
  if (args.count("no-fill-holes")) to.roi.fill_passes = 0;
  Tracker tracker(model, in.model, in.camera, to);
  if (args.count("no-reinit")) tracker.SetPose(poses[0]);

  const double good = args["good"].as<double>();
  std::vector<double> errors;
  long lost = 0, not_found = 0, n_good = 0;
  int recovered = -1;
  TrackTimings sum;
  const auto start = std::chrono::steady_clock::now();
  for (int f = 0; f < fo.frames; ++f) {
    const TrackResult r = tracker.Track(frames[f]);
    const Eigen::Matrix3Xd truth = KeypointPositions(
        ForwardKinematics(in.model.skeleton, layout, poses[f]));
    const double e = r.hand_found ? (r.joints - truth).colwise().norm().mean()
                                  : std::numeric_limits<double>::infinity();
    errors.push_back(e);
    lost += r.lost;
    not_found += !r.hand_found;
    n_good += e < good;
    if (jump_at >= 0 && f >= jump_at && recovered < 0 && e < good) {
      recovered = f - jump_at;
    }
    sum.roi_ms += r.timings.roi_ms;
    sum.reinit_ms += r.timings.reinit_ms;
    sum.fit_ms += r.timings.fit_ms;
    sum.total_ms += r.timings.total_ms;
    if (args.count("per-frame")) {
      double rot_deg = NAN, wrist_mm = NAN, truth_energy = NAN;
      if (r.hand_found) {
        PoseBatch batch;
        batch.Append(SkinningMatrices(
            in.model.skeleton,
            ForwardKinematics(in.model.skeleton, layout, poses[f])));
        std::vector<float> e_truth;
        tracker.renderer().Energies(r.roi.View(in.camera), batch, r.roi.tile,
                                    &e_truth);
        truth_energy = e_truth[0];
        rot_deg =
            layout.Rotation(r.pose).angularDistance(layout.Rotation(poses[f])) *
            180.0 / M_PI;
        wrist_mm = (PoseLayout::Translation(r.pose) -
                    PoseLayout::Translation(poses[f]))
                       .norm() *
                   1e3;
      }
      std::printf(
          "frame %4d: error %7.1f mm (rotation %5.1f deg, wrist %5.1f mm), "
          "energy %.1f (truth %.1f), confidence %.2f, %6.1f ms%s%s\n",
          f, e * 1e3, rot_deg, wrist_mm, r.energy, truth_energy, r.confidence,
          r.timings.total_ms, r.lost ? ", lost: " : "",
          r.lost ? r.reason.c_str() : "");
    } else if (f % 10 == 9 || f + 1 == fo.frames) {
      std::fprintf(stderr, "\rtracked %d/%d frames", f + 1, fo.frames);
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  std::fprintf(stderr, "\n");
  std::vector<double> finite;
  for (double e : errors) {
    if (std::isfinite(e)) finite.push_back(e);
  }
  const int n = fo.frames;
  const double mean_mm = finite.empty() ? NAN : Mean(finite) * 1e3;
  const double median_mm = finite.empty() ? NAN : Median(finite) * 1e3;
  std::printf(
      "%s sequence, %d frames, %s at %.2f m, %d particles x %d generations, "
      "%dx%d RoI\n",
      kind.c_str(), n, hand_path.stem().c_str(), fo.distance,
      to.fitter.pso.particles, to.fitter.pso.generations, to.roi.size,
      to.roi.size);
  std::printf(
      "mean joint error %.1f mm (median %.1f, over %zu frames with a hand); "
      "%.1f%% of frames under %.0f mm; %ld lost, %ld without a hand found\n",
      mean_mm, median_mm, finite.size(), 100.0 * n_good / n, good * 1e3, lost,
      not_found);
  if (jump_at >= 0) {
    if (recovered >= 0) {
      std::printf(
          "forced loss at frame %d: back under %.0f mm after %d frames\n",
          jump_at, good * 1e3, recovered);
    } else {
      std::printf("forced loss at frame %d: not back under %.0f mm\n", jump_at,
                  good * 1e3);
    }
  }
  std::printf(
      "ms per frame: roi %.2f, reinit %.2f, fit %.2f, total %.2f (%.1f fps; "
      "wall %.1f s)\n",
      sum.roi_ms / n, sum.reinit_ms / n, sum.fit_ms / n, sum.total_ms / n,
      1000.0 * n / sum.total_ms, seconds);
  if (args.count("csv")) {
    const fs::path csv = args["csv"].as<std::string>();
    const bool header = !fs::exists(csv);
    std::ofstream out(csv, std::ios::app);
    if (header) {
      out << "sequence,frames,hand,particles,generations,roi,ablation,"
             "mean_mm,median_mm,good_pct,lost,not_found,recovery_frames,"
             "roi_ms,reinit_ms,fit_ms,total_ms,fps\n";
    }
    std::string ablation;
    for (const char* a :
         {"no-ages", "no-finger-adjust", "no-rerandomize", "no-reinit"}) {
      if (args.count(a))
        ablation += std::string(ablation.empty() ? "" : "+") + a;
    }
    out << kind << "," << n << "," << hand_path.stem().string() << ","
        << to.fitter.pso.particles << "," << to.fitter.pso.generations << ","
        << to.roi.size << "," << (ablation.empty() ? "none" : ablation) << ","
        << mean_mm << "," << median_mm << "," << 100.0 * n_good / n << ","
        << lost << "," << not_found << "," << recovered << "," << sum.roi_ms / n
        << "," << sum.reinit_ms / n << "," << sum.fit_ms / n << ","
        << sum.total_ms / n << "," << 1000.0 * n / sum.total_ms << "\n";
    if (!out) HT_THROW("cannot write ", csv.string());
  }
}

// Per-stage times of the tracker at several swarm sizes and on every
// renderer backend that can be created here.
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
  std::vector<std::pair<int, int>> settings;
  {
    std::stringstream list(args["settings"].as<std::string>());
    for (std::string item; std::getline(list, item, ',');) {
      int p = 0, g = 0;
      char x = 0;
      std::stringstream one(item);
      if (!(one >> p >> x >> g) || x != 'x' || p < 1 || g < 1) {
        HT_THROW("--settings: '", item, "' is not PARTICLESxGENERATIONS");
      }
      settings.emplace_back(p, g);
    }
  }
  const fs::path model_path = args.count("model")
                                  ? fs::path(args["model"].as<std::string>())
                                  : DataDir() / "models/reinit/default.h5";
  auto model =
      std::make_shared<const ReinitModel>(ReinitModel::Load(model_path));
  GeneratorInputs in;
  const fs::path camera_path =
      ResolveConfig("kinect_v2", "configs/cameras", "camera");
  in.camera = LoadCamera(camera_path);
  in.noise = ResolveSensorNoise(camera_path, "camera");
  in.limits = DefaultJointLimits();
  in.proto_poses = DefaultProtoPoses();
  in.model = LoadHandModel(ResolveHandMesh("adult_medium"));
  in.model.limits = in.limits;
  in.render.backend = RenderBackend::kCpu;
  in.render.background_depth = model->background_depth();
  FingerpaintOptions fo;
  fo.frames = std::max(1, args["frames"].as<int>());
  const std::vector<Eigen::VectorXd> poses =
      FingerpaintSequencePoses(in, in.model, fo, 2, 0);
  const std::vector<DepthImage> frames =
      RenderSequenceFrames(in, in.model, poses, fo.seed, 0);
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
      TrackTimings sum;
      double error = 0;
      for (size_t f = 0; f < frames.size(); ++f) {
        const TrackResult r = tracker->Track(frames[f]);
        sum.roi_ms += r.timings.roi_ms;
        sum.reinit_ms += r.timings.reinit_ms;
        sum.fit_ms += r.timings.fit_ms;
        sum.total_ms += r.timings.total_ms;
        const Eigen::Matrix3Xd truth = KeypointPositions(
            ForwardKinematics(in.model.skeleton, in.model.layout(), poses[f]));
        error +=
            r.hand_found ? (r.joints - truth).colwise().norm().mean() : 0.1;
      }
      const double n = double(frames.size());
      std::printf("%-8s %9d %11d %8.2f %9.2f %8.2f %9.2f %6.1f %10.1f\n",
                  tracker->renderer().Name().c_str(), p, g, sum.roi_ms / n,
                  sum.reinit_ms / n, sum.fit_ms / n, sum.total_ms / n,
                  1000.0 * n / sum.total_ms, 1e3 * error / n);
      csv << tracker->renderer().Name() << "," << p << "," << g << ","
          << sum.roi_ms / n << "," << sum.reinit_ms / n << "," << sum.fit_ms / n
          << "," << sum.total_ms / n << "," << 1000.0 * n / sum.total_ms << ","
          << 1e3 * error / n << "\n";
    }
  }
  if (args.count("csv"))
    WriteTextFile(args["csv"].as<std::string>(), csv.str());
}

}  // namespace

int main(int argc, char** argv) {
  return RunTool("handtrack-bench", [&] {
    if (argc > 1 && std::string(argv[1]) == "reinit") {
      Reinit(argc - 1, argv + 1);
    } else if (argc > 1 && std::string(argv[1]) == "segmenter") {
      Segmenter(argc - 1, argv + 1);
    } else if (argc > 1 && std::string(argv[1]) == "track") {
      Track(argc - 1, argv + 1);
    } else if (argc > 1 && std::string(argv[1]) == "synthetic") {
      Synthetic(argc - 1, argv + 1);
    } else if (argc > 1 && std::string(argv[1]) == "fingerpaint") {
      Fingerpaint(argc - 1, argv + 1);
    } else if (argc > 1 && std::string(argv[1]) == "speed") {
      Speed(argc - 1, argv + 1);
    } else if (argc > 1 && (std::string(argv[1]) == "--help" ||
                            std::string(argv[1]) == "-h")) {
      std::cout << "Usage: handtrack-bench "
                   "reinit|segmenter|track|synthetic|fingerpaint|speed "
                   "[OPTION...]\n"
                   "  reinit     evaluate reinitializer models "
                   "(handtrack-bench reinit --help)\n"
                   "  segmenter  evaluate a model's hand/arm segmenter "
                   "(handtrack-bench segmenter --help)\n"
                   "  track      track a generated sequence against its ground "
                   "truth (handtrack-bench track --help)\n"
                   "  synthetic  the SYNTHETIC evaluation and its ablations "
                   "(handtrack-bench synthetic --help)\n"
                   "  fingerpaint  the FINGERPAINT evaluation "
                   "(handtrack-bench fingerpaint --help)\n"
                   "  speed      per-stage times per setting and backend "
                   "(handtrack-bench speed --help)\n";
    } else {
      HT_THROW(
          "unknown or missing benchmark; usage: handtrack-bench "
          "reinit|segmenter|track|synthetic|fingerpaint|speed --help");
    }
  });
}
