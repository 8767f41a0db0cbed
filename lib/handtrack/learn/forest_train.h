#pragma once

// The decision-forest trainer (TrainForest). Only training code includes
// this header; the runtime evaluates trained models through the model types.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <vector>

#include "handtrack/learn/forest.h"
#include "handtrack/util/error.h"
#include "handtrack/util/logging.h"
#include "handtrack/util/parallel.h"
#include "handtrack/util/random.h"

namespace handtrack {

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

}  // namespace handtrack
