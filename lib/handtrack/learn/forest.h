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

// Trains a forest. `Data` provides size() and Response(feature, i);
// `make_stats()` returns empty statistics and `add(stats, i)` adds item i's
// target; Stats provides Count(), Impurity() (lower is purer) and Merge().
// `random_feature(rng)` draws a candidate feature. Deterministic for a seed
// whatever the thread count: every tree has its own random stream.
template <typename Feature, typename Stats, typename Data, typename MakeStats,
          typename AddTarget, typename RandomFeature>
Forest<Feature, Stats> TrainForest(const Data& data,
                                   const ForestOptions& options,
                                   const MakeStats& make_stats,
                                   const AddTarget& add,
                                   const RandomFeature& random_feature,
                                   const ProgressFn& progress = nullptr) {
  const std::string problem = options.Validate();
  HT_CHECK(problem.empty(), "forest options: ", problem);
  HT_CHECK(data.size() > 0, "forest training: no training data");
  Forest<Feature, Stats> forest(options.num_trees);
  // Progress in training items settled in leaves, over all trees.
  std::atomic<long> settled{0};
  const long total = long(options.num_trees) * data.size();
  auto settle = [&](long n) {
    const long done = settled += n;
    if (progress) progress(done, total);
  };
  ParallelFor(0, options.num_trees, options.num_threads, [&](long t, int) {
    Rng rng(options.seed, uint64_t(t));
    using Tree = DecisionTree<Feature, Stats>;
    Tree& tree = forest[t];
    std::vector<long> items(data.size());
    for (long i = 0; i < data.size(); ++i) items[i] = i;
    struct Task {
      int node;
      long begin, end;
      int depth;
    };
    tree.nodes.emplace_back();
    std::vector<Task> stack = {{0, 0, long(items.size()), 0}};
    std::vector<float> responses;
    while (!stack.empty()) {
      const Task task = stack.back();
      stack.pop_back();
      Stats all = make_stats();
      for (long k = task.begin; k < task.end; ++k) add(all, items[k]);
      tree.nodes[task.node].stats = all;
      const long n = task.end - task.begin;
      if (task.depth >= options.max_depth || n < options.min_samples_split ||
          all.Impurity() <= 0.0) {
        settle(n);
        continue;
      }
      double best_gain = 0.0;
      Feature best_feature{};
      float best_threshold = 0.0f;
      responses.resize(n);
      for (int c = 0; c < options.candidate_features; ++c) {
        const Feature f = random_feature(rng);
        for (long k = 0; k < n; ++k) {
          responses[k] = data.Response(f, items[task.begin + k]);
        }
        for (int h = 0; h < options.candidate_thresholds; ++h) {
          const float threshold = responses[rng.UniformInt(int(n))];
          Stats left = make_stats(), right = make_stats();
          for (long k = 0; k < n; ++k) {
            add(responses[k] < threshold ? left : right, items[task.begin + k]);
          }
          if (left.Count() == 0 || right.Count() == 0) continue;
          const double gain =
              all.Impurity() - (left.Count() * left.Impurity() +
                                right.Count() * right.Impurity()) /
                                   double(n);
          if (gain > best_gain) {
            best_gain = gain;
            best_feature = f;
            best_threshold = threshold;
          }
        }
      }
      if (best_gain <= 0.0) {
        settle(n);
        continue;
      }
      // Partition the node's items in place (stable: keeps determinism).
      std::vector<long> left_items, right_items;
      for (long k = task.begin; k < task.end; ++k) {
        (data.Response(best_feature, items[k]) < best_threshold ? left_items
                                                                : right_items)
            .push_back(items[k]);
      }
      std::copy(left_items.begin(), left_items.end(),
                items.begin() + task.begin);
      std::copy(right_items.begin(), right_items.end(),
                items.begin() + task.begin + long(left_items.size()));
      const int left = int(tree.nodes.size());
      tree.nodes.emplace_back();
      tree.nodes.emplace_back();
      auto& node = tree.nodes[task.node];
      node.feature = best_feature;
      node.threshold = best_threshold;
      node.left = left;
      node.right = left + 1;
      const long mid = task.begin + long(left_items.size());
      stack.push_back({left + 1, mid, task.end, task.depth + 1});
      stack.push_back({left, task.begin, mid, task.depth + 1});
    }
  });
  return forest;
}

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
