#pragma once

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "handtrack/util/error.h"
#include "handtrack/util/logging.h"
#include "handtrack/util/parallel.h"
#include "handtrack/util/random.h"

namespace handtrack {

// Options of randomized decision forest training (Breiman; Criminisi and
// Shotton's formulation): each split node keeps the best of
// `candidate_features` random features x `candidate_thresholds` thresholds
// by the statistics' gain.
struct ForestOptions {
  int num_trees = 3;
  int max_depth = 16;
  int min_samples_split = 20;  // nodes with fewer samples become leaves
  int candidate_features = 64;
  int candidate_thresholds = 8;
  uint64_t seed = 1;    // tree t is trained from (seed, t)
  int num_threads = 0;  // trees train in parallel; 0 = all cores

  std::string Validate() const;

  // Every field by name, for the options serializer (io/options_json.h):
  // calls v(name, self.field) for each, v(name, self.field, to_name,
  // from_name) for enums.
  template <typename Self, typename Visitor>
  static void Fields(Self& self, Visitor& v) {
    v("num_trees", self.num_trees);
    v("max_depth", self.max_depth);
    v("min_samples_split", self.min_samples_split);
    v("candidate_features", self.candidate_features);
    v("candidate_thresholds", self.candidate_thresholds);
    v("seed", self.seed);
    v("num_threads", self.num_threads);
  }
};

// One binary tree: split nodes test response(feature) < threshold.
template <typename Feature, typename Stats>
struct DecisionTree {
  struct Node {
    Feature feature;
    float threshold = 0.0f;
    int left = -1, right = -1;  // -1: leaf
    Stats stats;                // training statistics (the leaf's prediction)
  };
  std::vector<Node> nodes;  // nodes[0] is the root

  // The leaf reached by data item i.
  template <typename Data>
  const Stats& Leaf(const Data& data, long i) const {
    int n = 0;
    while (nodes[n].left >= 0) {
      n = data.Response(nodes[n].feature, i) < nodes[n].threshold
              ? nodes[n].left
              : nodes[n].right;
    }
    return nodes[n].stats;
  }
  int Depth() const;
};

template <typename Feature, typename Stats>
using Forest = std::vector<DecisionTree<Feature, Stats>>;

template <typename Feature, typename Stats>
int DecisionTree<Feature, Stats>::Depth() const {
  std::vector<std::pair<int, int>> stack = {{0, 0}};
  int depth = 0;
  while (!stack.empty()) {
    const auto [n, d] = stack.back();
    stack.pop_back();
    depth = std::max(depth, d);
    if (nodes[n].left >= 0) {
      stack.push_back({nodes[n].left, d + 1});
      stack.push_back({nodes[n].right, d + 1});
    }
  }
  return depth;
}

// Class histogram statistics (classification; Shannon entropy impurity).
struct ClassHistogram {
  std::vector<double> counts;
  double total = 0.0;

  explicit ClassHistogram(int num_classes = 0) : counts(num_classes, 0.0) {}
  void Add(int label, double weight = 1.0) {
    counts[label] += weight;
    total += weight;
  }
  double Count() const { return total; }
  double Impurity() const {
    double h = 0.0;
    for (double c : counts) {
      if (c > 0) h -= (c / total) * std::log2(c / total);
    }
    return h;
  }
  double Probability(int label) const {
    return total > 0 ? counts[label] / total : 0.0;
  }
  // Adds (sign = +1) or removes (sign = -1) another histogram.
  void Merge(const ClassHistogram& other, double sign = 1.0) {
    for (size_t c = 0; c < counts.size(); ++c)
      counts[c] += sign * other.counts[c];
    total += sign * other.total;
  }
};

}  // namespace handtrack
