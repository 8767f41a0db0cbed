#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "handtrack/geometry/box.h"
#include "handtrack/geometry/camera.h"
#include "handtrack/image/image.h"

namespace handtrack {

// One training sample of the reinitializer (docs/formats.md).
struct TrainingSample {
  DepthImage roi_depth;     // S x S, metres, z_bg where empty
  LabelImage roi_labels;    // S x S part labels
  Box2d box;                // RoI box in the full image, pixel-edge coordinates
  Eigen::VectorXd theta;    // pose, PoseLayout::Hand()
  Eigen::Matrix3Xf joints;  // 21 keypoints in the camera frame, metres
  int rotation_bin = 0;     // nearest of the stored rotation bins
  int proto_pose = 0;       // id of the proto-pose the fingers came from
  // Full camera frame (only in sets made with full frames, for training the
  // hand/arm segmenter): noisy depth and part labels.
  DepthImage frame_depth;
  LabelImage frame_labels;
};

// Whole-file metadata of a training set.
struct TrainingSetInfo {
  int roi_size = 64;
  long count = 0;
  // Index of the file's first sample in the whole set (shards of a set
  // generated on several machines hold consecutive ranges).
  long first_index = 0;
  long total_count = 0;  // samples in the whole set (= count unless sharded)
  CameraIntrinsics camera;
  float background_depth = 10.0f;
  std::vector<std::string> pose_names;         // PoseLayout::Hand() names
  std::vector<Eigen::Vector4d> rotation_bins;  // w, x, y, z
  std::vector<std::string> proto_pose_names;   // by id
  std::string config_json;   // the effective generation configuration
  bool full_frames = false;  // samples carry frame_depth / frame_labels
};

inline constexpr char kTrainingSetFormat[] = "handtrack.training_set";
inline constexpr int kTrainingSetVersion = 1;

// How a TrainingSetWriter treats its temporary file.
enum class WriteMode {
  // A uniquely named temporary (an OutputFile), removed if the writer is
  // destroyed unclosed.
  kFresh,
  // "<path>.partial", a folder of segment files (one per Write(), each a
  // complete training set of its samples written through an OutputFile),
  // kept if the writer is destroyed unclosed (an interrupted or failed run)
  // so that a later kResume writer can continue it: a failure while writing
  // never damages the segments already there. Close() joins the segments
  // into `path`, then removes the folder. Samples must come in order.
  // Refuses to start when a .partial exists (it holds a run's work).
  kResumable,
  // Like kResumable, but first takes up an existing "<path>.partial" made
  // with the same configuration and continues after its segments.
  kResume,
};

// Writes a training set of info.count samples to an HDF5 file, filled by
// Write() calls of whole samples. Close() renames the temporary file to
// `path`.
class TrainingSetWriter {
 public:
  TrainingSetWriter(const std::filesystem::path& path,
                    const TrainingSetInfo& info,
                    WriteMode mode = WriteMode::kFresh);
  ~TrainingSetWriter();
  TrainingSetWriter(const TrainingSetWriter&) = delete;
  TrainingSetWriter& operator=(const TrainingSetWriter&) = delete;

  // Writes samples [first, first + samples.size()) (file indices).
  void Write(long first, const std::vector<TrainingSample>& samples);
  // Samples [0, completed()) are known to be in the file.
  long completed() const;
  // Records that samples [0, n) are written and flushes the file to disk.
  void SetCompleted(long n);
  void Close();
  // The temporary file's path.
  const std::filesystem::path& temporary_path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Reads a training set; throws naming the file on a wrong format or
// version, missing datasets or inconsistent sizes, datasets claiming more
// than the file stores, and (Read) samples whose labels or indices are out
// of range: proto_pose in [0, proto_pose_names.size()), rotation_bin in
// [0, rotation_bins.size()), part labels in [0, NumPartLabels()), and
// non-finite poses, joints, boxes or NaN depths.
class TrainingSetReader {
 public:
  // `check_file`: first read the whole file in a child process
  // (CheckHdf5File, util/hdf5_check.h). Only the writer's join turns it
  // off, for segments this process wrote or has already checked.
  explicit TrainingSetReader(const std::filesystem::path& path,
                             bool check_file = true);
  ~TrainingSetReader();
  const TrainingSetInfo& info() const;
  std::vector<TrainingSample> Read(long first, long count) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// "<path>.partial": where a resumable writer keeps an unfinished set.
std::filesystem::path PartialPath(const std::filesystem::path& path);
// "N of M samples done" for a .partial file, or "unreadable".
std::string DescribePartial(const std::filesystem::path& partial);

// Joins shards (files of one set with consecutive first_index ranges that
// together cover [0, total_count)) into one file at `path`. Throws, leaving
// no output, if shards are missing, overlap or come from different
// configurations.
void MergeTrainingSets(const std::vector<std::filesystem::path>& shards,
                       const std::filesystem::path& path);

}  // namespace handtrack
