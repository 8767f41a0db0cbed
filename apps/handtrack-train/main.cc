// handtrack-train: trains the reinitializer's parts (hand/arm segmenter,
// layer 1, slices of layer-2 bins) into model files of the format
// "handtrack.reinitializer", and joins parts into the runtime's bundle.
#include <chrono>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/app_main.h"
#include "handtrack/dataset/training_set.h"
#include "handtrack/io/config_io.h"
#include "handtrack/reinit/reinit_model.h"
#include "handtrack/train/reinit_data.h"
#include "handtrack/train/train_layer1.h"
#include "handtrack/train/train_layer2.h"
#include "handtrack/train/train_segmenter.h"
#include "handtrack/util/error.h"
#include "handtrack/util/logging.h"
#include "handtrack/util/memory.h"

namespace fs = std::filesystem;
using namespace handtrack;
using nlohmann::json;

namespace {

std::pair<int, int> ParseBins(const std::string& text, int num_bins) {
  int a = 0, b = 0;
  char dash = 0;
  std::stringstream in(text);
  in >> a;
  if (in && in.peek() == '-') {
    in >> dash >> b;
  } else {
    b = a;
  }
  if (!in || !in.eof() || a < 0 || b < a || b >= num_bins) {
    HT_THROW("--bins must be A-B with 0 <= A <= B < ", num_bins, ", got '",
             text, "'");
  }
  return {a, b};
}

// The model's frame from a training set: its rotation bins, proto-poses and
// RoI size.
ReinitModel EmptyModel(const TrainingSetInfo& info, const fs::path& data,
                       const std::string& protoposes_dir) {
  std::vector<ProtoPose> protos = protoposes_dir.empty()
                                      ? DefaultProtoPoses()
                                      : LoadProtoPoses(protoposes_dir);
  if (protos.size() != info.proto_pose_names.size()) {
    HT_THROW(data.string(), ": made with ", info.proto_pose_names.size(),
             " proto-poses, but ", protos.size(), " are loaded");
  }
  for (size_t i = 0; i < protos.size(); ++i) {
    if (protos[i].name != info.proto_pose_names[i]) {
      HT_THROW(data.string(), ": proto-pose ", i, " is '",
               info.proto_pose_names[i], "', the loaded one is '",
               protos[i].name, "'");
    }
  }
  std::vector<Eigen::Quaterniond> bins;
  for (const auto& q : info.rotation_bins) {
    bins.emplace_back(q[0], q[1], q[2], q[3]);
  }
  return ReinitModel(RotationBins(bins), protos, info.roi_size,
                     info.background_depth, "");
}

json TrainingSetJson(const TrainingSetInfo& info, const fs::path& path) {
  json j = json::parse(info.config_json, nullptr, false);
  if (j.is_discarded()) j = json::object();
  j["file"] = path.filename().string();
  j["count"] = info.count;
  return j;
}

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
      .count();
}

void Report(const ReinitModel& model, const fs::path& out, double seconds) {
  std::cout << out.string() << ": trained in " << seconds << " s; model "
            << FormatBytes(double(model.MemoryBytes())) << "; peak memory "
            << FormatBytes(double(PeakResidentBytes())) << std::endl;
}

void Train(int argc, char** argv) {
  cxxopts::Options cli(
      "handtrack-train",
      "Train the reinitializer (docs/reinitializer.md): --stage segmenter, "
      "layer1 or layer2 trains one part from a training set into a model "
      "file; --stage bundle joins parts into the runtime's model.");
  Layer1Options l1;
  Layer2Options l2;
  SegmenterOptions seg;
  // clang-format off
  cli.add_options()
      ("stage", "segmenter | layer1 | layer2 | bundle", cxxopts::value<std::string>())
      ("d,data", "Training set (.h5; segmenter: made with --full-frames)",
       cxxopts::value<std::string>())
      ("o,output", "Output model file (.h5)", cxxopts::value<std::string>())
      ("model", "Layer 1: ferns, forest or jungle",
       cxxopts::value<std::string>()->default_value("ferns"))
      ("ferns", "Ferns: number of ferns",
       cxxopts::value<int>()->default_value(std::to_string(l1.ferns.num_ferns)))
      ("bits", "Ferns: bits per fern",
       cxxopts::value<int>()->default_value(std::to_string(l1.ferns.bits)))
      ("patch", "Ferns: tests of a fern within +-patch pixels of its centre "
       "(0 = anywhere in the RoI)",
       cxxopts::value<int>()->default_value(std::to_string(l1.ferns.patch_radius)))
      ("max-threshold", "Ferns: test thresholds within +-this many metres",
       cxxopts::value<double>()->default_value(std::to_string(l1.ferns.max_threshold)))
      ("epochs", "Ferns: SGD epochs",
       cxxopts::value<int>()->default_value(std::to_string(l1.ferns.epochs)))
      ("fern-training", "Ferns: discriminative or naive_bayes",
       cxxopts::value<std::string>()->default_value(l1.ferns.training))
      ("trees", "Forest: trees (layer 1: default 1, segmenter: 3)",
       cxxopts::value<int>())
      ("dags", "Jungle: DAGs (layer 1: 3, layer 2: 1)", cxxopts::value<int>())
      ("width", "Jungle: width limit (layer 1: 2048, layer 2: 128)",
       cxxopts::value<int>())
      ("depth", "Tree / DAG depth (forest 22, layer-1 jungle 45, layer 2 20, "
       "segmenter 16)", cxxopts::value<int>())
      ("candidates", "Candidate features per split",
       cxxopts::value<int>())
      ("min-split", "Nodes with fewer samples become leaves",
       cxxopts::value<int>())
      ("pixels", "Per-pixel models: foreground pixels per training image",
       cxxopts::value<int>())
      ("test-pixels", "Per-pixel models: pixels per RoI at inference",
       cxxopts::value<int>())
      ("radius", "Per-pixel features: offsets within +-radius metres",
       cxxopts::value<float>())
      ("bins", "Layer 2: train bins A-B (inclusive) only", cxxopts::value<std::string>())
      ("count", "Use only the first N samples of the training set",
       cxxopts::value<long>())
      ("protoposes", "Proto-pose directory (default: the shipped ones)",
       cxxopts::value<std::string>()->default_value(""))
      ("rotation-frame", "Layers 1-2: bin and regress rotations in the camera "
       "frame or relative to the RoI's viewing ray (view)",
       cxxopts::value<std::string>()->default_value("view"))
      ("turns", "Layers 1-2: add 1 or 3 copies of each RoI turned by 180 or "
       "90 degree steps about its viewing ray (1 = none, 2, 4)",
       cxxopts::value<int>()->default_value("1"))
      ("seed", "Seed", cxxopts::value<uint64_t>()->default_value("1"))
      ("threads", "Worker threads (0 = all cores)",
       cxxopts::value<int>()->default_value("0"))
      ("quiet", "No progress output")
      ("parts", "Bundle: the part files to join", cxxopts::value<std::vector<std::string>>());
  // clang-format on
  cli.parse_positional({"parts"});
  cli.positional_help("[PART.h5...]");
  cxxopts::ParseResult args;
  if (!ParseOrHelp(cli, argc, argv, &args)) return;
  if (!args.count("stage")) HT_THROW("--stage is required");
  if (!args.count("output")) HT_THROW("--output is required");
  const std::string stage = args["stage"].as<std::string>();
  const fs::path output = args["output"].as<std::string>();
  const bool quiet = args.count("quiet") > 0;
  const int threads = args["threads"].as<int>();
  const uint64_t seed = args["seed"].as<uint64_t>();
  auto progress = [&](const std::string& label) {
    return quiet ? ProgressFn() : MakeConsoleProgress(label);
  };
  auto opt_int = [&](const char* name, int* target) {
    if (args.count(name)) *target = args[name].as<int>();
  };

  if (stage == "bundle") {
    if (!args.count("parts")) HT_THROW("bundle: no part files given");
    std::vector<ReinitModel> parts;
    std::vector<std::string> names;
    for (const auto& p : args["parts"].as<std::vector<std::string>>()) {
      parts.push_back(ReinitModel::Load(p));
      names.push_back(p);
    }
    const ReinitModel model = ReinitModel::Merge(parts, names);
    if (!model.Complete()) {
      HT_THROW("bundle: the parts lack ", model.Missing());
    }
    model.Save(output);
    std::cout << output.string() << ": bundled " << parts.size()
              << " parts; model " << FormatBytes(double(model.MemoryBytes()))
              << ", file " << FormatBytes(double(fs::file_size(output)))
              << std::endl;
    return;
  }
  if (stage != "segmenter" && stage != "layer1" && stage != "layer2") {
    HT_THROW("--stage must be segmenter, layer1, layer2 or bundle, got '",
             stage, "'");
  }
  if (!args.count("data")) HT_THROW("--data is required for --stage ", stage);
  const fs::path data_path = args["data"].as<std::string>();
  const TrainingSetInfo info = TrainingSetReader(data_path).info();
  const long count =
      args.count("count") ? args["count"].as<long>() : info.count;
  if (count < 1 || count > info.count) {
    HT_THROW("--count must be in [1, ", info.count, "]");
  }
  ReinitModel model =
      EmptyModel(info, data_path, args["protoposes"].as<std::string>());
  json config = json::object();
  const auto start = std::chrono::steady_clock::now();

  if (stage == "segmenter") {
    if (!info.full_frames) {
      HT_THROW(data_path.string(),
               ": has no full frames (generate it with --full-frames)");
    }
    seg.forest.num_trees = 3;
    seg.forest.max_depth = 16;
    opt_int("trees", &seg.forest.num_trees);
    opt_int("depth", &seg.forest.max_depth);
    opt_int("candidates", &seg.forest.candidate_features);
    opt_int("min-split", &seg.forest.min_samples_split);
    opt_int("pixels", &seg.pixels_per_frame);
    if (args.count("radius")) seg.feature_radius = args["radius"].as<float>();
    seg.forest.seed = seed;
    seg.seed = seed;
    seg.forest.num_threads = threads;
    TrainingSetReader reader(data_path);
    std::vector<DepthImage> frames;
    std::vector<LabelImage> labels;
    const ProgressFn read = progress("read frames");
    for (long b = 0; b < count; b += 256) {
      for (auto& s : reader.Read(b, std::min(256L, count - b))) {
        frames.push_back(std::move(s.frame_depth));
        labels.push_back(std::move(s.frame_labels));
      }
      if (read) read(std::min(count, b + 256), count);
    }
    const CameraIntrinsics& camera = info.camera;
    model.segmenter =
        TrainSegmenter(frames, labels, camera, info.background_depth, seg,
                       progress("segmenter"));
    model.segmenter_options = seg;
    config["segmenter"] = {{"training_set", TrainingSetJson(info, data_path)},
                           {"trees", seg.forest.num_trees},
                           {"depth", seg.forest.max_depth},
                           {"pixels_per_frame", seg.pixels_per_frame},
                           {"feature_radius", seg.feature_radius},
                           {"seed", seed}};
    config["timings"]["segmenter"] = Seconds(start);
  } else {
    const RotationFrame frame =
        ParseRotationFrame(args["rotation-frame"].as<std::string>());
    model.rotation_frame = frame;
    ReinitData data =
        ReinitData::Read(data_path, frame, 0, count, progress("read RoIs"));
    const int turns = args["turns"].as<int>();
    data.AddTurnedCopies(turns, model.bins());
    if (stage == "layer1") {
      l1.kind = ParseLayer1Kind(args["model"].as<std::string>());
      l1.ferns.num_ferns = args["ferns"].as<int>();
      l1.ferns.bits = args["bits"].as<int>();
      l1.ferns.epochs = args["epochs"].as<int>();
      l1.ferns.patch_radius = args["patch"].as<int>();
      l1.ferns.max_threshold = args["max-threshold"].as<double>();
      l1.ferns.training = args["fern-training"].as<std::string>();
      l1.ferns.seed = seed;
      l1.pixels.train_pixels = 20;  // x 100k images: 2M training pixels
      l1.pixels.test_pixels = 256;
      opt_int("trees", &l1.forest.num_trees);
      opt_int("dags", &l1.jungle.num_dags);
      opt_int("width", &l1.jungle.max_width);
      if (args.count("depth")) {
        l1.forest.max_depth = l1.jungle.max_depth = args["depth"].as<int>();
      }
      if (args.count("candidates")) {
        l1.forest.candidate_features = l1.jungle.candidate_features =
            args["candidates"].as<int>();
      }
      if (args.count("min-split")) {
        l1.forest.min_samples_split = l1.jungle.min_samples_split =
            args["min-split"].as<int>();
      }
      opt_int("pixels", &l1.pixels.train_pixels);
      opt_int("test-pixels", &l1.pixels.test_pixels);
      if (args.count("radius")) {
        l1.pixels.feature_radius = args["radius"].as<float>();
      }
      l1.forest.seed = l1.jungle.seed = l1.seed = seed;
      l1.num_threads = threads;
      const std::string problem = l1.Validate();
      if (!problem.empty()) HT_THROW(problem);
      model.layer1 =
          TrainLayer1(data, model.bins().size(), l1, progress("layer 1"));
      model.layer1->Compact();
      json o = {{"model", Layer1KindName(l1.kind)}, {"seed", seed}};
      if (l1.kind == Layer1Kind::kFerns) {
        o["ferns"] = l1.ferns.num_ferns;
        o["bits"] = l1.ferns.bits;
        o["epochs"] = l1.ferns.epochs;
        o["patch_radius"] = l1.ferns.patch_radius;
        o["max_threshold"] = l1.ferns.max_threshold;
        o["training"] = l1.ferns.training;
      } else {
        const bool forest = l1.kind == Layer1Kind::kForest;
        o["count"] = forest ? l1.forest.num_trees : l1.jungle.num_dags;
        o["depth"] = forest ? l1.forest.max_depth : l1.jungle.max_depth;
        if (!forest) o["width"] = l1.jungle.max_width;
        o["candidates"] = forest ? l1.forest.candidate_features
                                 : l1.jungle.candidate_features;
        o["train_pixels"] = l1.pixels.train_pixels;
        o["test_pixels"] = l1.pixels.test_pixels;
        o["feature_radius"] = l1.pixels.feature_radius;
      }
      o["rotation_frame"] = RotationFrameName(frame);
      o["turns"] = turns;
      config["layer1"] = {{"training_set", TrainingSetJson(info, data_path)},
                          {"options", o}};
      config["timings"]["layer1"] = Seconds(start);
    } else {
      opt_int("dags", &l2.jungle.num_dags);
      opt_int("width", &l2.jungle.max_width);
      opt_int("depth", &l2.jungle.max_depth);
      opt_int("candidates", &l2.jungle.candidate_features);
      opt_int("min-split", &l2.jungle.min_samples_split);
      opt_int("pixels", &l2.pixels.train_pixels);
      opt_int("test-pixels", &l2.pixels.test_pixels);
      if (args.count("radius")) {
        l2.pixels.feature_radius = args["radius"].as<float>();
      }
      l2.seed = l2.jungle.seed = seed;
      l2.num_threads = threads;
      const std::string problem = l2.Validate();
      if (!problem.empty()) HT_THROW(problem);
      const int num_bins = model.bins().size();
      const auto [first, last] =
          args.count("bins")
              ? ParseBins(args["bins"].as<std::string>(), num_bins)
              : std::pair<int, int>{0, num_bins - 1};
      TrainLayer2(data, first, last, l2, &model, progress("layer 2 bins"));
      config["layer2"] = {{"training_set", TrainingSetJson(info, data_path)},
                          {"options",
                           {{"dags", l2.jungle.num_dags},
                            {"width", l2.jungle.max_width},
                            {"depth", l2.jungle.max_depth},
                            {"candidates", l2.jungle.candidate_features},
                            {"train_pixels", l2.pixels.train_pixels},
                            {"test_pixels", l2.pixels.test_pixels},
                            {"feature_radius", l2.pixels.feature_radius},
                            {"seed", seed}}}};
      config["timings"][StrCat("layer2_bins_", first, "-", last)] =
          Seconds(start);
    }
  }
  for (const auto& [key, value] : config["timings"].items()) {
    config["peak_memory"][key] = PeakResidentBytes();
  }
  model.set_config_json(config.dump());
  model.Save(output);
  Report(model, output, Seconds(start));
}

}  // namespace

int main(int argc, char** argv) {
  return RunTool("handtrack-train", [&] { Train(argc, argv); });
}
