#include "handtrack/dataset/synthetic_benchmark.h"

#include <cstdio>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "handtrack/io/json_util.h"
#include "handtrack/hand/kinematics.h"
#include "handtrack/io/depth_io.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"
#include "handtrack/util/parallel.h"
#include "handtrack/util/random.h"
#include "handtrack/util/version.h"

namespace handtrack {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct FrameDraw {
  Eigen::VectorXd truth, start;
  std::string fingers;
  bool perturbed = false;
  std::vector<SkinMatrix> matrices;
};

FrameDraw DrawFrame(const GeneratorInputs& in,
                    const SyntheticBenchmarkOptions& o, uint64_t seed,
                    long index, int attempt) {
  Rng rng(seed, uint64_t(index) * uint64_t(o.max_attempts) + uint64_t(attempt));
  FrameDraw d;
  const PoseSample truth = SamplePosePrior(
      o.prior, in.camera, in.model.skeleton, in.limits, in.proto_poses, rng);
  d.truth = truth.theta;
  d.fingers = in.proto_poses[truth.proto_pose].name;
  if (rng.Uniform() < o.uniform_fingers_fraction) {
    Eigen::VectorXd fingers = d.truth;
    RandomizeJointsWithinLimits(in.limits, rng, &fingers);
    // Keep the prior's wrist; only the digits become uniform.
    const int wrist = PoseLayout::Hand().JointOffset(FindJoint("wrist"));
    fingers.segment<4>(wrist) = d.truth.segment<4>(wrist);
    d.truth = fingers;
    d.fingers = "uniform";
  }
  d.perturbed = index % 2 == 0;
  d.start = d.perturbed ? PerturbPose(d.truth, o.perturbation, in.limits, rng)
                        : SamplePosePrior(o.prior, in.camera, in.model.skeleton,
                                          in.limits, in.proto_poses, rng)
                              .theta;
  d.matrices = SkinningMatrices(
      in.model.skeleton,
      ForwardKinematics(in.model.skeleton, in.model.layout(), d.truth));
  return d;
}

}  // namespace

std::string SyntheticBenchmarkOptions::Validate(int num_proto_poses) const {
  if (count <= 0) return StrCat("count must be positive, got ", count);
  if (split != "validation" && split != "test") {
    return StrCat("split must be validation or test, got '", split, "'");
  }
  if (!(uniform_fingers_fraction >= 0 && uniform_fingers_fraction <= 1)) {
    return "uniform_fingers_fraction must be in [0, 1]";
  }
  if (min_hand_pixels < 1 || max_attempts < 1 || batch_size < 1) {
    return "min_hand_pixels, max_attempts and batch_size must be >= 1";
  }
  std::string problem = perturbation.Validate();
  if (!problem.empty()) return problem;
  return prior.Validate(num_proto_poses);
}

uint64_t SyntheticBenchmarkOptions::EffectiveSeed() const {
  if (seed != 0) return seed;
  return split == "validation" ? 1001 : 2002;
}

void BuildSyntheticBenchmark(const GeneratorInputs& in,
                             const SyntheticBenchmarkOptions& o,
                             const fs::path& out, const ProgressFn& progress,
                             bool overwrite) {
  const std::string problem = o.Validate(int(in.proto_poses.size()));
  HT_CHECK(problem.empty(), "synthetic benchmark: ", problem);
  const uint64_t seed = o.EffectiveSeed();
  WriteDirectoryAtomically(out, overwrite, [&](const fs::path& tmp) {
    fs::create_directories(tmp / "frames");
    auto renderer = CreateDepthRenderer(in.render);
    renderer->SetMesh(in.model.mesh);
    const RenderView view = RenderView::FullImage(in.camera);
    const float z_bg = in.render.background_depth;
    std::ofstream truth_file(tmp / "ground_truth.jsonl");
    long redraws = 0;
    for (long first = 0; first < o.count; first += o.batch_size) {
      const long n = std::min<long>(o.batch_size, o.count - first);
      std::vector<FrameDraw> done(n);
      std::vector<DepthImage> depth(n);
      std::vector<int> attempts(n, 0);
      std::vector<long> pending(n);
      for (long i = 0; i < n; ++i) pending[i] = i;
      while (!pending.empty()) {
        std::vector<FrameDraw> draws(pending.size());
        ParallelFor(0, long(pending.size()), in.render.num_threads,
                    [&](long k, int) {
                      draws[k] = DrawFrame(in, o, seed, first + pending[k],
                                           attempts[pending[k]]);
                    });
        PoseBatch batch;
        for (const auto& d : draws) batch.Append(d.matrices);
        std::vector<DepthImage> depths;
        std::vector<LabelImage> labels;
        renderer->Render(view, batch, &depths, &labels);
        std::vector<long> retry;
        for (size_t k = 0; k < draws.size(); ++k) {
          long hand = 0;
          for (uint8_t l : labels[k].pixels()) hand += l >= kLabelPalm;
          const long i = pending[k];
          if (hand < o.min_hand_pixels) {
            ++redraws;
            if (++attempts[i] >= o.max_attempts) {
              HT_THROW("synthetic benchmark: frame ", first + i,
                       " shows too few hand pixels in ", o.max_attempts,
                       " draws");
            }
            retry.push_back(i);
            continue;
          }
          done[i] = std::move(draws[k]);
          depth[i] = std::move(depths[k]);
        }
        pending = retry;
      }
      ParallelFor(0, n, in.render.num_threads, [&](long i, int) {
        ApplySensorNoise(in.noise, in.camera, z_bg, seed, uint64_t(first + i),
                         &depth[i]);
        char name[32];
        std::snprintf(name, sizeof(name), "frames/%06ld.png", first + i);
        WriteDepthPng16(tmp / name, depth[i], z_bg);
      });
      for (long i = 0; i < n; ++i) {
        const FrameDraw& d = done[i];
        const Eigen::Matrix3Xd joints = KeypointPositions(
            ForwardKinematics(in.model.skeleton, in.model.layout(), d.truth));
        const json j_joints = PointsJson(joints);
        char name[32];
        std::snprintf(name, sizeof(name), "frames/%06ld.png", first + i);
        truth_file << json{{"frame", first + i},
                           {"depth", name},
                           {"pose", VectorJson(d.truth)},
                           {"joints", j_joints},
                           {"fingers", d.fingers},
                           {"start", d.perturbed ? "perturbed" : "random"},
                           {"start_pose", VectorJson(d.start)}}
                          .dump()
                   << "\n";
      }
      if (progress) progress(first + n, o.count);
    }
    truth_file.close();
    if (!truth_file)
      HT_THROW("cannot write ", (tmp / "ground_truth.jsonl").string());
    json manifest = BenchmarkManifest("synthetic", in.camera, in.noise.enabled);
    manifest.update({{"split", o.split},
                     {"seed", seed},
                     {"count", o.count},
                     {"perturbed_starts", (o.count + 1) / 2},
                     {"random_starts", o.count / 2},
                     {"redraws", redraws},
                     {"frames", "frames/%06d.png"},
                     {"depth_units", "millimetres, 0 = no data"},
                     {"ground_truth", "ground_truth.jsonl"},
                     {"uniform_fingers_fraction", o.uniform_fingers_fraction},
                     {"near_depth", o.prior.near_depth},
                     {"far_depth", o.prior.far_depth},
                     {"hand", in.model.name}});
    WriteTextFile(tmp / "manifest.json", manifest.dump(2) + "\n");
  });
}

SyntheticBenchmark ReadSyntheticBenchmark(const fs::path& dir) {
  using nlohmann::json;
  if (!fs::is_directory(dir)) HT_THROW(dir.string(), ": no such folder");
  const fs::path manifest_path = dir / "manifest.json";
  const json manifest = ReadJson(manifest_path);
  if (!manifest.is_object() ||
      manifest.value("format", json()) != "handtrack.benchmark" ||
      manifest.value("kind", json()) != "synthetic") {
    HT_THROW(manifest_path.string(),
             ": not a SYNTHETIC benchmark (format handtrack.benchmark, kind "
             "synthetic)");
  }
  const fs::path truth_path = dir / "ground_truth.jsonl";
  std::ifstream in(truth_path);
  if (!in) HT_THROW(truth_path.string(), ": cannot open");
  SyntheticBenchmark out;
  std::string line;
  long line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty()) continue;
    try {
      const json j = json::parse(line);
      SyntheticFrame f;
      f.index = IntegerFromJson(j.at("frame"), "frame", 0,
                                std::numeric_limits<long>::max());
      f.depth = dir / j.at("depth").get<std::string>();
      f.start = j.at("start").get<std::string>();
      f.start_pose = VectorFromJson(j.at("start_pose"), "start_pose");
      f.joints = PointsFromJson(j.at("joints"), "joints");
      if (j.contains("pose")) f.pose = VectorFromJson(j.at("pose"), "pose");
      if (!fs::exists(f.depth)) {
        HT_THROW("frame file ", f.depth.string(), " is missing");
      }
      out.frames.push_back(std::move(f));
    } catch (const std::exception& e) {
      HT_THROW(truth_path.string(), ":", line_number, ": ", e.what());
    }
  }
  if (out.frames.empty()) HT_THROW(truth_path.string(), ": no frames");
  const long count = manifest.contains("count")
                         ? IntegerFromJson(manifest["count"],
                                           manifest_path.string() + ": count",
                                           0, std::numeric_limits<long>::max())
                         : long(out.frames.size());
  if (count != long(out.frames.size())) {
    HT_THROW(truth_path.string(), ": ", out.frames.size(),
             " frames, the manifest says ", count);
  }
  out.camera = CameraFromJson(manifest.at("camera"), manifest_path);
  const json hand = manifest.value("hand", json("adult_medium"));
  if (!hand.is_string())
    HT_THROW(manifest_path.string(), ": hand is not a string");
  out.hand = hand.get<std::string>();
  return out;
}

}  // namespace handtrack
