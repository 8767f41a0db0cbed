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
      const int num_nodes = int(level.size());
      std::vector<int> parents;  // nodes that split
      for (int p = 0; p < num_nodes; ++p) {
        if (long(items[p].size()) >= options.min_samples_split &&
            level[p].stats.Impurity() > 0.0) {
          parents.push_back(p);
        }
      }
      if (parents.empty()) break;
      const int width =
          std::min<int>(options.max_width, 2 * int(parents.size()));
      const int np = int(parents.size());
      // Per parent: split, child assignment, and its left / right stats.
      std::vector<Feature> feature(np);
      std::vector<float> threshold(np);
      std::vector<int> left(np), right(np);
      std::vector<Stats> s_left(np, make_stats()), s_right(np, make_stats());
      auto split_stats = [&](int k, const Feature& f, float t, Stats* l,
                             Stats* r) {
        *l = make_stats();
        *r = make_stats();
        for (long i : items[parents[k]]) {
          add(data.Response(f, i) < t ? *l : *r, i);
        }
      };
      auto draw_split = [&](int k, Feature* f, float* t) {
        const auto& its = items[parents[k]];
        *f = random_feature(rng);
        *t = data.Response(*f, its[rng.UniformInt(int(its.size()))]);
      };
      // Initial splits: each parent's best own split (as in a tree), and
      // children 2k, 2k + 1 modulo the width.
      for (int k = 0; k < np; ++k) {
        double best = -1.0;
        for (int c = 0; c < options.candidate_features; ++c) {
          Feature f;
          float t;
          draw_split(k, &f, &t);
          Stats l, r;
          split_stats(k, f, t, &l, &r);
          if (l.Count() == 0 || r.Count() == 0) continue;
          const double cost =
              l.Count() * l.Impurity() + r.Count() * r.Impurity();
          if (best < 0 || cost < best) {
            best = cost;
            feature[k] = f;
            threshold[k] = t;
            s_left[k] = l;
            s_right[k] = r;
          }
        }
        if (best < 0) {  // no separating split: route everything left
          feature[k] = random_feature(rng);
          threshold[k] = 1e30f;
          split_stats(k, feature[k], threshold[k], &s_left[k], &s_right[k]);
        }
        left[k] = (2 * k) % width;
        right[k] = (2 * k + 1) % width;
      }
      std::vector<Stats> child(width, make_stats());
      auto rebuild_children = [&] {
        child.assign(width, make_stats());
        for (int k = 0; k < np; ++k) {
          child[left[k]].Merge(s_left[k]);
          child[right[k]].Merge(s_right[k]);
        }
      };
      rebuild_children();
      auto cost_of = [](const Stats& s) { return s.Count() * s.Impurity(); };
      for (int it = 0; it < options.lsearch_iterations; ++it) {
        bool changed = false;
        // Split step: new (feature, threshold) per parent, children fixed.
        for (int k = 0; k < np; ++k) {
          Stats base_l = child[left[k]], base_r = child[right[k]];
          base_l.Merge(s_left[k], -1.0);
          if (left[k] == right[k]) {
            base_l.Merge(s_right[k], -1.0);
          } else {
            base_r.Merge(s_right[k], -1.0);
          }
          auto total = [&](const Stats& l, const Stats& r) {
            if (left[k] == right[k]) {
              Stats merged = base_l;
              merged.Merge(l);
              merged.Merge(r);
              return cost_of(merged);
            }
            Stats a = base_l, b = base_r;
            a.Merge(l);
            b.Merge(r);
            return cost_of(a) + cost_of(b);
          };
          double best = total(s_left[k], s_right[k]);
          for (int c = 0; c < options.candidate_features; ++c) {
            Feature f;
            float t;
            draw_split(k, &f, &t);
            Stats l, r;
            split_stats(k, f, t, &l, &r);
            const double cost = total(l, r);
            if (cost < best - 1e-9) {
              best = cost;
              feature[k] = f;
              threshold[k] = t;
              s_left[k] = l;
              s_right[k] = r;
              changed = true;
            }
          }
          rebuild_children();
        }
        // Branch step: move each parent's left / right edge to the child
        // that lowers the total cost most.
        for (int k = 0; k < np; ++k) {
          for (int side = 0; side < 2; ++side) {
            int& target = side == 0 ? left[k] : right[k];
            const Stats& part = side == 0 ? s_left[k] : s_right[k];
            Stats without = child[target];
            without.Merge(part, -1.0);
            const double base = cost_of(without) - cost_of(child[target]);
            int best_child = target;
            double best = 0.0;
            for (int j = 0; j < width; ++j) {
              if (j == target) continue;
              Stats with = child[j];
              with.Merge(part);
              const double delta = base + cost_of(with) - cost_of(child[j]);
              if (delta < best - 1e-9) {
                best = delta;
                best_child = j;
              }
            }
            if (best_child != target) {
              child[target].Merge(part, -1.0);
              child[best_child].Merge(part);
              target = best_child;
              changed = true;
            }
          }
        }
        if (!changed) break;
      }
      // Keep only children some parent uses, in first-use order.
      std::vector<int> remap(width, -1);
      int used = 0;
      for (int k = 0; k < np; ++k) {
        for (int* c : {&left[k], &right[k]}) {
          if (remap[*c] < 0) remap[*c] = used++;
          *c = remap[*c];
        }
      }
      std::vector<typename Dag::Node> next(used);
      std::vector<std::vector<long>> next_items(used);
      for (int k = 0; k < np; ++k) {
        auto& node = level[parents[k]];
        node.feature = feature[k];
        node.threshold = threshold[k];
        node.left = left[k];
        node.right = right[k];
        for (long i : items[parents[k]]) {
          next_items[data.Response(feature[k], i) < threshold[k] ? left[k]
                                                                 : right[k]]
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
