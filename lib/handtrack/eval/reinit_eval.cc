#include "handtrack/eval/reinit_eval.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numeric>

#include "handtrack/geometry/rotation.h"
#include "handtrack/hand/hand_shape.h"
#include "handtrack/hand/pose_layout.h"
#include "handtrack/hand/skeleton.h"
#include "handtrack/io/config_io.h"
#include "handtrack/util/parallel.h"
#include "handtrack/util/random.h"

namespace handtrack {

namespace {

int DepthBand(double z) {
  int b = 0;
  while (b + 1 < kNumWristDepthBands && z >= kWristDepthBands[b + 1]) ++b;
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

double Share(const std::vector<int>& v) {
  long s = 0;
  for (int x : v) s += x;
  return double(s) / double(v.size());
}

// Whether `truth` is the first of the scores' order, and among the top 5.
void TopK(const std::vector<double>& scores, int truth, int* top1, int* top5) {
  std::vector<int> order(scores.size());
  std::iota(order.begin(), order.end(), 0);
  std::partial_sort(order.begin(), order.begin() + 5, order.end(),
                    [&](int a, int b) { return scores[a] > scores[b]; });
  *top1 = order[0] == truth;
  *top5 =
      std::find(order.begin(), order.begin() + 5, truth) != order.begin() + 5;
}

// Layer-1 kind, size and the training time and peak memory the model's
// config recorded.
void Describe(const ReinitModel& model, ReinitEvalResult* r) {
  const Layer1Classifier& l1 = *model.layer1;
  r->model = Layer1KindName(l1.kind());
  r->count = l1.Count();
  r->depth = l1.Depth();
  r->width = l1.Width();
  r->memory_mb = double(l1.MemoryBytes()) / 1e6;
  const auto config =
      nlohmann::json::parse(model.config_json(), nullptr, false);
  if (config.is_object() && config.contains("timings") &&
      config["timings"].contains("layer1")) {
    r->train_s = config["timings"]["layer1"].get<double>();
    if (config.contains("peak_memory")) {
      r->train_peak_mb = config["peak_memory"].value("layer1", 0.0) / 1e6;
    }
  }
  for (bool d : model.layer2_done) r->has_layer2 = r->has_layer2 || d;
}

// Mean layer-1, inference and per-draw times on one thread.
void Time(const ReinitModel& model, const ReinitData& data,
          const ReinitEvalOptions& options, const Skeleton& skeleton,
          const JointLimits& limits, ReinitEvalResult* r) {
  using Clock = std::chrono::steady_clock;
  const Layer1Classifier& l1 = *model.layer1;
  const long frames = std::min<long>(options.timing_frames, data.size());
  std::vector<double> l1_ms, infer_ms, draw_us;
  for (long i = 0; i < frames; ++i) {
    Rng rng(i);
    auto t0 = Clock::now();
    l1.Predict(data.rois[i], float(data.cameras[i].fx), data.z_bg, rng);
    l1_ms.push_back(
        std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    if (!r->has_layer2) continue;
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
  r->layer1_ms = Mean(l1_ms);
  r->infer_ms = Mean(infer_ms);
  r->draw_us = Mean(draw_us);
}

}  // namespace

void ApplyReinitEvalOverrides(const ReinitEvalOptions& options,
                              ReinitModel* model) {
  if (options.rotation_noise_deg >= 0) {
    model->sampling.rotation_noise_deg = options.rotation_noise_deg;
  }
  if (options.translation_noise >= 0) {
    model->sampling.translation_noise = options.translation_noise;
  }
  if (options.top_bins > 0) model->sampling.top_bins = options.top_bins;
  if (options.test_pixels > 0) {
    if (model->layer1) model->layer1->set_test_pixels(options.test_pixels);
    model->layer2_pixels.test_pixels = options.test_pixels;
  }
}

ReinitEvalResult EvaluateReinit(const ReinitModel& model,
                                const ReinitData& data,
                                const ReinitEvalOptions& options) {
  const Skeleton skeleton = BuildSkeleton(DefaultHandShape());
  const JointLimits limits = DefaultJointLimits();
  ReinitEvalResult row;
  Describe(model, &row);
  const Layer1Classifier& l1 = *model.layer1;
  const long n = data.size();
  std::vector<int> top1(n, 0), top5(n, 0), proto_ok(n, 0),
      oracle_proto_ok(n, 0), best(n, 0);
  std::vector<double> rot(n, 0), trans(n, 0), oracle_rot(n, 0),
      oracle_trans(n, 0);
  ParallelFor(0, n, options.threads, [&](long i, int) {
    const uint64_t seed = MixSeed(12345, uint64_t(i));
    if (!row.has_layer2) {
      Rng rng(seed);
      const auto p =
          l1.Predict(data.rois[i], float(data.cameras[i].fx), data.z_bg, rng);
      TopK(p, data.bins[i], &top1[i], &top5[i]);
      return;
    }
    const PoseDistribution d = model.Infer(data.rois[i], data.cameras[i], seed);
    TopK(d.layer1, data.bins[i], &top1[i], &top5[i]);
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
    for (int k = 0; k < options.samples; ++k) {
      const Eigen::VectorXd theta = model.Sample(d, skeleton, limits, rng);
      const double a = RotationAngle(PoseLayout::Rotation(theta).normalized(),
                                     data.camera_rotations[i]) *
                       180 / M_PI;
      const double t = (PoseLayout::Translation(theta) - data.wrists[i]).norm();
      if (a <= options.max_angle_deg && t <= options.max_dist) {
        best[i] = 1;
        break;
      }
    }
  });
  row.top1 = Share(top1);
  row.top1_by_depth.assign(kNumWristDepthBands, 0.0);
  row.frames_by_depth.assign(kNumWristDepthBands, 0);
  for (long i = 0; i < n; ++i) {
    const int b = DepthBand(data.wrists[i].z());
    row.top1_by_depth[b] += top1[i];
    ++row.frames_by_depth[b];
  }
  for (int b = 0; b < kNumWristDepthBands; ++b) {
    if (row.frames_by_depth[b] > 0) {
      row.top1_by_depth[b] /= double(row.frames_by_depth[b]);
    }
  }
  row.top5 = Share(top5);
  if (row.has_layer2) {
    row.rot_err_deg = Median(rot);
    row.trans_err_cm = Median(trans);
    row.proto_acc = Share(proto_ok);
    row.oracle_rot_err_deg = Median(oracle_rot);
    row.oracle_trans_err_cm = Median(oracle_trans);
    row.oracle_proto_acc = Share(oracle_proto_ok);
    row.best_of_k = Share(best);
  }
  Time(model, data, options, skeleton, limits, &row);
  return row;
}

}  // namespace handtrack
