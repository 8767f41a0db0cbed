// handtrack-render: renders posed hands into depth images (EXR metres,
// 16-bit PNG millimetres, false colour) and optional part-label images.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/app_main.h"
#include "handtrack/hand/kinematics.h"
#include "handtrack/hand/mesh_io.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/data_path.h"
#include "handtrack/io/depth_io.h"
#include "handtrack/io/pose_io.h"
#include "handtrack/render/depth_renderer.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"

namespace fs = std::filesystem;
using namespace handtrack;

namespace {

Box2d ParseBox(const std::string& text) {
  std::stringstream in(text);
  Box2d box;
  char c1 = 0, c2 = 0, c3 = 0;
  in >> box.x_min >> c1 >> box.y_min >> c2 >> box.x_max >> c3 >> box.y_max;
  if (!in || c1 != ',' || c2 != ',' || c3 != ',' || !box.IsValid()) {
    HT_THROW(
        "--box must be x_min,y_min,x_max,y_max in pixels with "
        "x_min < x_max and y_min < y_max, got '",
        text, "'");
  }
  return box;
}

void AddFlags(cxxopts::Options& cli, const RendererOptions& render_options) {
  // clang-format off
  cli.add_options()
      ("p,pose", "Pose file (JSON, format handtrack.pose)",
       cxxopts::value<std::string>())
      ("hand", "Hand mesh: a .glb/.fbx/.dae path or a name in models/hands/",
       cxxopts::value<std::string>()->default_value("adult_medium"))
      ("rig-map", "Rig map YAML for a rigged mesh not made by handtrack-mesh",
       cxxopts::value<std::string>())
      ("c,camera", "Camera: a name in configs/cameras/ or a YAML path",
       cxxopts::value<std::string>()->default_value("kinect_v2"))
      ("o,output-dir", "Output directory",
       cxxopts::value<std::string>()->default_value("out/render"))
      ("name", "Output file prefix",
       cxxopts::value<std::string>()->default_value("pose"))
      ("box", "Render only this region x_min,y_min,x_max,y_max (pixels)",
       cxxopts::value<std::string>())
      ("size", "Output size S of a --box render (S x S pixels)",
       cxxopts::value<int>()->default_value("64"))
      ("labels", "Also write part-label images")
      ("backend", "Renderer: cpu, egl or auto",
       cxxopts::value<std::string>()->default_value(RenderBackendName(render_options.backend)))
      ("sheet", "Also write a contact sheet PNG of all poses",
       cxxopts::value<std::string>())
      ("sheet-columns", "Contact sheet columns",
       cxxopts::value<int>()->default_value("8"))
      ("sheet-cell", "Contact sheet cell size, pixels",
       cxxopts::value<int>()->default_value("128"))
      ("noise", "Sensor noise: none, or camera (the camera file's model)",
       cxxopts::value<std::string>()->default_value("none"))
      ("seed", "Noise seed", cxxopts::value<uint64_t>()->default_value("1"))
      ("threads", "CPU renderer threads (0 = all cores)",
       cxxopts::value<int>()->default_value("0"))
      ("z-bg", "Background depth z_bg, metres",
       cxxopts::value<float>()->default_value("10"));
  // clang-format on
}

}  // namespace

int main(int argc, char** argv) {
  return RunTool("handtrack-render", [&] {
    cxxopts::Options cli("handtrack-render",
                         "Render hand poses (JSON) into depth images.");
    // Tools that make data render with the reference CPU backend by default
    // (docs/architecture.md).
    RendererOptions render_options;
    render_options.backend = RenderBackend::kCpu;
    AddFlags(cli, render_options);
    cxxopts::ParseResult args;
    if (!ParseOrHelp(cli, argc, argv, &args, {"pose"})) return;
    render_options.backend =
        ParseRenderBackend(args["backend"].as<std::string>());
    render_options.background_depth = args["z-bg"].as<float>();
    render_options.num_threads = args["threads"].as<int>();
    const std::string problem = render_options.Validate();
    if (!problem.empty()) HT_THROW(problem);

    // Read and check every input before writing anything.
    const std::vector<Eigen::VectorXd> poses =
        LoadPoses(args["pose"].as<std::string>());
    const fs::path camera_path = ResolveConfig(args["camera"].as<std::string>(),
                                               "configs/cameras", "camera");
    const CameraIntrinsics camera = LoadCamera(camera_path);
    const std::string noise_mode = args["noise"].as<std::string>();
    const SensorNoise noise = ResolveSensorNoise(camera_path, noise_mode);
    const fs::path hand_path = ResolveHandMesh(args["hand"].as<std::string>());
    const HandModel model =
        args.count("rig-map")
            ? ImportRiggedMesh(hand_path,
                               LoadRigMap(args["rig-map"].as<std::string>()))
            : LoadHandModel(hand_path);
    RenderView view = RenderView::FullImage(camera);
    if (args.count("box")) {
      view.box = ParseBox(args["box"].as<std::string>());
      view.width = view.height = args["size"].as<int>();
      if (view.width <= 0) HT_THROW("--size must be positive");
    }

    auto renderer = CreateDepthRenderer(render_options);
    renderer->SetMesh(model.mesh);
    PoseBatch batch;
    for (const auto& theta : poses) {
      batch.Append(SkinningMatrices(
          model.skeleton,
          ForwardKinematics(model.skeleton, model.layout(), theta)));
    }
    const bool labels = args.count("labels") > 0;
    const bool sheet = args.count("sheet") > 0;
    std::vector<DepthImage> depths;
    std::vector<LabelImage> label_images;
    renderer->Render(view, batch, &depths,
                     labels || sheet ? &label_images : nullptr);

    const uint64_t seed = args["seed"].as<uint64_t>();
    for (size_t i = 0; i < depths.size(); ++i) {
      ApplySensorNoise(noise, view.OutputCamera(),
                       render_options.background_depth, seed, i, &depths[i]);
    }
    const fs::path dir = args["output-dir"].as<std::string>();
    const std::string name = args["name"].as<std::string>();
    const float z_bg = render_options.background_depth;
    for (size_t i = 0; i < depths.size(); ++i) {
      char index[32];
      std::snprintf(index, sizeof(index), "_%04zu", i);
      const std::string stem = name + index;
      WriteDepthExr(dir / (stem + ".exr"), depths[i]);
      WriteDepthPng16(dir / (stem + ".png"), depths[i], z_bg);
      WriteDepthFalseColour(dir / (stem + "_colour.png"), depths[i], z_bg);
      if (labels) {
        WriteLabelPng(dir / (stem + "_labels.png"), label_images[i]);
        WriteLabelColourPng(dir / (stem + "_labels_colour.png"),
                            label_images[i]);
      }
    }
    if (sheet) {
      WriteContactSheet(args["sheet"].as<std::string>(), depths, &label_images,
                        z_bg, args["sheet-columns"].as<int>(),
                        args["sheet-cell"].as<int>());
    }
    const nlohmann::json config = {
        {"tool", "handtrack-render"},
        {"pose_file", args["pose"].as<std::string>()},
        {"hand", hand_path.string()},
        {"camera", camera.name},
        {"backend", renderer->Name()},
        {"background_depth", z_bg},
        {"box",
         {view.box.x_min, view.box.y_min, view.box.x_max, view.box.y_max}},
        {"width", view.width},
        {"height", view.height},
        {"labels", labels},
        {"noise", noise_mode},
        {"seed", seed},
        {"poses", poses.size()}};
    WriteTextFile(dir / (name + "_render.json"), config.dump(2) + "\n");
    std::cout << "rendered " << depths.size() << " pose(s) with the "
              << renderer->Name() << " backend into " << dir.string()
              << std::endl;
  });
}
