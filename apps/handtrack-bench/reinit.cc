// handtrack-bench reinit: the reinitializer's evaluation (the paper's
// Table 2 and its layer-2 experiments), one row per model.
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "common/app_main.h"
#include "handtrack/eval/reinit_eval.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"
#include "handtrack/util/output.h"
#include "subcommands.h"

namespace handtrack {
namespace bench {
namespace {

namespace fs = std::filesystem;

using Row = std::pair<std::string, ReinitEvalResult>;  // file name, result

void PrintRows(const std::vector<Row>& rows, const ReinitEvalOptions& o) {
  std::printf("%-24s %-7s %5s %5s %5s %9s %7s %7s %9s %9s %8s\n", "file",
              "model", "count", "depth", "width", "memory", "top-1", "top-5",
              "train", "peak mem", "L1 ms");
  for (const auto& [file, r] : rows) {
    std::printf(
        "%-24s %-7s %5d %5d %5d %7.1fMB %6.1f%% %6.1f%% %8.0fs %7.0fMB "
        "%8.3f\n",
        file.c_str(), r.model.c_str(), r.count, r.depth, r.width, r.memory_mb,
        100 * r.top1, 100 * r.top5, r.train_s, r.train_peak_mb, r.layer1_ms);
  }
  for (const auto& [file, r] : rows) {
    std::printf("%s top-1 by wrist depth:", file.c_str());
    for (int b = 0; b < kNumWristDepthBands; ++b) {
      std::printf(" %s%.0f-%s m: %.1f%% (%ld)", b > 0 ? "| " : "",
                  kWristDepthBands[b],
                  b + 1 < kNumWristDepthBands
                      ? std::to_string(int(kWristDepthBands[b + 1])).c_str()
                      : "",
                  100 * r.top1_by_depth[b], r.frames_by_depth[b]);
    }
    std::printf("\n");
  }
  for (const auto& [file, r] : rows) {
    if (!r.has_layer2) continue;
    std::printf(
        "%s layer 2 (top-1 bin / true bin): rotation %.1f / %.1f deg, "
        "translation %.1f / %.1f cm (medians), proto-pose %.1f%% / %.1f%%; "
        "best of %d within %.0f deg and %.0f cm: %.1f%%; inference %.2f ms, "
        "draw %.1f us\n",
        file.c_str(), r.rot_err_deg, r.oracle_rot_err_deg, r.trans_err_cm,
        r.oracle_trans_err_cm, 100 * r.proto_acc, 100 * r.oracle_proto_acc,
        o.samples, o.max_angle_deg, 100 * o.max_dist, 100 * r.best_of_k,
        r.infer_ms, r.draw_us);
  }
}

std::string Csv(const std::vector<Row>& rows, const ReinitEvalOptions& o) {
  std::ostringstream csv;
  csv << "file,model,count,depth,width,memory_mb,top1,top5,train_s,"
         "train_peak_mb,layer1_ms,rotation_err_deg,translation_err_cm,"
         "proto_acc,true_bin_rotation_err_deg,true_bin_translation_err_cm,"
         "true_bin_proto_acc,best_of_k,k,infer_ms,draw_us\n";
  for (const auto& [file, r] : rows) {
    csv << file << ',' << r.model << ',' << r.count << ',' << r.depth << ','
        << r.width << ',' << r.memory_mb << ',' << r.top1 << ',' << r.top5
        << ',' << r.train_s << ',' << r.train_peak_mb << ',' << r.layer1_ms;
    if (r.has_layer2) {
      csv << ',' << r.rot_err_deg << ',' << r.trans_err_cm << ',' << r.proto_acc
          << ',' << r.oracle_rot_err_deg << ',' << r.oracle_trans_err_cm << ','
          << r.oracle_proto_acc << ',' << r.best_of_k << ',' << o.samples << ','
          << r.infer_ms << ',' << r.draw_us;
    } else {
      csv << ",,,,,,,,,,";
    }
    csv << '\n';
  }
  return csv.str();
}

}  // namespace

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
  if (!ParseOrHelp(cli, argc, argv, &args, {"model", "data"})) return;
  const fs::path data_path = args["data"].as<std::string>();
  const long count = args.count("count") ? args["count"].as<long>() : -1;
  if (args.count("count") && count < 1) {
    HT_THROW("--count must be >= 1, got ", count);
  }
  const int test_pixels = args["test-pixels"].as<int>();
  if (test_pixels < 0 || test_pixels > 65536) {
    HT_THROW("--test-pixels must be in [0, 65536] (0 = the model's), got ",
             test_pixels);
  }
  if (args["samples"].as<int>() < 1 || args["samples"].as<int>() > 100000) {
    HT_THROW("--samples must be in [1, 100000], got ",
             args["samples"].as<int>());
  }
  if (args["timing-frames"].as<int>() < 0) {
    HT_THROW("--timing-frames must be >= 0");
  }
  if (args.count("csv")) CheckWritable(args["csv"].as<std::string>(), "--csv");
  ReinitEvalOptions options;
  options.samples = args["samples"].as<int>();
  options.max_angle_deg = args["max-angle"].as<double>();
  options.max_dist = args["max-dist"].as<double>();
  options.threads = args["threads"].as<int>();
  options.timing_frames = args["timing-frames"].as<int>();
  options.test_pixels = test_pixels;
  options.rotation_noise_deg = args["rotation-noise"].as<double>();
  options.translation_noise = args["translation-noise"].as<double>();
  options.top_bins = args["top-bins"].as<int>();
  // The held-out set read once per rotation frame the models use.
  std::map<RotationFrame, ReinitData> data;
  std::vector<Row> rows;
  for (const fs::path path : args["model"].as<std::vector<std::string>>()) {
    ReinitModel model = ReinitModel::Load(path);
    ApplyReinitEvalOverrides(options, &model);
    if (!data.count(model.rotation_frame)) {
      data[model.rotation_frame] =
          ReinitData::Read(data_path, model.rotation_frame, 0, count);
      if (data.at(model.rotation_frame).size() == 0) {
        HT_THROW(data_path.string(), ": no samples");
      }
    }
    const ReinitData& d = data.at(model.rotation_frame);
    if (!model.layer1) HT_THROW(path.string(), ": has no layer 1");
    if (model.roi_size() != d.rois[0].width()) {
      HT_THROW(path.string(), ": expects ", model.roi_size(), "x",
               model.roi_size(), " RoIs, the data has ", d.rois[0].width());
    }
    rows.emplace_back(path.filename().string(),
                      EvaluateReinit(model, d, options));
  }
  std::printf("%ld held-out frames of %s\n", data.begin()->second.size(),
              data_path.filename().c_str());
  PrintRows(rows, options);
  if (args.count("csv")) {
    WriteTextFile(args["csv"].as<std::string>(), Csv(rows, options));
  }
}

}  // namespace bench
}  // namespace handtrack
