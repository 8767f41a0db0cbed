#include "handtrack/track/segmenter.h"

#include "handtrack/hand/skeleton.h"
#include "handtrack/util/error.h"
#include "handtrack/util/random.h"

namespace handtrack {

std::string SegmenterOptions::Validate() const {
  if (pixels_per_frame < 1) return "pixels_per_frame must be >= 1";
  if (!(feature_radius > 0)) return "feature_radius must be positive";
  return forest.Validate();
}

SegmenterForest TrainSegmenter(const std::vector<DepthImage>& frames,
                               const std::vector<LabelImage>& labels,
                               const CameraIntrinsics& camera, float z_bg,
                               const SegmenterOptions& options,
                               const ProgressFn& progress) {
  const std::string problem = options.Validate();
  HT_CHECK(problem.empty(), "segmenter options: ", problem);
  HT_CHECK(!frames.empty() && frames.size() == labels.size(),
           "segmenter training: need one label image per frame");
  PixelData data(&frames, std::vector<float>(frames.size(), float(camera.fx)),
                 z_bg);
  std::vector<int> targets;
  for (size_t f = 0; f < frames.size(); ++f) {
    HT_CHECK(frames[f].width() == camera.width &&
                 frames[f].height() == camera.height &&
                 labels[f].width() == camera.width &&
                 labels[f].height() == camera.height,
             "segmenter training: frame ", f, " does not match the camera");
    std::vector<PixelData::Pixel> foreground;
    for (int y = 0; y < camera.height; ++y) {
      for (int x = 0; x < camera.width; ++x) {
        if (frames[f](x, y) < z_bg && labels[f](x, y) != kLabelBackground) {
          foreground.push_back({int(f), x, y});
        }
      }
    }
    if (foreground.empty()) continue;
    Rng rng(options.seed, f);
    for (int k = 0; k < options.pixels_per_frame; ++k) {
      const auto& p = foreground[rng.UniformInt(int(foreground.size()))];
      data.Add(p);
      targets.push_back(labels[f](p.x, p.y) >= kLabelPalm ? kSegmenterHand
                                                          : kSegmenterArm);
    }
  }
  HT_CHECK(data.size() > 0, "segmenter training: no foreground pixels");
  const float radius = options.feature_radius;
  return TrainForest<DepthPairFeature, ClassHistogram>(
      data, options.forest, [] { return ClassHistogram(2); },
      [&](ClassHistogram& h, long i) { h.Add(targets[i]); },
      [radius](Rng& rng) { return DepthPairFeature::Random(radius, rng); },
      progress);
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
