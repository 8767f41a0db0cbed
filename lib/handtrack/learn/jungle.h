#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "handtrack/learn/forest.h"
#include "handtrack/util/error.h"
#include "handtrack/util/logging.h"
#include "handtrack/util/parallel.h"
#include "handtrack/util/random.h"

namespace handtrack {

// Decision jungles (Shotton et al., "Decision Jungles", NIPS 2013):
// rooted DAGs grown level by level with at most `max_width` nodes per level,
// so that nodes can share children and memory grows linearly with depth.
// Each level's splits and child assignments are optimized jointly (LSearch)
// to minimize the children's total weighted impurity.
struct JungleOptions {
  int num_dags = 3;
  int max_width = 256;
  int max_depth = 20;
  int min_samples_split = 20;
  int candidate_features = 32;  // per split-optimization step and node
  int candidate_thresholds = 4;
  int lsearch_iterations = 3;  // alternations of split / branch steps
  uint64_t seed = 1;
  int num_threads = 0;  // DAGs train in parallel

  std::string Validate() const {
    if (num_dags < 1 || max_width < 1 || max_depth < 0) {
      return "num_dags and max_width must be >= 1, max_depth >= 0";
    }
    if (min_samples_split < 2) return "min_samples_split must be >= 2";
    if (candidate_features < 1 || candidate_thresholds < 1 ||
        lsearch_iterations < 0) {
      return "candidate counts must be >= 1, lsearch_iterations >= 0";
    }
    if (num_threads < 0) return "num_threads must be >= 0";
    return "";
  }

  // Every field by name, for the options serializer (io/options_json.h):
  // calls v(name, self.field) for each, v(name, self.field, to_name,
  // from_name) for enums.
  template <typename Self, typename Visitor>
  static void Fields(Self& self, Visitor& v) {
    v("num_dags", self.num_dags);
    v("max_width", self.max_width);
    v("max_depth", self.max_depth);
    v("min_samples_split", self.min_samples_split);
    v("candidate_features", self.candidate_features);
    v("candidate_thresholds", self.candidate_thresholds);
    v("lsearch_iterations", self.lsearch_iterations);
    v("seed", self.seed);
    v("num_threads", self.num_threads);
  }
};

template <typename Feature, typename Stats>
struct DecisionDag {
  struct Node {
    Feature feature;
    float threshold = 0.0f;
    int left = -1, right = -1;  // indices into the next level; -1: leaf
    Stats stats;
  };
  std::vector<std::vector<Node>> levels;  // levels[0] holds the root

  template <typename Data>
  const Stats& Leaf(const Data& data, long i) const {
    int level = 0, n = 0;
    while (levels[level][n].left >= 0) {
      const Node& node = levels[level][n];
      n = data.Response(node.feature, i) < node.threshold ? node.left
                                                          : node.right;
      ++level;
    }
    return levels[level][n].stats;
  }
  long NumNodes() const {
    long n = 0;
    for (const auto& l : levels) n += long(l.size());
    return n;
  }
};

template <typename Feature, typename Stats>
using Jungle = std::vector<DecisionDag<Feature, Stats>>;

}  // namespace handtrack
