// handtrack-mesh: builds procedural skinned hand meshes (with forearm) from
// hand-shape YAML files and writes them as glTF 2.0 binaries.
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "common/app_main.h"
#include "handtrack/hand/mesh_io.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/data_path.h"
#include "handtrack/mesh/mesh_builder.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"

namespace fs = std::filesystem;
using namespace handtrack;

namespace {

// Paths inside the data directory are recorded relative to it, so shipped
// outputs do not name the machine they were built on.
fs::path RelativeToDataDir(const fs::path& path) {
  const fs::path rel =
      fs::absolute(path).lexically_relative(fs::absolute(DataDir()));
  return !rel.empty() && *rel.begin() != ".." ? rel : path;
}

void BuildOne(const fs::path& shape_path, const fs::path& output,
              const MeshBuildOptions& options) {
  const HandShape shape = LoadHandShape(shape_path);
  MeshBuildSummary summary;
  const HandModel model = BuildHandModel(shape, options, &summary);
  ExportGlb(model, output);
  nlohmann::json config = {
      {"tool", "handtrack-mesh"},
      {"shape_file", RelativeToDataDir(shape_path).string()},
      {"shape", shape.name},
      {"voxel_size", options.voxel_size},
      {"adaptivity", options.adaptivity},
      {"target_triangles", options.target_triangles},
      {"band_voxels", options.band_voxels},
      {"weight_falloff", options.weight_falloff},
      {"vertices", summary.num_vertices},
      {"triangles", summary.num_triangles}};
  fs::path config_path = output;
  config_path.replace_extension(".mesh.json");
  WriteTextFile(config_path, config.dump(2) + "\n");
  std::cout << output.string() << ": " << summary.BriefReport() << std::endl;
}

}  // namespace

int main(int argc, char** argv) {
  return RunTool("handtrack-mesh", [&] {
    cxxopts::Options cli("handtrack-mesh",
                         "Build a skinned hand mesh with forearm from a hand "
                         "shape (configs/hands/*.yaml) and write it as GLB.");
    MeshBuildOptions options;
    // clang-format off
    cli.add_options()
        ("s,shape", "Hand shape: a name in configs/hands/ or a YAML path",
         cxxopts::value<std::string>()->default_value("adult_medium"))
        ("o,output", "Output .glb (default models/hands/<shape>.glb)",
         cxxopts::value<std::string>())
        ("all", "Build every shape in configs/hands/ into --output-dir")
        ("output-dir", "Directory for --all",
         cxxopts::value<std::string>()->default_value("models/hands"))
        ("suffix", "Appended to output names with --all (e.g. _hd)",
         cxxopts::value<std::string>()->default_value(""))
        ("voxel-size", "Level-set voxel size, metres",
         cxxopts::value<double>()->default_value(std::to_string(options.voxel_size)))
        ("adaptivity", "Polygonization adaptivity in [0, 1] (0 = most detail)",
         cxxopts::value<double>()->default_value(std::to_string(options.adaptivity)))
        ("triangles", "Target triangle count after simplification (0 = full detail)",
         cxxopts::value<int>()->default_value(std::to_string(options.target_triangles)))
        ("weight-falloff", "Skin-weight blend distance, metres",
         cxxopts::value<double>()->default_value(std::to_string(options.weight_falloff)))
        ("threads", "Worker threads (0 = all cores)",
         cxxopts::value<int>()->default_value("0"));
    // clang-format on
    cxxopts::ParseResult args;
    if (!ParseOrHelp(cli, argc, argv, &args)) return;
    options.voxel_size = args["voxel-size"].as<double>();
    options.adaptivity = args["adaptivity"].as<double>();
    options.weight_falloff = args["weight-falloff"].as<double>();
    options.target_triangles = args["triangles"].as<int>();
    options.num_threads = args["threads"].as<int>();
    const std::string problem = options.Validate();
    if (!problem.empty()) HT_THROW(problem);
    if (args.count("all")) {
      const fs::path dir = DataDir() / "configs" / "hands";
      std::vector<fs::path> shapes;
      for (const auto& e : fs::directory_iterator(dir)) {
        if (e.path().extension() == ".yaml") shapes.push_back(e.path());
      }
      std::sort(shapes.begin(), shapes.end());
      const fs::path out_dir = args["output-dir"].as<std::string>();
      for (const auto& s : shapes) {
        BuildOne(s,
                 out_dir / (s.stem().string() +
                            args["suffix"].as<std::string>() + ".glb"),
                 options);
      }
      return;
    }
    const std::string shape = args["shape"].as<std::string>();
    const fs::path shape_path =
        ResolveConfig(shape, "configs/hands", "hand shape");
    const fs::path output =
        args.count("output")
            ? fs::path(args["output"].as<std::string>())
            : fs::path("models/hands") / (shape_path.stem().string() + ".glb");
    BuildOne(shape_path, output, options);
  });
}
