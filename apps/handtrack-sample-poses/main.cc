// handtrack-sample-poses: draws poses from the training-data pose prior, or
// from one proto-pose seen from a fixed viewpoint, and writes them as a pose
// file for handtrack-render.
#include <iostream>

#include "common/app_main.h"
#include "handtrack/geometry/rotation.h"
#include "handtrack/hand/hand_shape.h"
#include "handtrack/hand/pose_prior.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/data_path.h"
#include "handtrack/io/pose_io.h"
#include "handtrack/util/error.h"
#include "handtrack/util/logging.h"
#include "handtrack/util/random.h"

using namespace handtrack;

int main(int argc, char** argv) {
  return RunTool("handtrack-sample-poses", [&] {
    cxxopts::Options cli(
        "handtrack-sample-poses",
        "Sample hand poses from the pose prior or a proto-pose.");
    PosePriorOptions prior;
    // clang-format off
    cli.add_options()
        ("o,output", "Output pose file (JSON)", cxxopts::value<std::string>())
        ("n,count", "Number of poses", cxxopts::value<int>()->default_value("16"))
        ("seed", "Random seed", cxxopts::value<uint64_t>()->default_value("1"))
        ("protopose", "Only this proto-pose (name), seen palm-on "
         "from 0.8 m with up to --tilt degrees of random rotation; default: the full prior",
         cxxopts::value<std::string>())
        ("tilt", "Random rotation of --protopose views, degrees",
         cxxopts::value<double>()->default_value("20"))
        ("c,camera", "Camera (name or YAML path)",
         cxxopts::value<std::string>()->default_value("kinect_v2"))
        ("shape", "Hand shape whose skeleton solves pinches",
         cxxopts::value<std::string>()->default_value("adult_medium"))
        ("near", "Nearest wrist depth of the prior, metres",
         cxxopts::value<double>()->default_value(std::to_string(prior.near_depth)))
        ("far", "Farthest wrist depth of the prior, metres",
         cxxopts::value<double>()->default_value(std::to_string(prior.far_depth)))
        ("quiet", "No progress output");
    // clang-format on
    cxxopts::ParseResult args;
    if (!ParseOrHelp(cli, argc, argv, &args, {"output"})) return;
    const int count = args["count"].as<int>();
    if (count <= 0) HT_THROW("--count must be positive, got ", count);
    constexpr int kMaxCount = 10000000;
    if (count > kMaxCount) {
      HT_THROW("--count must be at most ", kMaxCount, ", got ", count);
    }
    prior.near_depth = args["near"].as<double>();
    prior.far_depth = args["far"].as<double>();

    const std::vector<ProtoPose> protos = DefaultProtoPoses();
    const JointLimits limits = DefaultJointLimits();
    const CameraIntrinsics camera =
        ResolveCamera(args["camera"].as<std::string>());
    const Skeleton skeleton = BuildSkeleton(LoadHandShape(ResolveConfig(
        args["shape"].as<std::string>(), "configs/hands", "hand shape")));
    const std::string problem = prior.Validate(int(protos.size()));
    if (!problem.empty()) HT_THROW(problem);
    const ProtoPose* only = nullptr;
    if (args.count("protopose")) {
      const std::string name = args["protopose"].as<std::string>();
      std::string known;
      for (const auto& p : protos) {
        if (p.name == name) only = &p;
        known += (known.empty() ? "" : ", ") + p.name;
      }
      if (!only)
        HT_THROW("unknown proto-pose '", name, "' (known: ", known, ")");
    }

    const uint64_t seed = args["seed"].as<uint64_t>();
    const double tilt = args["tilt"].as<double>() * M_PI / 180.0;
    // Poses are written as they are drawn: memory does not grow with --count.
    PoseFileWriter writer(args["output"].as<std::string>());
    const ProgressFn progress = count >= 100000 && !args.count("quiet")
                                    ? MakeConsoleProgress("sample")
                                    : ProgressFn();
    for (int i = 0; i < count; ++i) {
      if (progress && (i + 1) % 10000 == 0) progress(i + 1, count);
      Rng rng(seed, uint64_t(i));
      if (!only) {
        writer.Add(SamplePosePrior(prior, camera, skeleton, limits, protos, rng)
                       .theta);
        continue;
      }
      // Palm toward the camera, fingers up, tilted at random.
      Eigen::VectorXd theta = PoseLayout::Hand().RestPose();
      const Eigen::Vector3d axis =
          Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal())
              .normalized();
      const Eigen::Quaterniond q =
          Eigen::Quaterniond(Eigen::AngleAxisd(rng.Uniform(0, tilt), axis)) *
          Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));
      PoseLayout::SetRotation(q, &theta);
      theta.segment<3>(PoseLayout::kTranslation) =
          Eigen::Vector3d(0, 0.05, 0.8);
      SampleProtoPose(*only, skeleton, limits, rng, &theta);
      writer.Add(theta);
    }
    writer.Close();
    std::cout << "wrote " << writer.count() << " poses to "
              << args["output"].as<std::string>() << std::endl;
  });
}
