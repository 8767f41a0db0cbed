// handtrack-convert: a sequence from one depth-dataset layout to another
// (ours, NYU, ICVL, MSRA15, HANDS2017, FPHA), depth and joints, so that our
// sets can be handed to other trackers and theirs read by ours
// (docs/datasets.md).
#include <cstdio>
#include <filesystem>

#include "common/app_main.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/datasets/joint_map.h"
#include "handtrack/io/datasets/public_dataset.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"
#include "handtrack/util/logging.h"
#include "handtrack/util/output.h"

namespace handtrack {
namespace {
namespace fs = std::filesystem;

void Convert(const cxxopts::ParseResult& args) {
  RequireFlags(args, {"from", "to", "input", "output"});
  const DatasetLayout from = ParseDatasetLayout(args["from"].as<std::string>());
  const DatasetLayout to = ParseDatasetLayout(args["to"].as<std::string>());
  const fs::path input = args["input"].as<std::string>();
  const fs::path output = args["output"].as<std::string>();
  const bool overwrite = args.count("overwrite") > 0;
  const bool quiet = args.count("quiet") > 0;
  const int kinect = args["kinect"].as<int>();
  if (kinect < 1 || kinect > 3) {
    HT_THROW("--kinect must be 1, 2 or 3, got ", kinect);
  }
  DatasetReadOptions read;
  if (args.count("gt")) read.annotations = args["gt"].as<std::string>();
  read.nyu_kinect = kinect;
  RegisterInput(input);
  if (!read.annotations.empty()) RegisterInput(read.annotations);
  CheckOutputDirectory(output, overwrite);
  const CameraIntrinsics camera = DatasetInputCamera(
      from, input,
      args.count("camera") ? args["camera"].as<std::string>() : "");
  const DatasetReader reader = DatasetReader::Open(from, input, camera, read);
  // Joints: kept in their convention when going to ours, else converted.
  const std::string convention = from == DatasetLayout::kHandtrack
                                     ? reader.convention()
                                     : DatasetLayoutName(from);
  const std::string target =
      to == DatasetLayout::kHandtrack ? convention : DatasetLayoutName(to);
  std::optional<JointConversion> joints;
  if (reader.has_joints()) joints.emplace(convention, target);
  if (!joints && (to == DatasetLayout::kIcvl || to == DatasetLayout::kMsra)) {
    HT_THROW(input.string(), ": has no joints, and the ", DatasetLayoutName(to),
             " layout needs them with every frame");
  }
  const long count = args.count("count")
                         ? std::min(reader.size(), args["count"].as<long>())
                         : reader.size();
  if (count < 1) HT_THROW("--count must be >= 1");
  const ProgressFn progress =
      quiet ? ProgressFn() : MakeConsoleProgress("convert");
  WriteDirectoryAtomically(output, overwrite, [&](const fs::path& tmp) {
    DatasetWriter writer(
        to, tmp, camera, read.z_bg,
        to == DatasetLayout::kHandtrack ? target : "handtrack");
    for (long i = 0; i < count; ++i) {
      writer.Add(reader.Read(i),
                 joints ? (*joints)(reader.Joints(i)) : Eigen::Matrix3Xd());
      if (progress) progress(i + 1, count);
    }
    writer.Close();
  });
  std::printf("%ld frames of %s (%s) written as %s to %s, joints %s\n", count,
              input.c_str(), DatasetLayoutName(from).c_str(),
              DatasetLayoutName(to).c_str(), output.c_str(),
              reader.has_joints() ? ("in the " + target + " convention").c_str()
                                  : "none");
  // Ours records the camera (manifest.json); the others imply theirs.
  const std::string own = DatasetCameraName(to);
  if (!own.empty()) {
    if (!SameIntrinsics(ResolveCamera(own), camera)) {
      std::printf(
          "note: the frames are %dx%d from camera %s, not the %s layout's "
          "own %s; read them back with --camera %s\n",
          camera.width, camera.height, camera.name.c_str(),
          DatasetLayoutName(to).c_str(), own.c_str(), camera.name.c_str());
    }
  }
}

}  // namespace
}  // namespace handtrack

int main(int argc, char** argv) {
  using namespace handtrack;
  return RunTool("handtrack-convert", [&] {
    cxxopts::Options cli(
        "handtrack-convert",
        "Convert a sequence between depth-dataset layouts: handtrack (a "
        "sequence folder with depth/ and ground_truth.jsonl, or a SYNTHETIC "
        "folder), nyu, icvl, msra, hands2017, fpha. Depth is kept to the "
        "layout's precision (mm); joints are converted through the joint "
        "maps of configs/joints/ (docs/datasets.md). The output folder is "
        "written under a temporary name and renamed when complete.");
    // clang-format off
    cli.add_options()
        ("from", "Input layout", cxxopts::value<std::string>())
        ("to", "Output layout", cxxopts::value<std::string>())
        ("i,input", "Input sequence folder", cxxopts::value<std::string>())
        ("o,output", "Output folder", cxxopts::value<std::string>())
        ("gt", "The input's annotation file when not in --input under its "
         "usual name", cxxopts::value<std::string>())
        ("c,camera", "The input's camera (default: the layout's; ours: the "
         "benchmark manifest's)", cxxopts::value<std::string>())
        ("kinect", "NYU input: which Kinect (1-3)",
         cxxopts::value<int>()->default_value("1"))
        ("count", "Convert only the first N frames", cxxopts::value<long>())
        ("overwrite", "Replace an output folder this tool wrote")
        ("quiet", "No progress output");
    // clang-format on
    cxxopts::ParseResult args;
    if (!ParseOrHelp(cli, argc, argv, &args)) return;
    Convert(args);
  });
}
