#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "handtrack/geometry/camera.h"
#include "handtrack/image/image.h"
#include "handtrack/learn/depth_feature.h"
#include "handtrack/learn/forest.h"

namespace handtrack {

// The hand/arm pixel classifier of the paper's RoI extraction: a per-pixel
// decision forest on full depth frames that labels foreground pixels hand
// (palm and digits) or arm (forearm). Trained on rendered full frames
// (handtrack-generate --full-frames) by TrainSegmenter
// (handtrack/train/train_segmenter.h).
using SegmenterForest = Forest<DepthPairFeature, ClassHistogram>;
inline constexpr int kSegmenterArm = 0;
inline constexpr int kSegmenterHand = 1;

// How a segmenter is trained; the model file keeps pixels_per_frame and
// feature_radius with the forest.
struct SegmenterOptions {
  ForestOptions forest;          // trees, depth, candidates, seed, threads
  int pixels_per_frame = 200;    // foreground pixels sampled per frame
  float feature_radius = 0.15f;  // metres at unit focal length
  uint64_t seed = 1;             // pixel sampling

  std::string Validate() const;

  // Every field by name, for the options serializer (io/options_json.h):
  // calls v(name, self.field) for each, v(name, self.field, to_name,
  // from_name) for enums.
  template <typename Self, typename Visitor>
  static void Fields(Self& self, Visitor& v) {
    v("forest", self.forest);
    v("pixels_per_frame", self.pixels_per_frame);
    v("feature_radius", self.feature_radius);
    v("seed", self.seed);
  }
};

// Probability that pixel (x, y) of `frame` shows the hand rather than the
// arm (the frame's pixel must be foreground).
double HandProbability(const SegmenterForest& forest, const DepthImage& frame,
                       const CameraIntrinsics& camera, float z_bg, int x,
                       int y);
// The same for many foreground pixels of one frame.
std::vector<double> HandProbabilities(
    const SegmenterForest& forest, const DepthImage& frame,
    const CameraIntrinsics& camera, float z_bg,
    const std::vector<Eigen::Vector2i>& pixels);

}  // namespace handtrack
