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
                             const ProgressFn& progress = nullptr);

}  // namespace handtrack
