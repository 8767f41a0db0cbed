#pragma once

#include "handtrack/dataset/training_set.h"
#include "handtrack/reinit/segmenter.h"

namespace handtrack {

struct SegmenterEvalOptions {
  long count = -1;  // frames evaluated from the start (-1 = all)
  int stride = 2;   // every stride-th pixel in x and y
  int threads = 0;  // workers (0 = all cores)
};

// Foreground pixels (neither background depth nor background label) of
// the evaluated frames, per class (0 arm, 1 hand: palm and above), and how
// many of them the segmenter labels correctly (hand probability > 0.5).
struct SegmenterEvalResult {
  long frames = 0;
  long correct[2] = {0, 0};
  long total[2] = {0, 0};
};

// Evaluates `segmenter` on the full frames of `reader`'s set; throws when
// the set has none (made without --full-frames).
SegmenterEvalResult EvaluateSegmenter(const SegmenterForest& segmenter,
                                      const TrainingSetReader& reader,
                                      const SegmenterEvalOptions& options);

}  // namespace handtrack
