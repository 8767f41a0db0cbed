#pragma once

// The decision-jungle trainer (TrainJungle). Only training code includes
// this header; the runtime evaluates trained models through the model types.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <vector>

#include "handtrack/learn/jungle.h"
#include "handtrack/util/error.h"
#include "handtrack/util/logging.h"
#include "handtrack/util/parallel.h"
#include "handtrack/util/random.h"

namespace handtrack {

namespace jungle_internal {

// The split and branch optimization of one jungle level (LSearch, Shotton
// et al. 2013): per splitting parent node a (feature, threshold) and a
// left / right child among at most `width` children, chosen to lower the
// children's total weighted impurity.
template <typename Feature, typename Stats, typename Data, typename MakeStats,
          typename AddTarget, typename RandomFeature>
class LevelSearch {
 public:
  LevelSearch(const Data& data, const JungleOptions& options,
              const MakeStats& make_stats, const AddTarget& add,
              const RandomFeature& random_feature, Rng& rng,
              const std::vector<std::vector<long>>& items,
              std::vector<int> parents)
      : data_(data),
        options_(options),
        make_stats_(make_stats),
        add_(add),
        random_feature_(random_feature),
        rng_(rng),
        items_(items),
        parents(std::move(parents)),
        np_(int(this->parents.size())),
        width_(std::min<int>(options.max_width, 2 * np_)),
        feature(np_),
        threshold(np_),
        left(np_),
        right(np_),
        s_left_(np_, make_stats()),
        s_right_(np_, make_stats()),
        child_(width_, make_stats()) {}

  // Initial splits, each parent's best own split (as in a tree), and
  // children 2k, 2k + 1 modulo the width; then lsearch_iterations of split
  // and branch steps, until neither changes anything.
  void Run() {
    InitialSplits();
    RebuildChildren();
    for (int it = 0; it < options_.lsearch_iterations; ++it) {
      const bool split = SplitStep();
      if (!(BranchStep() || split)) break;
    }
  }

  int width() const { return width_; }

 private:
  static double CostOf(const Stats& s) { return s.Count() * s.Impurity(); }

  void SplitStats(int k, const Feature& f, float t, Stats* l, Stats* r) const {
    *l = make_stats_();
    *r = make_stats_();
    for (long i : items_[parents[k]]) {
      add_(data_.Response(f, i) < t ? *l : *r, i);
    }
  }

  void DrawSplit(int k, Feature* f, float* t) {
    const auto& its = items_[parents[k]];
    *f = random_feature_(rng_);
    *t = data_.Response(*f, its[rng_.UniformInt(int(its.size()))]);
  }

  void InitialSplits() {
    for (int k = 0; k < np_; ++k) {
      double best = -1.0;
      for (int c = 0; c < options_.candidate_features; ++c) {
        Feature f;
        float t;
        DrawSplit(k, &f, &t);
        Stats l, r;
        SplitStats(k, f, t, &l, &r);
        if (l.Count() == 0 || r.Count() == 0) continue;
        const double cost = l.Count() * l.Impurity() + r.Count() * r.Impurity();
        if (best < 0 || cost < best) {
          best = cost;
          feature[k] = f;
          threshold[k] = t;
          s_left_[k] = l;
          s_right_[k] = r;
        }
      }
      if (best < 0) {  // no separating split: route everything left
        feature[k] = random_feature_(rng_);
        threshold[k] = 1e30f;
        SplitStats(k, feature[k], threshold[k], &s_left_[k], &s_right_[k]);
      }
      left[k] = (2 * k) % width_;
      right[k] = (2 * k + 1) % width_;
    }
  }

  void RebuildChildren() {
    child_.assign(width_, make_stats_());
    for (int k = 0; k < np_; ++k) {
      child_[left[k]].Merge(s_left_[k]);
      child_[right[k]].Merge(s_right_[k]);
    }
  }

  // New (feature, threshold) per parent, children fixed. True if any
  // parent changed.
  bool SplitStep() {
    bool changed = false;
    for (int k = 0; k < np_; ++k) {
      Stats base_l = child_[left[k]], base_r = child_[right[k]];
      base_l.Merge(s_left_[k], -1.0);
      if (left[k] == right[k]) {
        base_l.Merge(s_right_[k], -1.0);
      } else {
        base_r.Merge(s_right_[k], -1.0);
      }
      auto total = [&](const Stats& l, const Stats& r) {
        if (left[k] == right[k]) {
          Stats merged = base_l;
          merged.Merge(l);
          merged.Merge(r);
          return CostOf(merged);
        }
        Stats a = base_l, b = base_r;
        a.Merge(l);
        b.Merge(r);
        return CostOf(a) + CostOf(b);
      };
      double best = total(s_left_[k], s_right_[k]);
      for (int c = 0; c < options_.candidate_features; ++c) {
        Feature f;
        float t;
        DrawSplit(k, &f, &t);
        Stats l, r;
        SplitStats(k, f, t, &l, &r);
        const double cost = total(l, r);
        if (cost < best - 1e-9) {
          best = cost;
          feature[k] = f;
          threshold[k] = t;
          s_left_[k] = l;
          s_right_[k] = r;
          changed = true;
        }
      }
      RebuildChildren();
    }
    return changed;
  }

  // Moves each parent's left / right edge to the child that lowers the
  // total cost most. True if any edge moved.
  bool BranchStep() {
    bool changed = false;
    for (int k = 0; k < np_; ++k) {
      for (int side = 0; side < 2; ++side) {
        int& target = side == 0 ? left[k] : right[k];
        const Stats& part = side == 0 ? s_left_[k] : s_right_[k];
        Stats without = child_[target];
        without.Merge(part, -1.0);
        const double base = CostOf(without) - CostOf(child_[target]);
        int best_child = target;
        double best = 0.0;
        for (int j = 0; j < width_; ++j) {
          if (j == target) continue;
          Stats with = child_[j];
          with.Merge(part);
          const double delta = base + CostOf(with) - CostOf(child_[j]);
          if (delta < best - 1e-9) {
            best = delta;
            best_child = j;
          }
        }
        if (best_child != target) {
          child_[target].Merge(part, -1.0);
          child_[best_child].Merge(part);
          target = best_child;
          changed = true;
        }
      }
    }
    return changed;
  }

  const Data& data_;
  const JungleOptions& options_;
  const MakeStats& make_stats_;
  const AddTarget& add_;
  const RandomFeature& random_feature_;
  Rng& rng_;
  const std::vector<std::vector<long>>& items_;

 public:
  // The result, per parent: split and children.
  std::vector<int> parents;

 private:
  const int np_, width_;

 public:
  std::vector<Feature> feature;
  std::vector<float> threshold;
  std::vector<int> left, right;

 private:
  std::vector<Stats> s_left_, s_right_, child_;
};

}  // namespace jungle_internal

// Trains a jungle; the interface is TrainForest's, and Stats must also
// provide Merge(other, sign).
template <typename Feature, typename Stats, typename Data, typename MakeStats,
          typename AddTarget, typename RandomFeature>
Jungle<Feature, Stats> TrainJungle(const Data& data,
                                   const JungleOptions& options,
                                   const MakeStats& make_stats,
                                   const AddTarget& add,
                                   const RandomFeature& random_feature,
                                   const ProgressFn& progress = nullptr) {
  const std::string problem = options.Validate();
  HT_CHECK(problem.empty(), "jungle options: ", problem);
  HT_CHECK(data.size() > 0, "jungle training: no training data");
  Jungle<Feature, Stats> jungle(options.num_dags);
  // Progress in levels: each DAG counts max_depth, and one that stops early
  // reports its remaining levels at its end.
  std::atomic<long> levels_done{0};
  const long total_levels = long(options.num_dags) * options.max_depth;
  auto report = [&](long n) {
    const long done = levels_done += n;
    if (progress && n > 0) progress(done, total_levels);
  };
  using Search = jungle_internal::LevelSearch<Feature, Stats, Data, MakeStats,
                                              AddTarget, RandomFeature>;
  ParallelFor(0, options.num_dags, options.num_threads, [&](long g, int) {
    Rng rng(options.seed, uint64_t(g));
    using Dag = DecisionDag<Feature, Stats>;
    Dag& dag = jungle[g];
    std::vector<std::vector<long>> items(1);  // per node of the level
    items[0].resize(data.size());
    for (long i = 0; i < data.size(); ++i) items[0][i] = i;
    dag.levels.emplace_back(1);
    dag.levels[0][0].stats = make_stats();
    for (long i : items[0]) add(dag.levels[0][0].stats, i);

    int depth = 0;
    for (; depth < options.max_depth; ++depth) {
      auto& level = dag.levels.back();
      std::vector<int> parents;  // nodes that split
      for (int p = 0; p < int(level.size()); ++p) {
        if (long(items[p].size()) >= options.min_samples_split &&
            level[p].stats.Impurity() > 0.0) {
          parents.push_back(p);
        }
      }
      if (parents.empty()) break;
      Search search(data, options, make_stats, add, random_feature, rng, items,
                    std::move(parents));
      search.Run();
      const int np = int(search.parents.size());
      // Keep only children some parent uses, in first-use order.
      std::vector<int> remap(search.width(), -1);
      int used = 0;
      for (int k = 0; k < np; ++k) {
        for (int* c : {&search.left[k], &search.right[k]}) {
          if (remap[*c] < 0) remap[*c] = used++;
          *c = remap[*c];
        }
      }
      std::vector<typename Dag::Node> next(used);
      std::vector<std::vector<long>> next_items(used);
      for (int k = 0; k < np; ++k) {
        auto& node = level[search.parents[k]];
        node.feature = search.feature[k];
        node.threshold = search.threshold[k];
        node.left = search.left[k];
        node.right = search.right[k];
        for (long i : items[search.parents[k]]) {
          next_items[data.Response(node.feature, i) < node.threshold
                         ? node.left
                         : node.right]
              .push_back(i);
        }
      }
      for (int c = 0; c < used; ++c) {
        next[c].stats = make_stats();
        for (long i : next_items[c]) add(next[c].stats, i);
      }
      dag.levels.push_back(std::move(next));
      items = std::move(next_items);
      report(1);
    }
    report(options.max_depth - depth);
  });
  return jungle;
}

}  // namespace handtrack
