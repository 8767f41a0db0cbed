// handtrack-make-benchmark: builds evaluation benchmarks from rendered data.
// `synthetic` and `fingerpaint`: the paper's two benchmarks, rebuilt from
// rendered data (docs/benchmarks.md).
#include <filesystem>
#include <iostream>
#include <sstream>

#include "common/app_main.h"
#include "handtrack/dataset/fingerpaint_benchmark.h"
#include "handtrack/dataset/synthetic_benchmark.h"
#include "handtrack/hand/mesh_io.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/data_path.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"
#include "handtrack/util/output.h"

namespace fs = std::filesystem;
using namespace handtrack;

namespace {

void LoadCommonInputs(const cxxopts::ParseResult& args, GeneratorInputs* in);

void Synthetic(int argc, char** argv) {
  cxxopts::Options cli("handtrack-make-benchmark synthetic",
                       "Build the SYNTHETIC benchmark: independent randomized "
                       "frames with ground truth and starting poses.");
  SyntheticBenchmarkOptions o;
  // clang-format off
  cli.add_options()
      ("o,output", "Output directory", cxxopts::value<std::string>())
      ("n,count", "Frames", cxxopts::value<long>()->default_value(std::to_string(o.count)))
      ("split", "validation or test (separate seeds)",
       cxxopts::value<std::string>()->default_value(o.split))
      ("seed", "Seed (0 = the split's own)", cxxopts::value<uint64_t>()->default_value("0"))
      ("near", "Nearest wrist depth, metres",
       cxxopts::value<double>()->default_value(std::to_string(o.prior.near_depth)))
      ("far", "Farthest wrist depth, metres",
       cxxopts::value<double>()->default_value(std::to_string(o.prior.far_depth)))
      ("threads", "Worker threads (0 = all cores)", cxxopts::value<int>()->default_value("0"))
      ("overwrite", "Replace an existing output folder this tool wrote")
      ("quiet", "No progress output");
  // clang-format on
  AddSceneFlags(cli);
  cxxopts::ParseResult args;
  if (!ParseOrHelp(cli, argc, argv, &args, {"output"})) return;
  const fs::path out = args["output"].as<std::string>();
  const bool overwrite = args.count("overwrite") > 0;
  CheckOutputDirectory(out, overwrite);
  o.count = args["count"].as<long>();
  o.split = args["split"].as<std::string>();
  o.seed = args["seed"].as<uint64_t>();
  o.prior.near_depth = args["near"].as<double>();
  o.prior.far_depth = args["far"].as<double>();
  GeneratorInputs in;
  LoadCommonInputs(args, &in);
  const std::string hand = args["hand"].as<std::string>();
  const fs::path hand_path = ResolveHandMesh(hand);
  in.model = LoadHandModel(hand_path);
  const std::string problem = o.Validate(int(in.proto_poses.size()));
  if (!problem.empty()) HT_THROW(problem);
  const ProgressFn progress =
      args.count("quiet") ? ProgressFn() : MakeConsoleProgress("synthetic");
  BuildSyntheticBenchmark(in, o, out, progress, overwrite);
  std::cout << "wrote " << o.count << " frames (" << o.split << " split, seed "
            << o.EffectiveSeed() << ") to " << out.string() << std::endl;
}

// Camera, noise, limits and proto-poses shared by both benchmarks.
void LoadCommonInputs(const cxxopts::ParseResult& args, GeneratorInputs* in) {
  const fs::path camera_path = ResolveConfig(args["camera"].as<std::string>(),
                                             "configs/cameras", "camera");
  in->camera = LoadCamera(camera_path);
  const std::string noise = args["noise"].as<std::string>();
  in->noise = ResolveSensorNoise(camera_path, noise);
  in->limits = DefaultJointLimits();
  in->proto_poses = DefaultProtoPoses();
  in->render.backend = RenderBackend::kCpu;
  in->render.num_threads = args["threads"].as<int>();
}

void Fingerpaint(int argc, char** argv) {
  cxxopts::Options cli(
      "handtrack-make-benchmark fingerpaint",
      "Build the FINGERPAINT benchmark from rendered sequences "
      "of the shipped hand shapes.");
  FingerpaintOptions o;
  // clang-format off
  cli.add_options()
      ("o,output", "Output directory", cxxopts::value<std::string>())
      ("frames", "Frames per sequence", cxxopts::value<int>()->default_value(std::to_string(o.frames)))
      ("subjects", "Hand shapes (models/hands/<name>.glb), comma-separated",
       cxxopts::value<std::string>()->default_value("adult_large,adult_medium,adult_small,slender,child"))
      ("seed", "Seed", cxxopts::value<uint64_t>()->default_value(std::to_string(o.seed)))
      ("threads", "Worker threads (0 = all cores)", cxxopts::value<int>()->default_value("0"))
      ("overwrite", "Replace an existing output folder this tool wrote")
      ("quiet", "No progress output");
  // clang-format on
  AddSceneFlags(cli, false);
  cxxopts::ParseResult args;
  if (!ParseOrHelp(cli, argc, argv, &args, {"output"})) return;
  const fs::path out = args["output"].as<std::string>();
  const bool overwrite = args.count("overwrite") > 0;
  CheckOutputDirectory(out, overwrite);
  o.frames = args["frames"].as<int>();
  o.seed = args["seed"].as<uint64_t>();
  const std::string problem = o.Validate();
  if (!problem.empty()) HT_THROW(problem);
  GeneratorInputs in;
  LoadCommonInputs(args, &in);
  std::vector<FingerpaintSubject> subjects;
  std::stringstream list(args["subjects"].as<std::string>());
  std::string name;
  while (std::getline(list, name, ',')) {
    const fs::path path = DataDir() / "models" / "hands" / (name + ".glb");
    CheckFileExists(path, "hand mesh of subject '" + name + "'");
    subjects.push_back({name, LoadHandModel(path)});
  }
  if (subjects.empty()) HT_THROW("--subjects names no hand");
  const ProgressFn progress =
      args.count("quiet") ? ProgressFn() : MakeConsoleProgress("fingerpaint");
  BuildFingerpaintBenchmark(in, subjects, o, out, progress, overwrite);
  std::cout << "wrote " << subjects.size() << " subjects x 3 sequences x "
            << o.frames << " frames to " << out.string() << std::endl;
}

}  // namespace

int main(int argc, char** argv) {
  return RunTool("handtrack-make-benchmark", [&] {
    const std::string kind = argc > 1 ? argv[1] : "";
    if (kind == "synthetic") return Synthetic(argc - 1, argv + 1);
    if (kind == "fingerpaint") return Fingerpaint(argc - 1, argv + 1);
    if (kind == "-h" || kind == "--help" || kind.empty()) {
      std::cout
          << "usage: handtrack-make-benchmark synthetic|fingerpaint [options]\n"
             "  synthetic    the SYNTHETIC benchmark (--help for options)\n"
             "  fingerpaint  the FINGERPAINT benchmark (--help for options)\n";
      if (kind.empty())
        HT_THROW("no benchmark kind given (synthetic, fingerpaint)");
      return;
    }
    HT_THROW("unknown benchmark '", kind,
             "' (available: synthetic, fingerpaint)");
  });
}
