#include "handtrack/reinit/segmenter.h"

#include "handtrack/util/error.h"

namespace handtrack {

std::string SegmenterOptions::Validate() const {
  if (pixels_per_frame < 1) return "pixels_per_frame must be >= 1";
  if (!(feature_radius > 0)) return "feature_radius must be positive";
  return forest.Validate();
}

double HandProbability(const SegmenterForest& forest, const DepthImage& frame,
                       const CameraIntrinsics& camera, float z_bg, int x,
                       int y) {
  return HandProbabilities(forest, frame, camera, z_bg, {{x, y}})[0];
}

std::vector<double> HandProbabilities(
    const SegmenterForest& forest, const DepthImage& frame,
    const CameraIntrinsics& camera, float z_bg,
    const std::vector<Eigen::Vector2i>& pixels) {
  const std::vector<DepthImage> one = {frame};
  PixelData data(&one, {float(camera.fx)}, z_bg);
  for (const auto& p : pixels) {
    HT_CHECK(p.x() >= 0 && p.y() >= 0 && p.x() < frame.width() &&
                 p.y() < frame.height() && frame(p.x(), p.y()) < z_bg,
             "HandProbability: pixel (", p.x(), ", ", p.y(),
             ") is not foreground");
    data.Add({0, p.x(), p.y()});
  }
  std::vector<double> out(pixels.size(), 0.0);
  for (long i = 0; i < data.size(); ++i) {
    for (const auto& tree : forest) {
      out[i] += tree.Leaf(data, i).Probability(kSegmenterHand);
    }
    out[i] /= double(forest.size());
  }
  return out;
}

}  // namespace handtrack
