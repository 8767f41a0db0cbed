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
#include "handtrack/io/options_json.h"
#include "handtrack/reinit/reinit_model.h"
#include "handtrack/train/reinit_data.h"
#include "handtrack/train/train_layer1.h"
#include "handtrack/train/train_layer2.h"
#include "handtrack/train/train_segmenter.h"
#include "handtrack/util/error.h"
#include "handtrack/util/logging.h"
#include "handtrack/util/memory.h"
#include "handtrack/util/output.h"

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

// The training set's generator configuration, its file name and size, and
// how many of its samples were used (--count: the first `used`).
json TrainingSetJson(const TrainingSetInfo& info, const fs::path& path,
                     long used) {
  json j = json::parse(info.config_json, nullptr, false);
  if (j.is_discarded()) j = json::object();
  j["file"] = path.filename().string();
  j["count"] = info.count;
  j["used"] = used;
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

void AddFlags(cxxopts::Options& cli, const Layer1Options& l1) {
  // clang-format off
  cli.add_options()
      ("stage", "segmenter | layer1 | layer2 | bundle", cxxopts::value<std::string>())
      ("d,data", "Training set (.h5; segmenter: made with --full-frames)",
       cxxopts::value<std::string>())
      ("o,output", "Output model file (.h5)", cxxopts::value<std::string>())
      ("model", "Layer 1: ferns, forest, jungle or cnn",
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
      ("epochs", "Ferns / cnn: training epochs (ferns " +
       std::to_string(l1.ferns.epochs) + ", cnn " +
       std::to_string(l1.cnn.epochs) + ")", cxxopts::value<int>())
      ("fern-training", "Ferns: discriminative or naive_bayes",
       cxxopts::value<std::string>()->default_value(l1.ferns.training))
      ("cnn-channels", "Cnn: channels of the convolution blocks, "
       "comma-separated (each block halves the RoI)",
       cxxopts::value<std::string>()->default_value(l1.cnn.channels))
      ("cnn-hidden", "Cnn: width of the fully connected layer",
       cxxopts::value<int>()->default_value(std::to_string(l1.cnn.hidden)))
      ("batch", "Cnn: images per training step",
       cxxopts::value<int>()->default_value(std::to_string(l1.cnn.batch)))
      ("learning-rate", "Cnn: Adam's peak learning rate (cosine decay)",
       cxxopts::value<double>()->default_value(std::to_string(l1.cnn.learning_rate)))
      ("weight-decay", "Cnn: decoupled weight decay",
       cxxopts::value<double>()->default_value(std::to_string(l1.cnn.weight_decay)))
      ("validation-share", "Cnn: share of the training RoIs (the last ones) "
       "held back to pick the best epoch (0 = keep the last)",
       cxxopts::value<double>()->default_value(std::to_string(l1.cnn.validation_share)))
      ("depth-range", "Cnn: metres about the RoI's median depth mapped to "
       "the input's -1..1",
       cxxopts::value<double>()->default_value(std::to_string(l1.cnn.depth_range)))
      ("random-turns", "Cnn: each epoch turns every training image by a "
       "random multiple of 180 (2) or 90 (4) degrees about its viewing ray, "
       "without stored copies (1 = off)",
       cxxopts::value<int>()->default_value(std::to_string(l1.cnn.random_turns)))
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
      ("replace", "Bundle: later parts' stages replace earlier parts' (e.g. "
       "a new layer 1 into a complete model) instead of being an error")
      ("parts", "Bundle: the part files to join", cxxopts::value<std::vector<std::string>>());
  // clang-format on
  cli.parse_positional({"parts"});
  cli.positional_help("[PART.h5...]");
}

// Sets *target to the flag's value when the flag is given.
template <typename T>
void Given(const cxxopts::ParseResult& args, const char* name, T* target) {
  if (args.count(name)) *target = args[name].as<T>();
}

// The flags' pixel sampling over `p`.
void ApplyPixelFlags(const cxxopts::ParseResult& args, PixelSampling* p) {
  Given(args, "pixels", &p->train_pixels);
  Given(args, "test-pixels", &p->test_pixels);
  Given(args, "radius", &p->feature_radius);
}

// --trees, --depth, --candidates, --min-split over a forest's options.
void ApplyForestFlags(const cxxopts::ParseResult& args, ForestOptions* f) {
  Given(args, "trees", &f->num_trees);
  Given(args, "depth", &f->max_depth);
  Given(args, "candidates", &f->candidate_features);
  Given(args, "min-split", &f->min_samples_split);
}

// --dags, --width, --depth, --candidates, --min-split over a jungle's.
void ApplyJungleFlags(const cxxopts::ParseResult& args, JungleOptions* j) {
  Given(args, "dags", &j->num_dags);
  Given(args, "width", &j->max_width);
  Given(args, "depth", &j->max_depth);
  Given(args, "candidates", &j->candidate_features);
  Given(args, "min-split", &j->min_samples_split);
}

void Bundle(const cxxopts::ParseResult& args, const fs::path& output) {
  if (!args.count("parts")) HT_THROW("bundle: no part files given");
  for (const auto& p : args["parts"].as<std::vector<std::string>>()) {
    RegisterInput(p);
  }
  CheckOutputFile(output);
  std::vector<ReinitModel> parts;
  std::vector<std::string> names;
  for (const auto& p : args["parts"].as<std::vector<std::string>>()) {
    parts.push_back(ReinitModel::Load(p));
    names.push_back(p);
  }
  const ReinitModel model =
      ReinitModel::Merge(parts, names, args.count("replace") > 0);
  if (!model.Complete()) HT_THROW("bundle: the parts lack ", model.Missing());
  model.Save(output);
  std::cout << output.string() << ": bundled " << parts.size()
            << " parts; model " << FormatBytes(double(model.MemoryBytes()))
            << ", file " << FormatBytes(double(fs::file_size(output)))
            << std::endl;
}

// Everything a training stage shares: the set, its model frame and config.
struct Stage {
  fs::path data_path;
  TrainingSetInfo info;
  long count = 0;
  uint64_t seed = 1;
  int threads = 0;
  bool quiet = false;
  ReinitModel model;
  json config = json::object();
  ProgressFn Progress(const std::string& label) const {
    return quiet ? ProgressFn() : MakeConsoleProgress(label);
  }
};

void SegmenterStage(const cxxopts::ParseResult& args, Stage* s) {
  if (!s->info.full_frames) {
    HT_THROW(s->data_path.string(),
             ": has no full frames (generate it with --full-frames)");
  }
  SegmenterOptions seg;
  seg.forest.num_trees = 3;
  seg.forest.max_depth = 16;
  ApplyForestFlags(args, &seg.forest);
  Given(args, "pixels", &seg.pixels_per_frame);
  Given(args, "radius", &seg.feature_radius);
  seg.forest.seed = seg.seed = s->seed;
  seg.forest.num_threads = s->threads;
  TrainingSetReader reader(s->data_path);
  std::vector<DepthImage> frames;
  std::vector<LabelImage> labels;
  const ProgressFn read = s->Progress("read frames");
  for (long b = 0; b < s->count; b += 256) {
    for (auto& sample : reader.Read(b, std::min(256L, s->count - b))) {
      frames.push_back(std::move(sample.frame_depth));
      labels.push_back(std::move(sample.frame_labels));
    }
    if (read) read(std::min(s->count, b + 256), s->count);
  }
  s->model.segmenter =
      TrainSegmenter(frames, labels, s->info.camera, s->info.background_depth,
                     seg, s->Progress("segmenter"));
  s->model.segmenter_options = seg;
  s->config["segmenter"] = {
      {"training_set", TrainingSetJson(s->info, s->data_path, s->count)},
      {"options", ToJson(seg)}};
}

void Layer1Stage(const cxxopts::ParseResult& args, const ReinitData& data,
                 Layer1Options l1, Stage* s) {
  l1.kind = ParseLayer1Kind(args["model"].as<std::string>());
  l1.ferns.num_ferns = args["ferns"].as<int>();
  l1.ferns.bits = args["bits"].as<int>();
  Given(args, "epochs", &l1.ferns.epochs);
  Given(args, "epochs", &l1.cnn.epochs);
  l1.cnn.channels = args["cnn-channels"].as<std::string>();
  l1.cnn.hidden = args["cnn-hidden"].as<int>();
  l1.cnn.batch = args["batch"].as<int>();
  l1.cnn.learning_rate = args["learning-rate"].as<double>();
  l1.cnn.weight_decay = args["weight-decay"].as<double>();
  l1.cnn.validation_share = args["validation-share"].as<double>();
  l1.cnn.depth_range = args["depth-range"].as<double>();
  l1.cnn.random_turns = args["random-turns"].as<int>();
  l1.cnn.seed = s->seed;
  l1.ferns.patch_radius = args["patch"].as<int>();
  l1.ferns.max_threshold = args["max-threshold"].as<double>();
  l1.ferns.training = args["fern-training"].as<std::string>();
  l1.ferns.seed = s->seed;
  l1.pixels.train_pixels = 20;  // x 100k images: 2M training pixels
  l1.pixels.test_pixels = 256;
  ApplyForestFlags(args, &l1.forest);
  ApplyJungleFlags(args, &l1.jungle);
  ApplyPixelFlags(args, &l1.pixels);
  l1.forest.seed = l1.jungle.seed = l1.seed = s->seed;
  l1.num_threads = s->threads;
  const std::string problem = l1.Validate();
  if (!problem.empty()) HT_THROW(problem);
  s->model.layer1 =
      TrainLayer1(data, s->model.bins().size(), l1, s->Progress("layer 1"));
  s->model.layer1->Compact();
  s->config["layer1"] = {
      {"training_set", TrainingSetJson(s->info, s->data_path, s->count)},
      {"options", ToJson(l1)},
      {"rotation_frame", RotationFrameName(data.frame)},
      {"turns", args["turns"].as<int>()}};
}

std::string Layer2Stage(const cxxopts::ParseResult& args,
                        const ReinitData& data, Stage* s) {
  Layer2Options l2;
  ApplyJungleFlags(args, &l2.jungle);
  ApplyPixelFlags(args, &l2.pixels);
  l2.seed = l2.jungle.seed = s->seed;
  l2.num_threads = s->threads;
  const std::string problem = l2.Validate();
  if (!problem.empty()) HT_THROW(problem);
  const int num_bins = s->model.bins().size();
  const auto [first, last] =
      args.count("bins") ? ParseBins(args["bins"].as<std::string>(), num_bins)
                         : std::pair<int, int>{0, num_bins - 1};
  TrainLayer2(data, first, last, l2, &s->model, s->Progress("layer 2 bins"));
  s->config["layer2"] = {
      {"training_set", TrainingSetJson(s->info, s->data_path, s->count)},
      {"options", ToJson(l2)},
      {"rotation_frame", RotationFrameName(data.frame)},
      {"turns", args["turns"].as<int>()}};
  return StrCat("layer2_bins_", first, "-", last);
}

void Train(int argc, char** argv) {
  cxxopts::Options cli(
      "handtrack-train",
      "Train the reinitializer (docs/reinitializer.md): --stage segmenter, "
      "layer1 or layer2 trains one part from a training set into a model "
      "file; --stage bundle joins parts into the runtime's model.");
  const Layer1Options l1;
  AddFlags(cli, l1);
  cxxopts::ParseResult args;
  if (!ParseOrHelp(cli, argc, argv, &args, {"stage", "output"})) return;
  const std::string stage = args["stage"].as<std::string>();
  const fs::path output = args["output"].as<std::string>();
  if (stage == "bundle") return Bundle(args, output);
  if (stage != "segmenter" && stage != "layer1" && stage != "layer2") {
    HT_THROW("--stage must be segmenter, layer1, layer2 or bundle, got '",
             stage, "'");
  }
  if (!args.count("data")) HT_THROW("--data is required for --stage ", stage);
  // Before reading the data: a misplaced option is not worth an hour.
  const int random_turns = args["random-turns"].as<int>();
  if (random_turns != 1 && random_turns != 2 && random_turns != 4) {
    HT_THROW("--random-turns must be 1, 2 or 4, got ", random_turns);
  }
  if (random_turns != 1 &&
      (stage != "layer1" || args["model"].as<std::string>() != "cnn")) {
    HT_THROW("--random-turns is for --stage layer1 --model cnn");
  }
  Stage s;
  s.data_path = args["data"].as<std::string>();
  RegisterInput(s.data_path);
  CheckOutputFile(output);  // before hours of training, not after
  s.info = TrainingSetReader(s.data_path).info();
  if (s.info.count < 1) HT_THROW(s.data_path.string(), ": holds no samples");
  s.count = args.count("count") ? args["count"].as<long>() : s.info.count;
  if (s.count < 1 || s.count > s.info.count) {
    HT_THROW("--count must be in [1, ", s.info.count, "] (the samples in ",
             s.data_path.string(), "), got ", s.count);
  }
  s.seed = args["seed"].as<uint64_t>();
  s.threads = args["threads"].as<int>();
  s.quiet = args.count("quiet") > 0;
  s.model =
      EmptyModel(s.info, s.data_path, args["protoposes"].as<std::string>());
  const auto start = std::chrono::steady_clock::now();
  std::string timing = stage;
  if (stage == "segmenter") {
    SegmenterStage(args, &s);
  } else {
    const RotationFrame frame =
        ParseRotationFrame(args["rotation-frame"].as<std::string>());
    s.model.rotation_frame = frame;
    ReinitData data = ReinitData::Read(s.data_path, frame, 0, s.count,
                                       s.Progress("read RoIs"));
    data.AddTurnedCopies(args["turns"].as<int>(), s.model.bins());
    if (random_turns > 1) {
      data.FillQuarterTurnBins(s.model.bins());
    }
    if (stage == "layer1") {
      Layer1Stage(args, data, l1, &s);
    } else {
      timing = Layer2Stage(args, data, &s);
    }
  }
  s.config["timings"][timing] = Seconds(start);
  s.config["peak_memory"][timing] = PeakResidentBytes();
  s.model.set_config_json(s.config.dump());
  s.model.Save(output);
  Report(s.model, output, Seconds(start));
}

}  // namespace

int main(int argc, char** argv) {
  return RunTool("handtrack-train", [&] { Train(argc, argv); });
}
