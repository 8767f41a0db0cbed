#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <vector>

#include "handtrack/geometry/camera.h"
#include "handtrack/geometry/rotation_bins.h"
#include "handtrack/image/image.h"
#include "handtrack/reinit/rotation_frame.h"
#include "handtrack/util/logging.h"

namespace handtrack {

struct TrainingSample;
struct TrainingSetInfo;

// Training or test RoIs with their targets (structure of arrays: a 100k
// set holds 1.6 GB of RoI depth, which is never copied).
struct ReinitData {
  std::vector<DepthImage> rois;           // S x S metres, z_bg where empty
  std::vector<CameraIntrinsics> cameras;  // full camera cropped to the box
  std::vector<int> bins;                  // nearest rotation bin, in `frame`
  std::vector<Eigen::Quaterniond> rotations;         // in `frame`
  std::vector<Eigen::Quaterniond> camera_rotations;  // in the camera frame
  std::vector<Eigen::Vector3d> wrists;  // global translation, metres
  std::vector<int> proto_poses;
  // Optional (FillQuarterTurnBins): quarter_bins[q][i] is the bin of RoI i
  // turned by q quarter turns (q = 0 .. 3; q = 0 is `bins`), for training
  // with random turns drawn anew each epoch (ConvNetOptions::random_turns).
  std::vector<std::vector<int>> quarter_bins;
  float z_bg = 10.0f;
  RotationFrame frame = RotationFrame::kView;

  long size() const { return long(rois.size()); }
  // Per RoI, its camera's focal length fx in pixels.
  std::vector<float> Focals() const;
  // Appends a training-set sample (its RoI camera is `info.camera` cropped to
  // the sample's box); `bins` are the set's rotation bins.
  void Add(const TrainingSetInfo& info, const RotationBins& bins,
           const TrainingSample& sample);
  // Appends `copies` - 1 turned copies of every RoI (turns by k * 360 /
  // copies degrees about the RoI centre, k = 1 .. copies - 1; copies must be
  // 1, 2 or 4, so that pixels map exactly). A turn of the image is a turn of
  // the hand about the RoI's viewing ray, so the copies' rotations and bins
  // follow (view frame only; the wrist turns about the same ray). The
  // paper trains on its 100k renders as they are; this is an option
  // (docs/reinitializer.md).
  void AddTurnedCopies(int copies, const RotationBins& bins);
  // Fills quarter_bins with the bins of the four quarter turns of every RoI
  // (the turns of AddTurnedCopies; view frame only).
  void FillQuarterTurnBins(const RotationBins& bins);
  // Reads samples [first, first + count) of a training set (count < 0: to the
  // end), with progress.
  static ReinitData Read(const std::filesystem::path& path, RotationFrame frame,
                         long first = 0, long count = -1,
                         const ProgressFn& progress = nullptr);
};

}  // namespace handtrack
