#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "handtrack/dataset/generator.h"

namespace handtrack {

// Labels of the FINGERPAINT benchmark's painted hands (per digit, not per
// segment): 0 background, 1 forearm, 2 palm, 3 thumb, 4 index, 5 middle,
// 6 ring, 7 little.
int FingerpaintLabel(int part_label);
const std::vector<std::string>& FingerpaintLabelNames();

// The FINGERPAINT benchmark rebuilt from rendered sequences: per subject
// (a hand shape), three smooth 30 fps sequences (docs/benchmarks.md):
//   global    large global motion, fingers nearly still;
//   poses     hand nearly still, fingers moving through proto-poses;
//   combined  both.
struct FingerpaintOptions {
  int frames = 300;  // per sequence
  double fps = 30.0;
  double keyframe_seconds = 1.0;  // time between motion keyframes
  uint64_t seed = 3003;
  double distance = 0.7;  // metres, the hand's mean distance
  std::string Validate() const;
};

struct FingerpaintSubject {
  std::string name;  // e.g. "adult_medium"
  HandModel model;
  // When set, called with <temporary benchmark>/<name> after the subject's
  // sequences are written, to add files of its own (the foreign-hand
  // benchmark's true shapes); throws to abandon the benchmark.
  std::function<void(const std::filesystem::path& subject_dir)> write_files;
};

// Writes `out` (built under a temporary name and renamed when complete):
//   manifest.json                       counts, seeds, camera, label names
//   <subject>/<sequence>/depth/NNNNNN.png   16-bit depth, mm, 0 = no data
//   <subject>/<sequence>/labels/NNNNNN.png  8-bit FingerpaintLabel()s
//   <subject>/<sequence>/ground_truth.jsonl pose and joints per frame
// `inputs.model` is ignored; each subject brings its own. Sequence q of
// subject s holds the poses FingerpaintSequencePoses(inputs, model, options,
// q, 3 * s + q).
void BuildFingerpaintBenchmark(const GeneratorInputs& inputs,
                               const std::vector<FingerpaintSubject>& subjects,
                               const FingerpaintOptions& options,
                               const std::filesystem::path& out,
                               const ProgressFn& progress = nullptr,
                               bool overwrite = false);

// The ground-truth poses of one sequence (0 global, 1 poses, 2 combined),
// drawn from (options.seed, stream); the benchmark uses stream 3 * s + q.
std::vector<Eigen::VectorXd> FingerpaintSequencePoses(
    const GeneratorInputs& inputs, const HandModel& model,
    const FingerpaintOptions& options, int sequence, uint64_t stream);

// Renders full camera frames of `poses` with inputs.noise applied as the
// benchmark does (noise of frame f drawn from (noise_seed, stream << 32 |
// f)).
std::vector<DepthImage> RenderSequenceFrames(
    const GeneratorInputs& inputs, const HandModel& model,
    const std::vector<Eigen::VectorXd>& poses, uint64_t noise_seed,
    uint64_t stream);

// A FINGERPAINT benchmark's manifest as ReadFingerpaintManifest found it.
struct FingerpaintManifest {
  std::filesystem::path dir;       // the benchmark folder
  std::filesystem::path manifest;  // dir / "manifest.json", for messages
  CameraIntrinsics camera;
  std::vector<std::string> subjects, sequences;
  int frames_per_sequence = 0;
};

// One sequence to evaluate: frames 0 .. frames - 1 of dir.
struct FingerpaintSequence {
  std::string subject, name;
  std::filesystem::path dir;  // <benchmark>/<subject>/<sequence>
  int frames = 0;
  // <dir>/<kind>/NNNNNN.png, kind "depth" or "labels".
  std::filesystem::path FramePath(const std::string& kind, int frame) const;
};

// The ground-truth keypoints (camera frame, metres; KeypointJoints() order)
// of frames 0 .. seq.frames - 1, from <dir>/ground_truth.jsonl; throws
// naming the file and line when it is missing, short or malformed.
std::vector<Eigen::Matrix3Xd> ReadFingerpaintTruth(
    const FingerpaintSequence& seq);

// Reads the manifest BuildFingerpaintBenchmark wrote into `dir`; throws
// naming the file when it is missing or not a FINGERPAINT manifest.
FingerpaintManifest ReadFingerpaintManifest(const std::filesystem::path& dir);

// The sequences of `subjects` (each in manifest.subjects), `frames` frames
// each, after checking that every frame's depth and label files exist.
std::vector<FingerpaintSequence> FingerpaintSequences(
    const FingerpaintManifest& manifest,
    const std::vector<std::string>& subjects, int frames);

}  // namespace handtrack
