// handtrack-track: tracks a hand through recorded depth frames with the
// library's Tracker and writes one pose per frame (docs/tracking.md).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>

#include "common/app_main.h"
#include "common/swarm_options.h"
#include "handtrack/hand/kinematics.h"
#include "handtrack/hand/mesh_io.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/data_path.h"
#include "handtrack/io/depth_io.h"
#include "handtrack/io/frame_source.h"
#include "handtrack/io/pose_io.h"
#include "handtrack/track/tracker.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"
#include "handtrack/util/logging.h"
#include "handtrack/util/version.h"
#include "overlay.h"
#include "track_output.h"
#include "video.h"

namespace fs = std::filesystem;
using namespace handtrack;

namespace {

constexpr char kDefaultModel[] = "models/reinit/default.h5";

// An output written under a temporary name and renamed into place only when
// the whole run succeeds.
struct Output {
  fs::path path;
  bool directory = false;
};

// Calls body(temporary paths, in `outputs` order); every output is renamed
// into place only when body returns, and every temporary is removed when it
// throws.
void WriteOutputsAtomically(
    const std::vector<Output>& outputs, size_t first,
    std::vector<fs::path>* temporaries,
    const std::function<void(const std::vector<fs::path>&)>& body) {
  if (first == outputs.size()) return body(*temporaries);
  auto next = [&](const fs::path& tmp) {
    (*temporaries)[first] = tmp;
    WriteOutputsAtomically(outputs, first + 1, temporaries, body);
  };
  if (outputs[first].directory) {
    WriteDirectoryAtomically(outputs[first].path, next);
  } else {
    WriteFileAtomically(outputs[first].path, next);
  }
}

// The model file: as given, else (a relative path) under DataDir().
fs::path ResolveModel(const std::string& name) {
  const fs::path given =
      name.empty() ? fs::path(kDefaultModel) : fs::path(name);
  if (fs::is_regular_file(given)) return given;
  if (given.is_relative() && fs::is_regular_file(DataDir() / given)) {
    return DataDir() / given;
  }
  HT_THROW("reinitializer model not found: ", given.string());
}

bool SameCamera(const CameraIntrinsics& a, const CameraIntrinsics& b) {
  auto near = [](double x, double y) { return std::abs(x - y) < 1e-6; };
  return a.width == b.width && a.height == b.height && near(a.fx, b.fx) &&
         near(a.fy, b.fy) && near(a.cx, b.cx) && near(a.cy, b.cy);
}

std::string Describe(const CameraIntrinsics& c) {
  return StrCat("'", c.name, "' ", c.width, "x", c.height, ", fx ", c.fx,
                ", fy ", c.fy, ", cx ", c.cx, ", cy ", c.cy);
}

// Frame counts and per-stage times of a run.
struct RunStats {
  long frames = 0, lost = 0, no_hand = 0;
  TrackTimings sum;
  void Add(const TrackResult& r) {
    ++frames;
    lost += r.lost;
    no_hand += !r.hand_found;
    sum.roi_ms += r.timings.roi_ms;
    sum.reinit_ms += r.timings.reinit_ms;
    sum.fit_ms += r.timings.fit_ms;
    sum.total_ms += r.timings.total_ms;
  }
};

bool HasPose(const TrackResult& r, const HandModel& hand) {
  return r.pose.size() == hand.layout().Size();
}

}  // namespace

int main(int argc, char** argv) {
  return RunTool("handtrack-track", [&] {
    cxxopts::Options cli(
        "handtrack-track",
        "Track a hand through recorded depth frames: a folder of 16-bit PNG "
        "(millimetres, 0 = invalid) or EXR (metres) frames in file-name "
        "order, a sequence folder with depth/ (handtrack-make-benchmark), "
        "an HDF5 file with frame_depth (handtrack-generate --full-frames) or "
        "one image. Writes one pose per frame as JSON lines or HDF5 "
        "(docs/tracking.md).");
    TrackerOptions options;
    // clang-format off
    cli.add_options()
        ("i,input", "Frames: a folder, a sequence folder, an .h5 file or one "
         ".png / .exr", cxxopts::value<std::string>())
        ("o,out", "Output file (.jsonl, or .h5 with --format hdf5)",
         cxxopts::value<std::string>())
        ("format", "jsonl, hdf5, or auto (hdf5 for a .h5 / .hdf5 --out)",
         cxxopts::value<std::string>()->default_value("auto"))
        ("m,model,models", std::string("Reinitializer model (.h5); a relative "
         "path is also looked up in the data directory (default: ") +
         kDefaultModel + ")", cxxopts::value<std::string>())
        ("hand", "Hand mesh: a .glb path or a name in models/hands/",
         cxxopts::value<std::string>()->default_value("adult_medium"))
        ("c,camera", "Camera: a name in configs/cameras/ or a YAML path "
         "(default kinect_v2; for HDF5 input, the file's camera)",
         cxxopts::value<std::string>())
        ("backend", "Renderer: cpu, egl or auto",
         cxxopts::value<std::string>()->default_value(RenderBackendName(options.render.backend)))
        ("threads", "CPU renderer threads (0 = all cores)",
         cxxopts::value<int>()->default_value("0"))
        ("particles", "PSO particles per frame",
         cxxopts::value<int>()->default_value(std::to_string(options.fitter.pso.particles)))
        ("generations", "PSO generations per frame",
         cxxopts::value<int>()->default_value(std::to_string(options.fitter.pso.generations)))
        ("roi-size", "RoI tile size S; must match the model (0 = the model's)",
         cxxopts::value<int>()->default_value("0"))
        ("no-rerandomize", "Fitter: no every-third-generation "
         "re-randomization (an ablation; docs/performance.md)")
        ("no-swarm-per-bin", "Fitter: reinitializer draws of all bins in "
         "one swarm per age (the paper's; default: a swarm per bin)")
        ("no-fill-holes", "RoI: no filling of sensor dropouts before the "
         "tile is sampled (the paper's; for noise-free input, docs/roi.md)")
        ("min-confidence", "Frames whose fit explains less of the hand's "
         "pixels are reported lost",
         cxxopts::value<double>()->default_value(StrCat(options.min_confidence)))
        ("seed", "Seed: frame f is fitted with a seed drawn from (seed, f)",
         cxxopts::value<uint64_t>()->default_value("1"))
        ("first", "First frame to track (index in the input)",
         cxxopts::value<long>()->default_value("0"))
        ("count", "Frames to track (0 = to the end)",
         cxxopts::value<long>()->default_value("0"))
        ("start-pose", "Start from the first pose of this pose file (JSON, "
         "handtrack.pose) instead of automatic initialization",
         cxxopts::value<std::string>())
        ("overlay", "Write an overlay PNG per frame into this folder",
         cxxopts::value<std::string>())
        ("video", std::string("Write the overlays as a video (mp4v)") +
         (VideoSink::Available() ? "" : "; not available in this build"),
         cxxopts::value<std::string>())
        ("video-fps", "Frame rate of --video",
         cxxopts::value<double>()->default_value("30"))
        ("quiet", "No progress output");
    // clang-format on
    AddSwarmOptions(cli);
    cxxopts::ParseResult args;
    if (!ParseOrHelp(cli, argc, argv, &args)) return;
    if (!args.count("input")) HT_THROW("--input is required");
    if (!args.count("out")) HT_THROW("--out is required");
    const fs::path input = args["input"].as<std::string>();
    const fs::path out = args["out"].as<std::string>();
    std::string format = args["format"].as<std::string>();
    if (format == "auto") {
      const std::string ext = out.extension().string();
      format = ext == ".h5" || ext == ".hdf5" ? "hdf5" : "jsonl";
    }
    if (format != "jsonl" && format != "hdf5") {
      HT_THROW("--format must be jsonl, hdf5 or auto, got '", format, "'");
    }
    const long first = args["first"].as<long>();
    const long count = args["count"].as<long>();
    if (first < 0) HT_THROW("--first must be >= 0, got ", first);
    if (count < 0) HT_THROW("--count must be >= 0, got ", count);
    if (args.count("video")) {
      VideoSink::CheckAvailable(args["video"].as<std::string>());
    }
    const double video_fps = args["video-fps"].as<double>();
    if (!(video_fps > 0)) HT_THROW("--video-fps must be positive");

    options.render.backend =
        ParseRenderBackend(args["backend"].as<std::string>());
    options.render.num_threads = args["threads"].as<int>();
    options.fitter.pso.particles = args["particles"].as<int>();
    options.fitter.pso.generations = args["generations"].as<int>();
    ApplySwarmOptions(args, &options.fitter.pso);
    options.fitter.rerandomize = !args.count("no-rerandomize");
    options.fitter.swarm_per_bin = !args.count("no-swarm-per-bin");
    if (args.count("no-fill-holes")) options.roi.fill_passes = 0;
    options.min_confidence = args["min-confidence"].as<double>();
    options.seed = args["seed"].as<uint64_t>();
    options.fitter.pso.seed = options.seed;

    // Read and check every input before writing anything.
    const fs::path model_path = ResolveModel(
        args.count("model") ? args["model"].as<std::string>() : "");
    const auto model =
        std::make_shared<const ReinitModel>(ReinitModel::Load(model_path));
    const int roi_size = args["roi-size"].as<int>();
    options.roi.size = roi_size > 0 ? roi_size : model->roi_size();
    if (options.roi.size != model->roi_size()) {
      HT_THROW("--roi-size ", options.roi.size, " does not match ",
               model_path.string(), ", trained on ", model->roi_size(), "x",
               model->roi_size(), " RoIs");
    }
    const std::string problem = options.Validate();
    if (!problem.empty()) HT_THROW(problem);
    const float z_bg = model->background_depth();

    const fs::path hand_path = ResolveHandMesh(args["hand"].as<std::string>());
    HandModel hand = LoadHandModel(hand_path);

    const FrameSource source = FrameSource::Open(input, z_bg);
    CameraIntrinsics camera;
    if (args.count("camera")) {
      camera = ResolveCamera(args["camera"].as<std::string>());
      if (source.camera() && !SameCamera(camera, *source.camera())) {
        HT_THROW("--camera ", Describe(camera), " differs from the camera ",
                 Describe(*source.camera()), " stored in ", input.string());
      }
    } else {
      camera = source.camera() ? *source.camera() : ResolveCamera("kinect_v2");
    }
    if (first >= source.size()) {
      HT_THROW("--first ", first, " is beyond the last frame: ", input.string(),
               " has ", source.size(), " frame(s)");
    }
    const long end =
        count > 0 ? std::min(source.size(), first + count) : source.size();

    std::optional<Eigen::VectorXd> start_pose;
    if (args.count("start-pose")) {
      const std::vector<Eigen::VectorXd> poses =
          LoadPoses(args["start-pose"].as<std::string>());
      if (poses.empty()) {
        HT_THROW(args["start-pose"].as<std::string>(), ": holds no pose");
      }
      start_pose = poses[0];
    }

    Tracker tracker(model, hand, camera, options);
    if (start_pose) tracker.SetPose(*start_pose);

    // Outputs: the results, the effective configuration beside them, and
    // optionally overlays and a video.
    fs::path config_path = out;
    config_path.replace_extension(".config.json");
    std::vector<Output> outputs = {{out, false}, {config_path, false}};
    const std::optional<fs::path> overlay_dir =
        args.count("overlay")
            ? std::optional<fs::path>(args["overlay"].as<std::string>())
            : std::nullopt;
    const std::optional<fs::path> video_path =
        args.count("video")
            ? std::optional<fs::path>(args["video"].as<std::string>())
            : std::nullopt;
    if (overlay_dir) outputs.push_back({*overlay_dir, true});
    if (video_path) outputs.push_back({*video_path, false});
    for (size_t a = 0; a < outputs.size(); ++a) {
      for (size_t b = 0; b < a; ++b) {
        if (fs::weakly_canonical(outputs[a].path) ==
            fs::weakly_canonical(outputs[b].path)) {
          HT_THROW("output ", outputs[a].path.string(),
                   " is given twice (--out, its configuration ",
                   config_path.string(),
                   ", --overlay and --video must "
                   "differ)");
        }
      }
    }

    const nlohmann::ordered_json config = {
        {"tool", "handtrack-track"},
        {"handtrack_version", Version()},
        {"input", input.string()},
        {"input_kind", FrameSourceKindName(source.kind())},
        {"first", first},
        {"count", end - first},
        {"model", model_path.string()},
        {"hand", hand_path.string()},
        {"camera", camera.name},
        {"backend", tracker.renderer().Name()},
        {"threads", options.render.num_threads},
        {"particles", options.fitter.pso.particles},
        {"generations", options.fitter.pso.generations},
        {"rerandomize", options.fitter.rerandomize},
        {"swarm_per_bin", options.fitter.swarm_per_bin},
        {"roi_size", options.roi.size},
        {"min_confidence", options.min_confidence},
        {"seed", options.seed},
        {"start_pose", args.count("start-pose")
                           ? args["start-pose"].as<std::string>()
                           : std::string()},
        {"background_depth", z_bg},
        {"format", format}};

    const ProgressFn progress =
        args.count("quiet") ? ProgressFn() : MakeConsoleProgress("track");
    const RenderView full_view = RenderView::FullImage(camera);
    RunStats stats;
    const auto start = std::chrono::steady_clock::now();
    std::vector<fs::path> temporaries(outputs.size());
    WriteOutputsAtomically(
        outputs, 0, &temporaries, [&](const std::vector<fs::path>& tmp) {
          const auto writer =
              TrackWriter::Create(format, tmp[0], config.dump());
          const std::optional<fs::path> overlay_tmp =
              overlay_dir ? std::optional<fs::path>(tmp[2]) : std::nullopt;
          std::unique_ptr<VideoSink> video;
          if (video_path) {
            video = std::make_unique<VideoSink>(tmp.back(), camera.width,
                                                camera.height, video_fps);
          }
          for (long i = first; i < end; ++i) {
            const DepthImage frame = source.Read(i);
            const TrackResult result = tracker.Track(frame);
            stats.Add(result);
            writer->Add(i, source.Name(i), result);
            if (overlay_tmp || video) {
              std::vector<DepthImage> rendered;
              const bool render = HasPose(result, hand) &&
                                  frame.width() == camera.width &&
                                  frame.height() == camera.height;
              if (render) {
                PoseBatch batch;
                batch.Append(SkinningMatrices(
                    hand.skeleton,
                    ForwardKinematics(hand.skeleton, hand.layout(),
                                      result.pose)));
                tracker.renderer().Render(full_view, batch, &rendered, nullptr);
              }
              const RgbImage image = DrawOverlay(
                  frame, render ? &rendered[0] : nullptr, result, camera, z_bg);
              if (overlay_tmp) {
                char name[32];
                std::snprintf(name, sizeof(name), "%06ld.png", i);
                WriteRgbPng(*overlay_tmp / name, image.width, image.height,
                            image.rgb);
              }
              if (video) video->Write(image);
            }
            if (progress) progress(i - first + 1, end - first);
          }
          writer->Close();
          if (video) video->Close();
          WriteTextFile(tmp[1], config.dump(2) + "\n");
        });
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
            .count();

    const double n = double(std::max(stats.frames, 1L));
    std::printf(
        "tracked %ld frames of %s: %ld lost, %ld without a hand found\n",
        stats.frames, input.string().c_str(), stats.lost, stats.no_hand);
    std::printf(
        "mean ms per frame: roi %.1f, reinit %.1f, fit %.1f, total %.1f; "
        "%.1f fps tracking, %.1f fps overall (%s backend)\n",
        stats.sum.roi_ms / n, stats.sum.reinit_ms / n, stats.sum.fit_ms / n,
        stats.sum.total_ms / n,
        stats.sum.total_ms > 0 ? 1000.0 * n / stats.sum.total_ms : 0.0,
        wall_s > 0 ? n / wall_s : 0.0, tracker.renderer().Name().c_str());
    std::printf("wrote %s (%s)", out.string().c_str(), format.c_str());
    if (overlay_dir) std::printf(", overlays in %s", overlay_dir->c_str());
    if (video_path) std::printf(", video %s", video_path->c_str());
    std::printf("\n");
  });
}
