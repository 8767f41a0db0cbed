#include "handtrack/eval/segmenter_eval.h"

#include <algorithm>

#include "handtrack/hand/skeleton.h"
#include "handtrack/util/error.h"
#include "handtrack/util/parallel.h"

namespace handtrack {

SegmenterEvalResult EvaluateSegmenter(const SegmenterForest& segmenter,
                                      const TrainingSetReader& reader,
                                      const SegmenterEvalOptions& options) {
  const TrainingSetInfo& info = reader.info();
  if (!info.full_frames) {
    HT_THROW(
        "the training set has no full frames (generate it with "
        "--full-frames)");
  }
  const long count =
      options.count >= 0 ? std::min(options.count, info.count) : info.count;
  const int stride = std::max(1, options.stride);
  std::vector<long> hits(2 * count, 0), totals(2 * count, 0);
  for (long b = 0; b < count; b += 64) {
    const auto samples = reader.Read(b, std::min(64L, count - b));
    ParallelFor(0, long(samples.size()), options.threads, [&](long k, int) {
      const auto& s = samples[k];
      const long f = b + k;
      std::vector<Eigen::Vector2i> pixels;
      std::vector<int> truth;
      for (int y = 0; y < s.frame_depth.height(); y += stride) {
        for (int x = 0; x < s.frame_depth.width(); x += stride) {
          const uint8_t l = s.frame_labels(x, y);
          if (s.frame_depth(x, y) >= info.background_depth ||
              l == kLabelBackground) {
            continue;
          }
          pixels.emplace_back(x, y);
          truth.push_back(l >= kLabelPalm ? 1 : 0);
        }
      }
      const std::vector<double> p = HandProbabilities(
          segmenter, s.frame_depth, info.camera, info.background_depth, pixels);
      for (size_t i = 0; i < p.size(); ++i) {
        hits[2 * f + truth[i]] += int(p[i] > 0.5) == truth[i];
        ++totals[2 * f + truth[i]];
      }
    });
  }
  SegmenterEvalResult r;
  r.frames = count;
  for (long f = 0; f < count; ++f) {
    for (int c = 0; c < 2; ++c) {
      r.correct[c] += hits[2 * f + c];
      r.total[c] += totals[2 * f + c];
    }
  }
  return r;
}

}  // namespace handtrack
