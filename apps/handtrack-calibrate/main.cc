// handtrack-calibrate: estimates a user's hand shape from a recorded
// sequence (track/calibration.h, docs/calibration.md) and writes it as a
// calibrated hand: <out>.yaml (the scales) and <out>.glb (the hand with
// them baked in), which --hand of every tool accepts.
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include "common/app_main.h"
#include "common/tracker_flags.h"
#include "handtrack/hand/mesh_io.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/data_path.h"
#include "handtrack/io/frame_source.h"
#include "handtrack/track/calibration.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"
#include "handtrack/util/output.h"

namespace fs = std::filesystem;
using namespace handtrack;

namespace {

std::string Yaml(const std::string& name, const fs::path& mesh,
                 const std::string& base, const CalibrationResult& r,
                 const fs::path& input) {
  const PoseLayout& layout = PoseLayout::Hand();
  std::ostringstream y;
  y << std::setprecision(6);
  y << "# A calibrated hand: handtrack-calibrate's estimate of a user's hand\n"
       "# shape (docs/calibration.md). --hand accepts this file; the model is\n"
       "# `mesh`, with the scales below baked in.\n"
       "format: handtrack.calibrated_hand\nversion: 1\n"
    << "description: calibrated from " << input.string() << "\n"
    << "name: " << name << "\nmesh: " << mesh.filename().string()
    << "\nbase_hand: " << base << "\nglobal_scale: [" << r.shape[0] << ", "
    << r.shape[1] << ", " << r.shape[2] << "]\njoint_scales: {";
  bool first = true;
  for (int j = 0; j < int(HandJointDefs().size()); ++j) {
    const int offset = layout.JointOffset(j);
    if (offset < 0) continue;
    y << (first ? "" : ", ") << HandJointDefs()[j].name << ": "
      << r.shape[offset + kDofScale];
    first = false;
  }
  y << "}\ndigit_radii: [";
  for (size_t d = 0; d < r.digit_radii.size(); ++d) {
    y << (d ? ", " : "") << r.digit_radii[d];
  }
  y << "]\nsize_ratio: " << r.size_ratio << "\nframes: [";
  for (size_t i = 0; i < r.frames.size(); ++i) {
    y << (i ? ", " : "") << r.frames[i];
  }
  y << "]\ncalibration: {frames_tracked: " << r.frames_tracked
    << ", energy_start: " << r.energy_start << ", energy_end: "
    << (r.round_energy.empty() ? r.energy_start : r.round_energy.back())
    << "}\n";
  return y.str();
}

}  // namespace

int main(int argc, char** argv) {
  return RunTool("handtrack-calibrate", [&] {
    cxxopts::Options cli(
        "handtrack-calibrate",
        "Estimate your hand's shape from a recorded depth sequence: track it "
        "with --hand, then fit the global and per-digit scales to the "
        "frames (docs/calibration.md). Writes <out> (a calibrated-hand YAML) "
        "and the hand with the scales baked in beside it (<out> with .glb), "
        "both accepted by --hand.");
    CalibrationOptions co;
    // clang-format off
    cli.add_options()
        ("i,input", "Frames: a folder, a sequence folder, an .h5 file",
         cxxopts::value<std::string>())
        ("o,out", "Calibrated hand to write (.yaml)", cxxopts::value<std::string>())
        ("hand", "Hand to start from: a .glb path or a name in models/hands/",
         cxxopts::value<std::string>()->default_value("adult_medium"))
        ("m,model", "Reinitializer model (default: models/reinit/default.h5)",
         cxxopts::value<std::string>())
        ("c,camera", "Camera: a name in configs/cameras/ or a YAML path "
         "(default kinect_v2; for HDF5 input, the file's camera)",
         cxxopts::value<std::string>())
        ("count", "Calibrate on the first N frames (0 = all)",
         cxxopts::value<long>()->default_value("0"))
        ("samples", "Frames the shape is fitted to",
         cxxopts::value<int>()->default_value(std::to_string(co.frames)))
        ("rounds", "Shape steps, each followed by a pose step",
         cxxopts::value<int>()->default_value(std::to_string(co.rounds)))
        ("local-rounds", "Rounds of the digit-length search with each digit's "
         "own angles refitted (0 = off)",
         cxxopts::value<int>()->default_value(std::to_string(co.local_rounds)))
        ("width-rounds", "Rounds of the width search (palm width against "
         "length), every pose refitted (0 = off)",
         cxxopts::value<int>()->default_value(std::to_string(co.width_rounds)))
        ("radius-rounds", "Rounds of the digit-radius search, every pose "
         "refitted (0 = off)",
         cxxopts::value<int>()->default_value(std::to_string(co.radius_rounds)))
        ("calibration-confidence", "First pass: use frames tracked at least this well",
         cxxopts::value<double>()->default_value(std::to_string(co.min_confidence)))
        ("quiet", "No progress output");
    // clang-format on
    AddTrackerFlags(cli);
    cxxopts::ParseResult args;
    if (!ParseOrHelp(cli, argc, argv, &args, {"input", "out"})) return;
    const fs::path input = args["input"].as<std::string>();
    const fs::path out = args["out"].as<std::string>();
    if (out.extension() != ".yaml") {
      HT_THROW("--out must name a .yaml file, got ", out.string());
    }
    const fs::path glb = fs::path(out).replace_extension(".glb");
    co.frames = args["samples"].as<int>();
    co.rounds = args["rounds"].as<int>();
    co.local_rounds = args["local-rounds"].as<int>();
    co.width_rounds = args["width-rounds"].as<int>();
    co.radius_rounds = args["radius-rounds"].as<int>();
    co.min_confidence = args["calibration-confidence"].as<double>();
    const std::string bad = co.Validate();
    if (!bad.empty()) HT_THROW(bad);
    RegisterInput(input);
    const fs::path model_path = args.count("model")
                                    ? fs::path(args["model"].as<std::string>())
                                    : DataDir() / "models/reinit/default.h5";
    RegisterInput(model_path);
    const auto model =
        std::make_shared<const ReinitModel>(ReinitModel::Load(model_path));
    const std::string hand_arg = args["hand"].as<std::string>();
    const fs::path hand_path = ResolveHandMesh(hand_arg);
    RegisterInput(hand_path);
    const HandModel hand = LoadHandModel(hand_path);
    const FrameSource frames =
        FrameSource::Open(input, model->background_depth());
    CameraIntrinsics camera;
    if (args.count("camera")) {
      camera = LoadCamera(ResolveConfig(args["camera"].as<std::string>(),
                                        "configs/cameras", "camera"));
    } else if (frames.camera()) {
      camera = *frames.camera();
    } else {
      camera =
          LoadCamera(ResolveConfig("kinect_v2", "configs/cameras", "camera"));
    }
    long count = args["count"].as<long>();
    if (count < 0) HT_THROW("--count must be >= 0, got ", count);
    if (count == 0 || count > frames.size()) count = frames.size();
    // Both outputs are checked (and their temporaries made) before the
    // long run; they appear together or not at all.
    OutputSet outputs;
    OutputFile& yaml_out = outputs.AddFile(out);
    OutputFile& glb_out = outputs.AddFile(glb);

    TrackerOptions to = TrackerOptionsFromFlags(args);
    Tracker tracker(model, hand, camera, to);
    const ProgressFn progress =
        args.count("quiet") ? ProgressFn() : MakeConsoleProgress("calibrate");
    const CalibrationResult r = CalibrateShape(
        &tracker, [&](long i) { return frames.Read(i); }, count, co, progress);
    // The tracker's hand: the given one, with calibrated radii if any.
    HandModel baked = BakeShape(tracker.hand(), r.shape);
    baked.name = out.stem().string();
    // ExportGlb needs a root name that no joint (nor "hand_mesh") has.
    for (const JointDef& def : HandJointDefs()) {
      if (def.name == baked.name) baked.name += "_hand";
    }
    if (baked.name == "hand_mesh" || baked.name.empty()) baked.name += "_hand";
    ExportGlb(baked, glb_out.temporary());
    WriteTextFile(yaml_out.temporary(),
                  Yaml(baked.name, glb, hand_path.stem().string(), r, input));
    outputs.CommitAll();
    std::printf(
        "calibrated on %zu of %ld frames (%ld tracked confidently): size %.3f "
        "of adult_medium (%.3f before), global scale %.3f x %.3f x %.3f; "
        "energy %.0f -> %.0f\nwrote %s and %s\n",
        r.frames.size(), count, r.frames_tracked, r.size_ratio,
        HandSizeRatio(hand), r.shape[0], r.shape[1], r.shape[2], r.energy_start,
        r.round_energy.empty() ? r.energy_start : r.round_energy.back(),
        out.c_str(), glb.c_str());
  });
}
