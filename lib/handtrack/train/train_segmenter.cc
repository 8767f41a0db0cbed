#include "handtrack/train/train_segmenter.h"

#include "handtrack/hand/skeleton.h"
#include "handtrack/learn/forest_train.h"
#include "handtrack/util/error.h"
#include "handtrack/util/random.h"

namespace handtrack {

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

}  // namespace handtrack
