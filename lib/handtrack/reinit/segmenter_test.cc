#include "handtrack/reinit/segmenter.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "handtrack/dataset/test_data.h"
#include "handtrack/hand/skeleton.h"
#include "handtrack/train/train_segmenter.h"

namespace handtrack {
namespace {

constexpr float kBg = 10.0f;

void Frames(long begin, long end, std::vector<DepthImage>* frames,
            std::vector<LabelImage>* labels) {
  const GeneratorInputs in = TestGeneratorInputs(0, true);
  // Near-frontal views keep the data a unit test can afford informative.
  GeneratorOptions o = SmallTestOptions(true);
  o.full_frames = true;
  GenerateSamples(in, o, begin, end,
                  [&](long, const std::vector<TrainingSample>& samples) {
                    for (const auto& t : samples) {
                      frames->push_back(t.frame_depth);
                      labels->push_back(t.frame_labels);
                    }
                  });
}

TEST(Segmenter, SeparatesHandFromArmOnHeldOutFrames) {
  std::vector<DepthImage> train, test;
  std::vector<LabelImage> train_labels, test_labels;
  Frames(0, 100, &train, &train_labels);
  Frames(500, 520, &test, &test_labels);
  const CameraIntrinsics camera = ResolveCamera("kinect_v2");
  SegmenterOptions options;
  options.forest.num_trees = 3;
  options.forest.max_depth = 12;
  const SegmenterForest forest =
      TrainSegmenter(train, train_labels, camera, kBg, options);
  long correct = 0, total = 0, hand = 0;
  for (size_t f = 0; f < test.size(); ++f) {
    for (int y = 0; y < camera.height; y += 3) {
      for (int x = 0; x < camera.width; x += 3) {
        const uint8_t l = test_labels[f](x, y);
        if (test[f](x, y) >= kBg || l == kLabelBackground) continue;
        const bool is_hand = l >= kLabelPalm;
        const bool said_hand =
            HandProbability(forest, test[f], camera, kBg, x, y) > 0.5;
        correct += is_hand == said_hand;
        hand += is_hand;
        ++total;
      }
    }
  }
  const double accuracy = double(correct) / total;
  const double share = double(hand) / total;
  const double chance = std::max(share, 1.0 - share);
  std::printf("hand/arm accuracy %.3f (majority %.3f) on %ld pixels\n",
              accuracy, chance, total);
  EXPECT_GT(accuracy, chance + 0.25);
}

}  // namespace
}  // namespace handtrack
