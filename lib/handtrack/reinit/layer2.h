#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "handtrack/reinit/predictors.h"

namespace handtrack {

// Layer 2 of the reinitializer: per rotation bin, a rotation-refinement
// jungle, an offset-translation jungle and a proto-pose jungle, trained only
// on that bin's images (TrainLayer2, handtrack/train/train_layer2.h).
struct BinPredictors {
  RotationJungle rotation;  // quaternions aligned with the bin's centre
  OffsetJungle offset;      // metres, pixel -> wrist
  PixelClassJungle proto;   // proto-pose classes
  long num_examples = 0;    // training images of the bin
  size_t MemoryBytes() const;
};

// A weighted mode of a distribution (mean-shift over pixel votes).
template <int D>
struct Mode {
  Eigen::Matrix<double, D, 1> value;
  double weight = 0.0;  // share of the votes
};

// Mean-shift with a Gaussian kernel of `bandwidth`, started from up to 16
// votes spread over the list; modes closer than bandwidth / 2 are merged.
// A mode's weight is the share of starts that reached it; modes come sorted
// by weight.
template <int D>
std::vector<Mode<D>> MeanShiftModes(
    const std::vector<Eigen::Matrix<double, D, 1>>& votes, double bandwidth,
    int max_modes = 8);

// Layer 2's estimate for one bin.
struct BinEstimate {
  int bin = 0;
  double probability = 0.0;           // layer 1's, renormalized over the top
  std::vector<Mode<4>> rotations;     // unit quaternions (w, x, y, z)
  std::vector<Mode<3>> translations;  // wrist positions, camera frame
  std::vector<double> proto_pose;     // distribution over proto-poses
  bool trained = true;                // false: the bin had no training data
  Eigen::Quaterniond BestRotation() const;
  Eigen::Vector3d BestTranslation() const;
  int BestProtoPose() const;
};

}  // namespace handtrack
