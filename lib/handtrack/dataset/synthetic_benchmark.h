#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "handtrack/dataset/generator.h"
#include "handtrack/hand/pose_perturbation.h"

namespace handtrack {

// The paper's SYNTHETIC benchmark: independent, heavily randomized full
// camera frames with ground truth, each with a starting pose for the
// tracker (docs/benchmarks.md).
struct SyntheticBenchmarkOptions {
  long count = 1000;
  std::string split = "test";  // "validation" or "test": separate seeds
  uint64_t seed = 0;           // 0 = the split's own seed
  // Share of frames whose fingers are uniform within the joint limits; the
  // rest come from a proto-pose.
  double uniform_fingers_fraction = 0.5;
  int min_hand_pixels = 100;  // fewer visible hand pixels: redraw
  int max_attempts = 32;
  int batch_size = 32;
  PosePriorOptions prior;
  PerturbationOptions perturbation;

  std::string Validate(int num_proto_poses) const;
  // The seed used: `seed` if set, else 1001 for validation, 2002 for test.
  uint64_t EffectiveSeed() const;
};

// Writes the benchmark into directory `out` (built under a temporary name
// and renamed when complete; an existing `out` is replaced):
//   manifest.json       format "handtrack.benchmark", kind "synthetic",
//                       counts, seeds, camera, noise, versions
//   frames/NNNNNN.png   16-bit depth, millimetres, 0 = no data
//   ground_truth.jsonl  one line per frame: pose, joints, starting pose
// Frame i depends only on (seed, i). Even frames start from a perturbation
// of the ground truth (PerturbPose), odd frames from a fresh pose of the
// prior.
void BuildSyntheticBenchmark(const GeneratorInputs& inputs,
                             const SyntheticBenchmarkOptions& options,
                             const std::filesystem::path& out,
                             const ProgressFn& progress = nullptr,
                             bool overwrite = false);

// One frame of a SYNTHETIC benchmark as ReadSyntheticBenchmark found it.
struct SyntheticFrame {
  long index = 0;
  std::filesystem::path depth;  // the frame's depth PNG
  std::string start;            // "perturbed" or "random"
  Eigen::VectorXd start_pose;   // PoseLayout::Hand()
  Eigen::Matrix3Xd joints;      // ground-truth keypoints, camera frame, m
  Eigen::VectorXd pose;         // the rendered pose (empty if not given)
};

struct SyntheticBenchmark {
  CameraIntrinsics camera;
  std::string hand;  // the manifest's hand, "adult_medium" when unnamed
  std::vector<SyntheticFrame> frames;
};

// Reads the benchmark BuildSyntheticBenchmark wrote into `dir`: its
// manifest and ground truth, checking that every frame file exists. Throws
// naming the file (and line) on anything missing or malformed.
SyntheticBenchmark ReadSyntheticBenchmark(const std::filesystem::path& dir);

}  // namespace handtrack
