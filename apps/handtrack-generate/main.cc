// handtrack-generate: renders synthetic training sets for the reinitializer
// (HDF5, docs/formats.md), optionally as shards joined by
// `handtrack-generate merge`.
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/app_main.h"
#include "handtrack/dataset/generator.h"
#include "handtrack/hand/mesh_io.h"
#include "handtrack/hand/shape_sampler.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/data_path.h"
#include "handtrack/mesh/mesh_builder.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"
#include "handtrack/util/output.h"

namespace fs = std::filesystem;
using namespace handtrack;

namespace {

Shard ParseShard(const std::string& text) {
  Shard shard;
  char slash = 0;
  std::stringstream in(text);
  in >> shard.index >> slash >> shard.count;
  if (!in || slash != '/' || !shard.Validate().empty() || !in.eof()) {
    HT_THROW("--shard must be K/N with 0 <= K < N, got '", text, "'");
  }
  return shard;
}

void Merge(int argc, char** argv) {
  cxxopts::Options cli("handtrack-generate merge",
                       "Join the shards of one training set into one file.");
  // clang-format off
  cli.add_options()
      ("o,output", "Merged training set (.h5)", cxxopts::value<std::string>())
      ("shards", "Shard files", cxxopts::value<std::vector<std::string>>());
  // clang-format on
  cli.parse_positional({"shards"});
  cli.positional_help("SHARD.h5...");
  cxxopts::ParseResult args;
  if (!ParseOrHelp(cli, argc, argv, &args, {"output"})) return;
  if (!args.count("shards")) HT_THROW("no shard files given");
  std::vector<fs::path> shards;
  for (const auto& s : args["shards"].as<std::vector<std::string>>()) {
    shards.push_back(s);
    RegisterInput(s);
  }
  MergeTrainingSets(shards, args["output"].as<std::string>());
  std::cout << "merged " << shards.size() << " shards into "
            << args["output"].as<std::string>() << std::endl;
}

void Generate(int argc, char** argv) {
  cxxopts::Options cli(
      "handtrack-generate",
      "Render a synthetic training set (HDF5) from the pose "
      "prior. `handtrack-generate merge --help` joins shards.");
  GeneratorOptions options;
  ShapeDistribution shapes;
  // clang-format off
  cli.add_options()
      ("o,output", "Output training set (.h5)", cxxopts::value<std::string>())
      ("n,count", "Samples in the whole set",
       cxxopts::value<long>()->default_value(std::to_string(options.count)))
      ("seed", "Seed: sample i depends only on (seed, i)",
       cxxopts::value<uint64_t>()->default_value("1"))
      ("roi-size", "Stored RoI tiles are S x S pixels",
       cxxopts::value<int>()->default_value(std::to_string(options.roi_size)))
      ("box-expand", "Random RoI box growth per side, pixels",
       cxxopts::value<double>()->default_value(std::to_string(options.box_expand_px)))
      ("near", "Nearest wrist depth, metres",
       cxxopts::value<double>()->default_value(std::to_string(options.prior.near_depth)))
      ("far", "Farthest wrist depth, metres",
       cxxopts::value<double>()->default_value(std::to_string(options.prior.far_depth)))
      ("shard", "Generate only shard K of N (K/N)", cxxopts::value<std::string>())
      ("batch", "Samples per renderer call",
       cxxopts::value<int>()->default_value(std::to_string(options.batch_size)))
      ("backend", "Renderer: cpu, egl or auto",
       cxxopts::value<std::string>()->default_value("cpu"))
      ("threads", "Worker threads (0 = all cores)",
       cxxopts::value<int>()->default_value("0"))
      ("shapes", "Random hand shapes (0 = only --hand): N hands drawn around "
       "adult_medium (docs/hand_model.md, 'Random shapes'), each sample "
       "rendered with one of them at random",
       cxxopts::value<int>()->default_value("0"))
      ("shape-seed", "Seed of the first random shape (the i-th uses seed + i)",
       cxxopts::value<uint64_t>()->default_value("1"))
      ("base-share", "With --shapes: share of samples rendered with --hand itself",
       cxxopts::value<double>()->default_value("0"))
      ("scale-min", "Smallest overall scale of a random shape",
       cxxopts::value<double>()->default_value(std::to_string(shapes.scale_min)))
      ("scale-max", "Largest overall scale of a random shape",
       cxxopts::value<double>()->default_value(std::to_string(shapes.scale_max)))
      ("full-frames", "Also store full noisy frames and labels (segmenter data)")
      ("resume", "Continue an interrupted run (<output>.partial) of the same configuration")
      ("quiet", "No progress output");
  // clang-format on
  AddSceneFlags(cli);
  cxxopts::ParseResult args;
  if (!ParseOrHelp(cli, argc, argv, &args, {"output"})) return;
  options.count = args["count"].as<long>();
  options.seed = args["seed"].as<uint64_t>();
  options.roi_size = args["roi-size"].as<int>();
  options.box_expand_px = args["box-expand"].as<double>();
  options.prior.near_depth = args["near"].as<double>();
  options.prior.far_depth = args["far"].as<double>();
  options.batch_size = args["batch"].as<int>();
  options.full_frames = args.count("full-frames") > 0;
  const int num_shapes = args["shapes"].as<int>();
  if (num_shapes < 0 || num_shapes > 10000) {
    HT_THROW("--shapes must be in [0, 10000], got ", num_shapes);
  }
  const uint64_t shape_seed = args["shape-seed"].as<uint64_t>();
  options.base_share = args["base-share"].as<double>();
  shapes.scale_min = args["scale-min"].as<double>();
  shapes.scale_max = args["scale-max"].as<double>();
  if (const std::string bad = shapes.Validate(); !bad.empty()) HT_THROW(bad);
  const Shard shard = args.count("shard")
                          ? ParseShard(args["shard"].as<std::string>())
                          : Shard();

  // Both outputs are checked before hours of rendering.
  const fs::path output = args["output"].as<std::string>();
  fs::path config_path = output;
  config_path.replace_extension(".json");
  if (config_path == output) HT_THROW("--output must not end in .json");
  CheckOutputFile(output);
  CheckOutputFile(config_path);
  GeneratorInputs in;
  const fs::path camera_path = ResolveConfig(args["camera"].as<std::string>(),
                                             "configs/cameras", "camera");
  RegisterInput(camera_path);
  in.camera = LoadCamera(camera_path);
  const std::string noise = args["noise"].as<std::string>();
  in.noise = ResolveSensorNoise(camera_path, noise);
  in.limits = DefaultJointLimits();
  in.proto_poses = DefaultProtoPoses();
  const std::string hand = args["hand"].as<std::string>();
  const fs::path hand_path = ResolveHandMesh(hand);
  RegisterInput(hand_path);
  in.model = LoadHandModel(hand_path);
  in.render.backend = ParseRenderBackend(args["backend"].as<std::string>());
  in.render.num_threads = args["threads"].as<int>();
  const std::string problem = options.Validate(int(in.proto_poses.size()));
  if (!problem.empty()) HT_THROW(problem);
  // The random hands: the i-th is SampleHandShape(adult_medium, seed + i),
  // meshed like the shipped hands (about 0.5 s each on 2 cores).
  MeshBuildOptions mesh_options;
  mesh_options.num_threads = in.render.num_threads;
  const ProgressFn hand_progress =
      args.count("quiet") ? ProgressFn() : MakeConsoleProgress("build hands");
  for (int i = 0; i < num_shapes; ++i) {
    const uint64_t seed = shape_seed + uint64_t(i);
    HandModel model = BuildHandModel(
        SampleHandShape(DefaultHandShape(), shapes, seed), mesh_options);
    model.name = "random_" + std::to_string(seed);
    model.limits = in.limits;
    in.hands.push_back(std::move(model));
    if (hand_progress) hand_progress(i + 1, num_shapes);
  }

  nlohmann::json config = {{"tool", "handtrack-generate"},
                           {"count", options.count},
                           {"seed", options.seed},
                           {"roi_size", options.roi_size},
                           {"box_expand_px", options.box_expand_px},
                           {"min_hand_pixels", options.min_hand_pixels},
                           {"near_depth", options.prior.near_depth},
                           {"far_depth", options.prior.far_depth},
                           {"image_margin", options.prior.image_margin},
                           {"camera", in.camera.name},
                           {"noise", noise},
                           {"hand", hand_path.filename().string()},
                           {"background_depth", in.render.background_depth},
                           {"full_frames", options.full_frames}};
  if (num_shapes > 0) {
    config["shapes"] = {{"count", num_shapes},
                        {"first_seed", shape_seed},
                        {"base_share", options.base_share},
                        {"base", "adult_medium"},
                        {"scale_min", shapes.scale_min},
                        {"scale_max", shapes.scale_max}};
  }
  const ProgressFn progress =
      args.count("quiet") ? ProgressFn() : MakeConsoleProgress("generate");
  const GeneratorSummary summary =
      GenerateTrainingSet(in, options, config.dump(), output, progress, shard,
                          args.count("resume") > 0);
  nlohmann::json with_shard = config;
  with_shard["shard"] = {shard.index, shard.count};
  WriteTextFile(config_path, with_shard.dump(2) + "\n");
  std::cout << output.string() << ": " << summary.BriefReport() << std::endl;
}

}  // namespace

int main(int argc, char** argv) {
  return RunTool("handtrack-generate", [&] {
    if (argc > 1 && std::string(argv[1]) == "merge") {
      Merge(argc - 1, argv + 1);
    } else {
      Generate(argc, argv);
    }
  });
}
