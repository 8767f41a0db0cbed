#pragma once

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "handtrack/learn/depth_feature.h"
#include "handtrack/learn/forest.h"
#include "handtrack/learn/jungle.h"
#include "handtrack/learn/regression_stats.h"

namespace handtrack {

// Field-by-field packing of features and statistics into rows of doubles,
// for model files. Each packable type names itself (stored and checked on
// load) and packs to a fixed width per model.
template <typename T>
struct Packing;

template <>
struct Packing<DepthPairFeature> {
  static std::string Name() { return "depth_pair"; }
  static int Width(const DepthPairFeature&) { return 4; }
  static void Pack(const DepthPairFeature& f, double* out) {
    out[0] = f.ux, out[1] = f.uy, out[2] = f.vx, out[3] = f.vy;
  }
  static DepthPairFeature Unpack(const double* in, int) {
    return {float(in[0]), float(in[1]), float(in[2]), float(in[3])};
  }
};

template <>
struct Packing<ClassHistogram> {
  static std::string Name() { return "class_histogram"; }
  static int Width(const ClassHistogram& h) { return int(h.counts.size()); }
  static void Pack(const ClassHistogram& h, double* out) {
    for (size_t c = 0; c < h.counts.size(); ++c) out[c] = h.counts[c];
  }
  static ClassHistogram Unpack(const double* in, int width) {
    ClassHistogram h(width);
    for (int c = 0; c < width; ++c) h.Add(c, in[c]);
    return h;
  }
};

template <int D>
struct Packing<VectorStats<D>> {
  static std::string Name() { return "vector_stats_" + std::to_string(D); }
  static int Width(const VectorStats<D>&) { return D + 2; }
  static void Pack(const VectorStats<D>& s, double* out) {
    for (int k = 0; k < D; ++k) out[k] = s.sum[k];
    out[D] = s.sum_sq;
    out[D + 1] = s.total;
  }
  static VectorStats<D> Unpack(const double* in, int) {
    VectorStats<D> s;
    for (int k = 0; k < D; ++k) s.sum[k] = in[k];
    s.sum_sq = in[D];
    s.total = in[D + 1];
    return s;
  }
};

template <>
struct Packing<QuaternionStats> {
  static std::string Name() { return "quaternion_stats"; }
  static int Width(const QuaternionStats&) { return 10; }
  static void Pack(const QuaternionStats& s, double* out) {
    Packing<VectorStats<4>>::Pack(s.stats, out);
    for (int k = 0; k < 4; ++k) out[6 + k] = s.reference[k];
  }
  static QuaternionStats Unpack(const double* in, int) {
    QuaternionStats s;
    s.stats = Packing<VectorStats<4>>::Unpack(in, 6);
    for (int k = 0; k < 4; ++k) s.reference[k] = in[6 + k];
    return s;
  }
};

// The raw form of a forest or jungle file (formats "handtrack.forest" and
// "handtrack.jungle", version 1): node tables with a row per node [left,
// right, threshold, feature..., stats...]; a forest has one table per tree,
// a jungle one per DAG level, with `groups` naming each level's DAG.
struct ForestTables {
  std::string format = "handtrack.forest";
  std::string feature_type, stats_type;
  int feature_width = 0, stats_width = 0;
  std::vector<std::vector<double>> trees;  // row-major node tables
  std::vector<int> groups;                 // jungles: DAG of each table
  // Stored as float32 (compact model bundles) rather than float64.
  bool single_precision = false;
};
inline constexpr int kForestVersion = 1;

void WriteForestTables(const std::filesystem::path& path,
                       const ForestTables& tables);
// Throws naming the file on a wrong format (`format` expected), version or
// node table.
ForestTables ReadForestTables(const std::filesystem::path& path,
                              const std::string& format = "handtrack.forest");

// A node table's child index as stored (a double): false unless it is an
// integer that fits an int (NaN, infinities and 1e300 do not).
inline bool StoredIndex(double stored, int* index) {
  if (!(stored >= -2147483648.0 && stored <= 2147483647.0) ||
      stored != std::floor(stored)) {
    return false;
  }
  *index = int(stored);
  return true;
}

// True when a stored row's feature values are finite.
inline bool FiniteRow(const double* values, int count) {
  for (int k = 0; k < count; ++k) {
    if (!std::isfinite(values[k])) return false;
  }
  return true;
}

// How ToTables stores a model: `compact` drops the statistics of split
// nodes (only leaves predict) and rounds everything to float32, the
// precision it is then stored in.
template <typename Feature, typename Stats>
ForestTables ForestToTables(const Forest<Feature, Stats>& forest,
                            bool compact = false) {
  HT_CHECK(!forest.empty() && !forest[0].nodes.empty(),
           "SaveForest: empty forest");
  ForestTables t;
  t.feature_type = Packing<Feature>::Name();
  t.stats_type = Packing<Stats>::Name();
  t.feature_width = Packing<Feature>::Width(forest[0].nodes[0].feature);
  t.stats_width = Packing<Stats>::Width(forest[0].nodes[0].stats);
  t.single_precision = compact;
  const int row = 3 + t.feature_width + t.stats_width;
  for (const auto& tree : forest) {
    std::vector<double> table(tree.nodes.size() * row, 0.0);
    for (size_t n = 0; n < tree.nodes.size(); ++n) {
      const auto& node = tree.nodes[n];
      double* r = table.data() + n * row;
      r[0] = node.left;
      r[1] = node.right;
      r[2] = node.threshold;
      Packing<Feature>::Pack(node.feature, r + 3);
      HT_CHECK(Packing<Stats>::Width(node.stats) == t.stats_width,
               "SaveForest: statistics of varying width");
      if (!compact || node.left < 0) {
        Packing<Stats>::Pack(node.stats, r + 3 + t.feature_width);
      }
    }
    if (compact) {
      for (double& v : table) v = double(float(v));
    }
    t.trees.push_back(std::move(table));
  }
  return t;
}

// `where` names the source in errors (a file, a bundle's group).
template <typename Feature, typename Stats>
Forest<Feature, Stats> ForestFromTables(const ForestTables& t,
                                        const std::string& where) {
  if (t.feature_type != Packing<Feature>::Name() ||
      t.stats_type != Packing<Stats>::Name()) {
    HT_THROW(where, ": holds a forest of ", t.feature_type, " / ", t.stats_type,
             ", expected ", Packing<Feature>::Name(), " / ",
             Packing<Stats>::Name());
  }
  const int row = 3 + t.feature_width + t.stats_width;
  Forest<Feature, Stats> forest(t.trees.size());
  for (size_t k = 0; k < t.trees.size(); ++k) {
    const auto& table = t.trees[k];
    const long nodes = long(table.size()) / row;
    forest[k].nodes.resize(nodes);
    for (long n = 0; n < nodes; ++n) {
      const double* r = table.data() + n * row;
      auto& node = forest[k].nodes[n];
      if (!StoredIndex(r[0], &node.left) || !StoredIndex(r[1], &node.right)) {
        HT_THROW(where, ": tree ", k, " node ", n, " has invalid children");
      }
      node.threshold = float(r[2]);
      const bool leaf = node.left < 0 && node.right < 0;
      const bool split = node.left > n && node.left < nodes && node.right > n &&
                         node.right < nodes;
      if (!leaf && !split) {
        HT_THROW(where, ": tree ", k, " node ", n, " has invalid children");
      }
      if (!FiniteRow(r + 2, 1 + t.feature_width)) {
        HT_THROW(where, ": tree ", k, " node ", n,
                 " has a non-finite threshold or feature");
      }
      node.feature = Packing<Feature>::Unpack(r + 3, t.feature_width);
      node.stats =
          Packing<Stats>::Unpack(r + 3 + t.feature_width, t.stats_width);
    }
  }
  return forest;
}

template <typename Feature, typename Stats>
ForestTables JungleToTables(const Jungle<Feature, Stats>& jungle,
                            bool compact = false) {
  HT_CHECK(!jungle.empty() && !jungle[0].levels.empty(),
           "SaveJungle: empty jungle");
  ForestTables t;
  t.format = "handtrack.jungle";
  t.feature_type = Packing<Feature>::Name();
  t.stats_type = Packing<Stats>::Name();
  const auto& first = jungle[0].levels[0][0];
  t.feature_width = Packing<Feature>::Width(first.feature);
  t.stats_width = Packing<Stats>::Width(first.stats);
  t.single_precision = compact;
  const int row = 3 + t.feature_width + t.stats_width;
  for (size_t g = 0; g < jungle.size(); ++g) {
    for (const auto& level : jungle[g].levels) {
      std::vector<double> table(level.size() * row, 0.0);
      for (size_t n = 0; n < level.size(); ++n) {
        double* r = table.data() + n * row;
        r[0] = level[n].left;
        r[1] = level[n].right;
        r[2] = level[n].threshold;
        Packing<Feature>::Pack(level[n].feature, r + 3);
        if (!compact || level[n].left < 0) {
          Packing<Stats>::Pack(level[n].stats, r + 3 + t.feature_width);
        }
      }
      if (compact) {
        for (double& v : table) v = double(float(v));
      }
      t.trees.push_back(std::move(table));
      t.groups.push_back(int(g));
    }
  }
  return t;
}

template <typename Feature, typename Stats>
Jungle<Feature, Stats> JungleFromTables(const ForestTables& t,
                                        const std::string& where) {
  if (t.feature_type != Packing<Feature>::Name() ||
      t.stats_type != Packing<Stats>::Name()) {
    HT_THROW(where, ": holds a jungle of ", t.feature_type, " / ", t.stats_type,
             ", expected ", Packing<Feature>::Name(), " / ",
             Packing<Stats>::Name());
  }
  if (t.groups.size() != t.trees.size()) {
    HT_THROW(where, ": jungle levels lack their DAG indices");
  }
  const int row = 3 + t.feature_width + t.stats_width;
  Jungle<Feature, Stats> jungle;
  for (size_t k = 0; k < t.trees.size(); ++k) {
    if (t.groups[k] == int(jungle.size())) {
      jungle.emplace_back();
    } else if (t.groups[k] != int(jungle.size()) - 1) {
      HT_THROW(where, ": jungle levels out of order");
    }
    auto& levels = jungle.back().levels;
    const auto& table = t.trees[k];
    levels.emplace_back(table.size() / row);
    for (size_t n = 0; n < levels.back().size(); ++n) {
      const double* r = table.data() + n * row;
      auto& node = levels.back()[n];
      if (!StoredIndex(r[0], &node.left) || !StoredIndex(r[1], &node.right)) {
        HT_THROW(where, ": DAG ", jungle.size() - 1, " level ",
                 levels.size() - 1, " node ", n, " has invalid children");
      }
      if (!FiniteRow(r + 2, 1 + t.feature_width)) {
        HT_THROW(where, ": DAG ", jungle.size() - 1, " level ",
                 levels.size() - 1, " node ", n,
                 " has a non-finite threshold or feature");
      }
      node.threshold = float(r[2]);
      node.feature = Packing<Feature>::Unpack(r + 3, t.feature_width);
      node.stats =
          Packing<Stats>::Unpack(r + 3 + t.feature_width, t.stats_width);
    }
  }
  // Children must exist on the next level.
  for (size_t g = 0; g < jungle.size(); ++g) {
    const auto& levels = jungle[g].levels;
    for (size_t l = 0; l < levels.size(); ++l) {
      const long next = l + 1 < levels.size() ? long(levels[l + 1].size()) : 0;
      for (const auto& node : levels[l]) {
        const bool leaf = node.left < 0 && node.right < 0;
        const bool split = node.left >= 0 && node.left < next &&
                           node.right >= 0 && node.right < next;
        if (!leaf && !split) {
          HT_THROW(where, ": DAG ", g, " level ", l, " has invalid children");
        }
      }
    }
  }
  return jungle;
}

template <typename Feature, typename Stats>
void SaveForest(const Forest<Feature, Stats>& forest,
                const std::filesystem::path& path) {
  WriteForestTables(path, ForestToTables(forest));
}

template <typename Feature, typename Stats>
Forest<Feature, Stats> LoadForest(const std::filesystem::path& path) {
  return ForestFromTables<Feature, Stats>(ReadForestTables(path),
                                          path.string());
}

template <typename Feature, typename Stats>
void SaveJungle(const Jungle<Feature, Stats>& jungle,
                const std::filesystem::path& path) {
  WriteForestTables(path, JungleToTables(jungle));
}

template <typename Feature, typename Stats>
Jungle<Feature, Stats> LoadJungle(const std::filesystem::path& path) {
  return JungleFromTables<Feature, Stats>(
      ReadForestTables(path, "handtrack.jungle"), path.string());
}

// The model as compact storage keeps it (see ForestToTables): saving and
// loading a compacted model then gives identical predictions.
template <typename Feature, typename Stats>
void Compact(Forest<Feature, Stats>* forest) {
  *forest =
      ForestFromTables<Feature, Stats>(ForestToTables(*forest, true), "forest");
}
template <typename Feature, typename Stats>
void Compact(Jungle<Feature, Stats>* jungle) {
  *jungle =
      JungleFromTables<Feature, Stats>(JungleToTables(*jungle, true), "jungle");
}

}  // namespace handtrack
