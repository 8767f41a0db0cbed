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
#include "handtrack/util/logging.h"
#include "handtrack/util/output.h"

namespace fs = std::filesystem;
using namespace handtrack;

namespace {

constexpr size_t kChunk = 32;  // poses rendered and written at a time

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
       cxxopts::value<float>()->default_value("10"))
      ("quiet", "No progress output");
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

    const int columns = args["sheet-columns"].as<int>();
    const int cell = args["sheet-cell"].as<int>();
    if (columns < 1) HT_THROW("--sheet-columns must be >= 1, got ", columns);
    if (cell < 8 || cell > 4096) {
      HT_THROW("--sheet-cell must be in [8, 4096] pixels, got ", cell);
    }

    // Read and check every input, and every output, before writing.
    const fs::path pose_path = args["pose"].as<std::string>();
    RegisterInput(pose_path);
    const std::vector<Eigen::VectorXd> poses = LoadPoses(pose_path);
    if (poses.empty()) HT_THROW(pose_path.string(), ": holds no pose");
    const fs::path camera_path = ResolveConfig(args["camera"].as<std::string>(),
                                               "configs/cameras", "camera");
    RegisterInput(camera_path);
    const CameraIntrinsics camera = LoadCamera(camera_path);
    const std::string noise_mode = args["noise"].as<std::string>();
    const SensorNoise noise = ResolveSensorNoise(camera_path, noise_mode);
    const fs::path hand_path = ResolveHandMesh(args["hand"].as<std::string>());
    RegisterInput(hand_path);
    if (args.count("rig-map")) RegisterInput(args["rig-map"].as<std::string>());
    const HandModel model =
        args.count("rig-map")
            ? ImportRiggedMesh(hand_path,
                               LoadRigMap(args["rig-map"].as<std::string>()))
            : LoadHandModel(hand_path);
    RenderView view = RenderView::FullImage(camera);
    if (args.count("box")) {
      view.box = ParseBox(args["box"].as<std::string>());
      view.width = view.height = args["size"].as<int>();
      if (view.width < 1 || view.width > 4096) {
        HT_THROW("--size must be in [1, 4096] pixels, got ", view.width);
      }
    }
    const bool labels = args.count("labels") > 0;
    const fs::path dir = args["output-dir"].as<std::string>();
    const std::string name = args["name"].as<std::string>();
    StagedOutputs outputs(dir);
    std::unique_ptr<OutputFile> sheet_out;
    std::unique_ptr<ContactSheet> sheet;
    if (args.count("sheet")) {
      sheet_out = std::make_unique<OutputFile>(args["sheet"].as<std::string>());
      sheet = std::make_unique<ContactSheet>(int(poses.size()), columns, cell);
    }

    // Poses are rendered and written a chunk at a time: memory does not grow
    // with their number.
    auto renderer = CreateDepthRenderer(render_options);
    renderer->SetMesh(model.mesh);
    const uint64_t seed = args["seed"].as<uint64_t>();
    const float z_bg = render_options.background_depth;
    const ProgressFn progress = poses.size() > kChunk && !args.count("quiet")
                                    ? MakeConsoleProgress("render")
                                    : ProgressFn();
    for (size_t first = 0; first < poses.size(); first += kChunk) {
      const size_t n = std::min(kChunk, poses.size() - first);
      PoseBatch batch;
      for (size_t i = first; i < first + n; ++i) {
        batch.Append(SkinningMatrices(
            model.skeleton,
            ForwardKinematics(model.skeleton, model.layout(), poses[i])));
      }
      std::vector<DepthImage> depths;
      std::vector<LabelImage> label_images;
      renderer->Render(view, batch, &depths,
                       labels || sheet ? &label_images : nullptr);
      for (size_t k = 0; k < n; ++k) {
        const size_t i = first + k;
        ApplySensorNoise(noise, view.OutputCamera(), z_bg, seed, i, &depths[k]);
        char index[32];
        std::snprintf(index, sizeof(index), "_%04zu", i);
        const std::string stem = name + index;
        WriteDepthExr(outputs.Stage(stem + ".exr"), depths[k]);
        WriteDepthPng16(outputs.Stage(stem + ".png"), depths[k], z_bg);
        WriteDepthFalseColour(outputs.Stage(stem + "_colour.png"), depths[k],
                              z_bg);
        if (labels) {
          WriteLabelPng(outputs.Stage(stem + "_labels.png"), label_images[k]);
          WriteLabelColourPng(outputs.Stage(stem + "_labels_colour.png"),
                              label_images[k]);
        }
        if (sheet) sheet->Add(int(i), depths[k], &label_images[k], z_bg);
      }
      if (progress) progress(long(first + n), long(poses.size()));
    }
    if (sheet) sheet->Write(sheet_out->temporary());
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
    WriteWholeFile(outputs.Stage(name + "_render.json"), config.dump(2) + "\n",
                   (dir / (name + "_render.json")).string());
    outputs.Commit();
    if (sheet_out) sheet_out->Commit();
    std::cout << "rendered " << poses.size() << " pose(s) with the "
              << renderer->Name() << " backend into " << dir.string()
              << std::endl;
  });
}
