#pragma once

#include <algorithm>
#include <numeric>
#include <string>
#include <vector>

#include "handtrack/image/image.h"
#include "handtrack/learn/depth_feature.h"
#include "handtrack/learn/forest.h"
#include "handtrack/learn/jungle.h"
#include "handtrack/learn/regression_stats.h"

namespace handtrack {

class Rng;

// The per-pixel predictors of the reinitializer and what they share: how
// pixels are sampled, leaf averaging and the compact-storage size.

// Pixel sampling of the per-pixel predictors.
struct PixelSampling {
  int train_pixels = 64;         // random foreground pixels per training image
  int test_pixels = 64;          // per RoI at inference
  float feature_radius = 0.12f;  // offsets within +-radius metres
  std::string Validate() const;

  // Every field by name, for the options serializer (io/options_json.h):
  // calls v(name, self.field) for each, v(name, self.field, to_name,
  // from_name) for enums.
  template <typename Self, typename Visitor>
  static void Fields(Self& self, Visitor& v) {
    v("train_pixels", self.train_pixels);
    v("test_pixels", self.test_pixels);
    v("feature_radius", self.feature_radius);
  }
};

// Random foreground pixels of `roi` (with replacement; none if the RoI
// has no foreground).
std::vector<PixelData::Pixel> SampleForegroundPixels(const DepthImage& roi,
                                                     int image, int count,
                                                     float z_bg, Rng& rng);

using PixelClassJungle = Jungle<DepthPairFeature, ClassHistogram>;
using PixelClassForest = Forest<DepthPairFeature, ClassHistogram>;
using RotationJungle = Jungle<DepthPairFeature, QuaternionStats>;
using OffsetJungle = Jungle<DepthPairFeature, VectorStats<3>>;

// Adds the normalized leaf histograms of every member of a per-pixel model
// for pixel item i to `sum`.
template <typename Model>
void AccumulateLeaves(const Model& model, const PixelData& data, long i,
                      std::vector<double>* sum) {
  for (const auto& member : model) {
    const ClassHistogram& h = member.Leaf(data, i);
    if (h.total <= 0) continue;
    for (size_t c = 0; c < h.counts.size(); ++c) {
      (*sum)[c] += h.counts[c] / h.total;
    }
  }
}

// Scales `p` to sum to 1; all zeros become the uniform distribution.
inline void NormalizeDistribution(std::vector<double>* p) {
  const double total = std::accumulate(p->begin(), p->end(), 0.0);
  if (total > 0) {
    for (double& v : *p) v /= total;
  } else {
    std::fill(p->begin(), p->end(), 1.0 / double(p->size()));
  }
}

template <typename Model>
int MaxDagWidth(const Model& jungle) {
  int width = 0;
  for (const auto& dag : jungle) {
    for (const auto& level : dag.levels)
      width = std::max(width, int(level.size()));
  }
  return width;
}

template <typename Model>
int MaxDagDepth(const Model& jungle) {
  int depth = 0;
  for (const auto& dag : jungle)
    depth = std::max(depth, int(dag.levels.size()) - 1);
  return depth;
}

// Bytes of a compact (float32) model: a row per node with its feature,
// threshold and children, plus the statistics of leaves.
template <typename Nodes>
size_t CompactNodeBytes(const Nodes& nodes, int stats_width) {
  size_t bytes = 0;
  for (const auto& node : nodes) {
    bytes += (3 + 4) * sizeof(float);
    if (node.left < 0) bytes += size_t(stats_width) * sizeof(float);
  }
  return bytes;
}

template <typename Feature, typename Stats>
size_t JungleBytes(const Jungle<Feature, Stats>& jungle, int stats_width) {
  size_t bytes = 0;
  for (const auto& dag : jungle) {
    for (const auto& level : dag.levels) {
      bytes += CompactNodeBytes(level, stats_width);
    }
  }
  return bytes;
}

}  // namespace handtrack
