// handtrack-make-benchmark: builds evaluation benchmarks from rendered data.
// `synthetic` and `fingerpaint`: the paper's two benchmarks, rebuilt from
// rendered data (docs/benchmarks.md). `foreign`: FINGERPAINT-style sequences
// of hands the tracker is not given (random shapes and sphere-mesh hands),
// each with its true model beside it (issue 15).
#include <filesystem>
#include <iostream>
#include <sstream>

#include "common/app_main.h"
#include "handtrack/dataset/fingerpaint_benchmark.h"
#include "handtrack/dataset/synthetic_benchmark.h"
#include "handtrack/hand/mesh_io.h"
#include "handtrack/hand/shape_sampler.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/data_path.h"
#include "handtrack/mesh/mesh_builder.h"
#include "handtrack/mesh/sphere_mesh_hand.h"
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
    subjects.push_back({name, LoadHandModel(path), nullptr});
  }
  if (subjects.empty()) HT_THROW("--subjects names no hand");
  const ProgressFn progress =
      args.count("quiet") ? ProgressFn() : MakeConsoleProgress("fingerpaint");
  BuildFingerpaintBenchmark(in, subjects, o, out, progress, overwrite);
  std::cout << "wrote " << subjects.size() << " subjects x 3 sequences x "
            << o.frames << " frames to " << out.string() << std::endl;
}

// Hand lengths (metres) of a comma-separated list; empty for "".
std::vector<double> ParseLengths(const std::string& list, const char* flag) {
  std::vector<double> out;
  std::stringstream in(list);
  std::string item;
  while (std::getline(in, item, ',')) {
    size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size()) {
      HT_THROW("--", flag, ": '", item, "' is not a number");
    }
    out.push_back(v);
  }
  return out;
}

void Foreign(int argc, char** argv) {
  cxxopts::Options cli(
      "handtrack-make-benchmark foreign",
      "Build the foreign-hand benchmark: FINGERPAINT-style global, poses and "
      "combined sequences of hands the tracker is not given -- random shapes "
      "drawn around adult_medium (docs/hand_model.md, 'Random shapes') and "
      "sphere-mesh hands with their own skeleton ('A hand built another "
      "way'). Each subject folder holds its true model (hand.glb) and shape "
      "(shape.yaml) beside the sequences.");
  FingerpaintOptions o;
  o.seed = 1505;
  ShapeDistribution d;
  // clang-format off
  cli.add_options()
      ("o,output", "Output directory", cxxopts::value<std::string>())
      ("frames", "Frames per sequence", cxxopts::value<int>()->default_value(std::to_string(o.frames)))
      ("shapes", "Random shapes", cxxopts::value<int>()->default_value("5"))
      ("shape-seed", "Seed of the first random shape (the i-th uses seed + i)",
       cxxopts::value<uint64_t>()->default_value("15001"))
      ("scale-min", "Smallest overall scale of a random shape",
       cxxopts::value<double>()->default_value(std::to_string(d.scale_min)))
      ("scale-max", "Largest overall scale of a random shape",
       cxxopts::value<double>()->default_value(std::to_string(d.scale_max)))
      ("sphere-mesh", "Hand lengths (m) of the sphere-mesh hands, comma-separated; "
       "their breadth is 0.45 x the length (\"\" for none)",
       cxxopts::value<std::string>()->default_value("0.19,0.155"))
      ("seed", "Seed of the sequences", cxxopts::value<uint64_t>()->default_value(std::to_string(o.seed)))
      ("distance", "Mean hand distance, metres",
       cxxopts::value<double>()->default_value(std::to_string(o.distance)))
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
  o.distance = args["distance"].as<double>();
  std::string problem = o.Validate();
  if (!problem.empty()) HT_THROW(problem);
  d.scale_min = args["scale-min"].as<double>();
  d.scale_max = args["scale-max"].as<double>();
  problem = d.Validate();
  if (!problem.empty()) HT_THROW(problem);
  const int shapes = args["shapes"].as<int>();
  if (shapes < 0 || shapes > 1000) {
    HT_THROW("--shapes must be in [0, 1000], got ", shapes);
  }
  const std::vector<double> lengths =
      ParseLengths(args["sphere-mesh"].as<std::string>(), "sphere-mesh");
  if (shapes + lengths.size() == 0)
    HT_THROW("no hands: --shapes 0 and no --sphere-mesh");
  GeneratorInputs in;
  LoadCommonInputs(args, &in);
  const bool quiet = args.count("quiet") > 0;

  std::vector<FingerpaintSubject> subjects;
  MeshBuildOptions mesh_options;
  mesh_options.num_threads = in.render.num_threads;
  const uint64_t shape_seed = args["shape-seed"].as<uint64_t>();
  for (int i = 0; i < shapes; ++i) {
    const uint64_t seed = shape_seed + uint64_t(i);
    const HandShape shape = SampleHandShape(DefaultHandShape(), d, seed);
    FingerpaintSubject subject;
    subject.name = "random_" + std::to_string(seed);
    if (!quiet) {
      std::cerr << "building " << subject.name << " (scale " << shape.scale
                << ")" << std::endl;
    }
    subject.model = BuildHandModel(shape, mesh_options);
    subject.model.name = subject.name;
    subject.model.limits = in.limits;
    const HandModel model = subject.model;
    subject.write_files = [shape, model](const fs::path& dir) {
      ExportGlb(model, dir / "hand.glb");
      SaveHandShape(shape, dir / "shape.yaml",
                    "True shape of a foreign-hand benchmark subject "
                    "(SampleHandShape around adult_medium).");
    };
    subjects.push_back(std::move(subject));
  }
  for (double length : lengths) {
    SphereMeshHandParams p;
    p.hand_length = length;
    p.hand_breadth = 0.45 * length;
    p.name = "sphere_" + std::to_string(int(std::lround(length * 1000)));
    problem = p.Validate();
    if (!problem.empty()) HT_THROW("--sphere-mesh ", length, ": ", problem);
    FingerpaintSubject subject;
    subject.name = p.name;
    subject.model = BuildSphereMeshHand(p);
    subject.model.limits = in.limits;
    const HandModel model = subject.model;
    subject.write_files = [p, model](const fs::path& dir) {
      ExportGlb(model, dir / "hand.glb");
      std::ostringstream yaml;
      yaml.precision(17);
      yaml << "# True shape of a foreign-hand benchmark subject: a "
              "sphere-mesh hand\n# (BuildSphereMeshHand, "
              "docs/hand_model.md).\nformat: handtrack.sphere_mesh_hand\n"
              "version: 1\nname: "
           << p.name << "\nhand_length: " << p.hand_length
           << "\nhand_breadth: " << p.hand_breadth
           << "\nradius_scale: " << p.radius_scale
           << "\nsphere_points: " << p.sphere_points << "\n";
      WriteTextFile(dir / "shape.yaml", yaml.str());
    };
    subjects.push_back(std::move(subject));
  }
  const ProgressFn progress =
      quiet ? ProgressFn() : MakeConsoleProgress("foreign");
  BuildFingerpaintBenchmark(in, subjects, o, out, progress, overwrite);
  std::cout << "wrote " << subjects.size() << " foreign hands x 3 sequences x "
            << o.frames << " frames to " << out.string() << std::endl;
}

}  // namespace

int main(int argc, char** argv) {
  return RunTool("handtrack-make-benchmark", [&] {
    const std::string kind = argc > 1 ? argv[1] : "";
    if (kind == "synthetic") return Synthetic(argc - 1, argv + 1);
    if (kind == "fingerpaint") return Fingerpaint(argc - 1, argv + 1);
    if (kind == "foreign") return Foreign(argc - 1, argv + 1);
    if (kind == "-h" || kind == "--help" || kind.empty()) {
      std::cout
          << "usage: handtrack-make-benchmark synthetic|fingerpaint|foreign "
             "[options]\n"
             "  synthetic    the SYNTHETIC benchmark (--help for options)\n"
             "  fingerpaint  the FINGERPAINT benchmark (--help for options)\n"
             "  foreign      sequences of hands the tracker is not given\n";
      if (kind.empty())
        HT_THROW("no benchmark kind given (synthetic, fingerpaint, foreign)");
      return;
    }
    HT_THROW("unknown benchmark '", kind,
             "' (available: synthetic, fingerpaint, foreign)");
  });
}
