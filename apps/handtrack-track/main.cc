// handtrack-track: tracks a hand through recorded depth frames with the
// library's Tracker and writes one pose per frame (docs/tracking.md).
#include <filesystem>
#include <string>

#include "common/app_main.h"
#include "common/tracker_flags.h"
#include "track_run.h"
#include "video.h"

namespace fs = std::filesystem;
using namespace handtrack;

namespace {

void AddFlags(cxxopts::Options& cli) {
  // clang-format off
  cli.add_options()
      ("i,input", "Frames: a folder, a sequence folder, an .h5 file or one "
       ".png / .exr", cxxopts::value<std::string>())
      ("o,out", "Output file (.jsonl, or .h5 with --format hdf5)",
       cxxopts::value<std::string>())
      ("format", "jsonl, hdf5, or auto (hdf5 for a .h5 / .hdf5 --out)",
       cxxopts::value<std::string>()->default_value("auto"))
      ("m,model,models", "Reinitializer model (.h5); a relative path is also "
       "looked up in the data directory (default: models/reinit/default.h5)",
       cxxopts::value<std::string>())
      ("hand", "Hand mesh: a .glb path or a name in models/hands/",
       cxxopts::value<std::string>()->default_value("adult_medium"))
      ("c,camera", "Camera: a name in configs/cameras/ or a YAML path "
       "(default kinect_v2; for HDF5 input, the file's camera)",
       cxxopts::value<std::string>())
      ("roi-size", "RoI tile size S; must match the model (0 = the model's)",
       cxxopts::value<int>()->default_value("0"))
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
      ("overwrite", "Replace an existing --overlay folder this tool wrote")
      ("calibrate", "off, or online: estimate the hand's shape on the first "
       "--calibrate-frames frames, freeze it and track every frame with it "
       "(docs/calibration.md)", cxxopts::value<std::string>()->default_value("off"))
      ("calibrate-frames", "Frames --calibrate online uses",
       cxxopts::value<long>()->default_value("90"))
      ("dataset", "Read --input in a public dataset's layout: nyu, icvl, "
       "msra, hands2017, fpha, or handtrack (a sequence folder); the camera "
       "defaults to the dataset's (docs/datasets.md)",
       cxxopts::value<std::string>())
      ("gt", "The dataset's annotation file, when not in --input under its "
       "usual name (ICVL: the label file that lists the frames)",
       cxxopts::value<std::string>())
      ("kinect", "NYU: which Kinect's frames (1-3)",
       cxxopts::value<int>()->default_value("1"))
      ("joints", "Write joints in a dataset's convention: a name in "
       "configs/joints/ (nyu, icvl, msra, hands2017, fpha) or a joint map "
       "YAML, e.g. one with fitted offsets", cxxopts::value<std::string>())
      ("quiet", "No progress output");
  // clang-format on
  AddTrackerFlags(cli);
}

TrackJob JobFromFlags(const cxxopts::ParseResult& args) {
  RequireFlags(args, {"input", "out"});
  auto text = [&](const char* name) {
    return args.count(name) ? args[name].as<std::string>() : std::string();
  };
  TrackJob job;
  job.input = text("input");
  job.out = text("out");
  job.format = args["format"].as<std::string>();
  if (job.format == "auto") {
    const std::string ext = job.out.extension().string();
    job.format = ext == ".h5" || ext == ".hdf5" ? "hdf5" : "jsonl";
  }
  job.model = text("model");
  job.hand = args["hand"].as<std::string>();
  job.camera = text("camera");
  job.roi_size = args["roi-size"].as<int>();
  job.first = args["first"].as<long>();
  job.count = args["count"].as<long>();
  job.start_pose = text("start-pose");
  job.dataset = text("dataset");
  job.annotations = text("gt");
  job.kinect = args["kinect"].as<int>();
  job.joints = text("joints");
  if (args.count("overlay")) job.overlay = fs::path(text("overlay"));
  if (args.count("video")) job.video = fs::path(text("video"));
  job.video_fps = args["video-fps"].as<double>();
  job.quiet = args.count("quiet") > 0;
  job.overwrite = args.count("overwrite") > 0;
  job.calibrate = args["calibrate"].as<std::string>();
  job.calibrate_frames = args["calibrate-frames"].as<long>();
  const std::string problem = job.Validate();
  if (!problem.empty()) HT_THROW(problem);
  job.tracker = TrackerOptionsFromFlags(args);
  return job;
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
        "one image, or a public dataset's layout (--dataset). Writes one pose "
        "per frame as JSON lines or HDF5 "
        "(docs/tracking.md).");
    AddFlags(cli);
    cxxopts::ParseResult args;
    if (!ParseOrHelp(cli, argc, argv, &args)) return;
    RunTrackJob(JobFromFlags(args));
  });
}
