#include "handtrack/learn/forest.h"

#include <H5Cpp.h>
#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <limits>
#include <map>

#include "handtrack/dataset/fingerpaint_benchmark.h"
#include "handtrack/dataset/test_data.h"
#include "handtrack/learn/depth_feature.h"
#include "handtrack/learn/forest_io.h"
#include "handtrack/learn/forest_train.h"
#include "handtrack/learn/jungle.h"
#include "handtrack/learn/jungle_train.h"
#include "handtrack/learn/regression_stats.h"
#include "handtrack/util/file_util.h"

namespace handtrack {
namespace {

constexpr float kBg = 10.0f;
constexpr int kClasses = 8;  // FingerpaintLabel()s: per-digit parts

// Small per-pixel part-classification data from generated RoIs.
struct PartData {
  std::vector<DepthImage> images;
  std::vector<std::vector<int>> labels;  // per pixel item
  std::vector<float> focal;
};

void MakeData(long begin, long end, std::vector<DepthImage>* images,
              std::vector<float>* focal, std::vector<PixelData::Pixel>* pixels,
              std::vector<int>* labels) {
  const GeneratorInputs in = TestGeneratorInputs();
  const GeneratorOptions o = SmallTestOptions(true);
  GenerateSamples(
      in, o, begin, end, [&](long, const std::vector<TrainingSample>& samples) {
        for (const auto& t : samples) {
          const int image = int(images->size());
          images->push_back(t.roi_depth);
          focal->push_back(float(in.camera.fx * o.roi_size / t.box.Width()));
          for (int y = 0; y < 32; y += 2) {
            for (int x = 0; x < 32; x += 2) {
              if (t.roi_depth(x, y) >= kBg) continue;
              pixels->push_back({image, x, y});
              labels->push_back(FingerpaintLabel(t.roi_labels(x, y)));
            }
          }
        }
      });
}

using PartForest = Forest<DepthPairFeature, ClassHistogram>;

PartForest Train(const PixelData& data, const std::vector<int>& labels,
                 int threads) {
  ForestOptions options;
  options.num_trees = 3;
  options.max_depth = 14;
  options.num_threads = threads;
  return TrainForest<DepthPairFeature, ClassHistogram>(
      data, options, [] { return ClassHistogram(kClasses); },
      [&](ClassHistogram& h, long i) { h.Add(labels[i]); },
      [](Rng& rng) { return DepthPairFeature::Random(0.1f, rng); });
}

int Predict(const PartForest& forest, const PixelData& data, long i) {
  std::vector<double> p(kClasses, 0.0);
  for (const auto& tree : forest) {
    const ClassHistogram& leaf = tree.Leaf(data, i);
    for (int c = 0; c < kClasses; ++c) p[c] += leaf.Probability(c);
  }
  return int(std::max_element(p.begin(), p.end()) - p.begin());
}

// Per-pixel part labels of generated images [begin, end).
struct PartSet {
  std::vector<DepthImage> images;
  std::vector<float> focal;
  std::vector<PixelData::Pixel> pixels;
  std::vector<int> labels;
  PixelData data{&images, {}, kBg};

  PartSet(long begin, long end) {
    MakeData(begin, end, &images, &focal, &pixels, &labels);
    data = PixelData(&images, focal, kBg);
    for (const auto& p : pixels) data.Add(p);
  }
};

// 160 training and 40 held-out images.
struct PartSplit {
  PartSet train_set{0, 160}, test_set{1000, 1040};
  const PixelData& train = train_set.data;
  const PixelData& test = test_set.data;
  const std::vector<int>& train_labels = train_set.labels;
  const std::vector<int>& test_labels = test_set.labels;
};

TEST(Forest, ClassifiesHandPartsFarAboveChanceOnHeldOutImages) {
  const PartSplit split;
  const PixelData& train = split.train;
  const PixelData& test = split.test;
  const std::vector<int>& train_labels = split.train_labels;
  const std::vector<int>& test_labels = split.test_labels;
  const PartForest forest = Train(train, train_labels, 0);
  long correct = 0;
  std::vector<long> counts(kClasses, 0);
  for (long i = 0; i < test.size(); ++i) {
    correct += Predict(forest, test, i) == test_labels[i];
    counts[test_labels[i]]++;
  }
  const double accuracy = double(correct) / test.size();
  const double chance =
      double(*std::max_element(counts.begin(), counts.end())) / test.size();
  std::printf(
      "held-out part accuracy %.3f (majority class %.3f), %ld pixels, "
      "tree depth %d\n",
      accuracy, chance, test.size(), forest[0].Depth());
  EXPECT_GT(accuracy, chance + 0.2);
}

TEST(Forest, SameForestWhateverTheThreadCount) {
  PartSet set(0, 40);
  const PixelData& data = set.data;
  std::vector<int>& labels = set.labels;
  const PartForest a = Train(data, labels, 1), b = Train(data, labels, 2);
  ASSERT_EQ(a.size(), b.size());
  for (size_t t = 0; t < a.size(); ++t) {
    ASSERT_EQ(a[t].nodes.size(), b[t].nodes.size());
    for (size_t n = 0; n < a[t].nodes.size(); ++n) {
      EXPECT_EQ(a[t].nodes[n].threshold, b[t].nodes[n].threshold);
      EXPECT_EQ(a[t].nodes[n].feature.ux, b[t].nodes[n].feature.ux);
      EXPECT_EQ(a[t].nodes[n].left, b[t].nodes[n].left);
      EXPECT_EQ(a[t].nodes[n].stats.counts, b[t].nodes[n].stats.counts);
    }
  }
}

TEST(Forest, RejectsBadOptionsAndEmptyData) {
  std::vector<DepthImage> images;
  PixelData empty(&images, {}, kBg);
  ForestOptions options;
  auto train = [&] {
    return TrainForest<DepthPairFeature, ClassHistogram>(
        empty, options, [] { return ClassHistogram(2); },
        [](ClassHistogram&, long) {},
        [](Rng& rng) { return DepthPairFeature::Random(0.1f, rng); });
  };
  EXPECT_THROW(train(), Error);
  options.num_trees = 0;
  EXPECT_THROW(train(), Error);
}

}  // namespace
}  // namespace handtrack

namespace handtrack {
namespace {

TEST(RegressionStats, QuaternionSignsAreAligned) {
  QuaternionStats s;
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()));
  s.Add(q);
  s.Add(Eigen::Quaterniond(-q.coeffs()));  // the same rotation
  EXPECT_NEAR(s.Impurity(), 0.0, 1e-12);
  EXPECT_NEAR(s.Mean().angularDistance(q), 0.0, 1e-9);
  VectorStats<3> v;
  v.Add(Eigen::Vector3d(1, 0, 0));
  v.Add(Eigen::Vector3d(-1, 0, 0));
  EXPECT_NEAR(v.Impurity(), 1.0, 1e-12);
}

TEST(Regression, ForestsAndJunglesReduceVarianceOnHeldOutImages) {
  // Per-pixel 3D offsets from each hand pixel to the wrist, as the paper's
  // offset-translation regressor learns them.
  std::vector<DepthImage> images[2];
  std::vector<float> focal[2];
  std::vector<PixelData::Pixel> pixels[2];
  std::vector<Eigen::Vector3d> offsets[2];
  std::vector<Eigen::Quaterniond> rotations[2];
  const GeneratorInputs in = TestGeneratorInputs();
  const GeneratorOptions o = SmallTestOptions(true);
  for (int split = 0; split < 2; ++split) {
    GenerateSamples(
        in, o, split * 1000, split * 1000 + (split ? 40 : 160),
        [&](long, const std::vector<TrainingSample>& samples) {
          for (const auto& t : samples) {
            const int image = int(images[split].size());
            images[split].push_back(t.roi_depth);
            const CameraIntrinsics tile = in.camera.Crop(t.box, 32, 32);
            focal[split].push_back(float(tile.fx));
            const Eigen::Vector3d wrist = PoseLayout::Translation(t.theta);
            for (int y = 0; y < 32; y += 2) {
              for (int x = 0; x < 32; x += 2) {
                const float z = t.roi_depth(x, y);
                if (z >= kBg) continue;
                pixels[split].push_back({image, x, y});
                offsets[split].push_back(wrist - tile.BackProject(x, y, z));
                rotations[split].push_back(PoseLayout::Rotation(t.theta));
              }
            }
          }
        });
  }
  PixelData train(&images[0], focal[0], kBg), test(&images[1], focal[1], kBg);
  for (const auto& p : pixels[0]) train.Add(p);
  for (const auto& p : pixels[1]) test.Add(p);
  ForestOptions options;
  options.num_trees = 3;
  options.max_depth = 12;
  const auto forest = TrainForest<DepthPairFeature, VectorStats<3>>(
      train, options, [] { return VectorStats<3>(); },
      [&](VectorStats<3>& s, long i) { s.Add(offsets[0][i]); },
      [](Rng& rng) { return DepthPairFeature::Random(0.1f, rng); });
  VectorStats<3> all;
  for (const auto& v : offsets[0]) all.Add(v);
  double forest_error = 0.0, mean_error = 0.0;
  for (long i = 0; i < test.size(); ++i) {
    Eigen::Vector3d prediction = Eigen::Vector3d::Zero();
    for (const auto& tree : forest) prediction += tree.Leaf(test, i).Mean();
    prediction /= double(forest.size());
    forest_error += (prediction - offsets[1][i]).norm();
    mean_error += (all.Mean() - offsets[1][i]).norm();
  }
  forest_error /= test.size();
  mean_error /= test.size();
  std::printf("held-out offset error %.1f mm (predicting the mean: %.1f mm)\n",
              1e3 * forest_error, 1e3 * mean_error);
  EXPECT_LT(forest_error, 0.7 * mean_error);

  // Regression jungles: the same offsets, and the images' rotations as
  // quaternions (the paper's rotation-refinement target).
  JungleOptions jo;
  jo.num_dags = 2;
  jo.max_width = 64;
  jo.max_depth = 12;
  auto feature = [](Rng& rng) { return DepthPairFeature::Random(0.1f, rng); };
  const auto offset_jungle = TrainJungle<DepthPairFeature, VectorStats<3>>(
      train, jo, [] { return VectorStats<3>(); },
      [&](VectorStats<3>& s, long i) { s.Add(offsets[0][i]); }, feature);
  const Eigen::Quaterniond reference = rotations[0][0];
  const auto rotation_jungle = TrainJungle<DepthPairFeature, QuaternionStats>(
      train, jo, [&] { return QuaternionStats(reference); },
      [&](QuaternionStats& s, long i) { s.Add(rotations[0][i]); }, feature);
  QuaternionStats all_q(reference);
  for (const auto& q : rotations[0]) all_q.Add(q);
  double jungle_error = 0.0, rotation_error = 0.0, rotation_mean_error = 0.0;
  for (long i = 0; i < test.size(); ++i) {
    Eigen::Vector3d prediction = Eigen::Vector3d::Zero();
    QuaternionStats q(reference);
    for (size_t g = 0; g < offset_jungle.size(); ++g) {
      prediction += offset_jungle[g].Leaf(test, i).Mean();
      q.Merge(rotation_jungle[g].Leaf(test, i));
    }
    prediction /= double(offset_jungle.size());
    jungle_error += (prediction - offsets[1][i]).norm();
    rotation_error += q.Mean().angularDistance(rotations[1][i]);
    rotation_mean_error += all_q.Mean().angularDistance(rotations[1][i]);
  }
  jungle_error /= test.size();
  std::printf(
      "jungles: offset error %.1f mm; rotation error %.1f deg (predicting "
      "the mean: %.1f deg)\n",
      1e3 * jungle_error, rotation_error / test.size() * 180 / M_PI,
      rotation_mean_error / test.size() * 180 / M_PI);
  EXPECT_LT(jungle_error, 0.7 * mean_error);
  // Per-pixel rotation is the harder target (160 training images, each its
  // own rotation, inferred from local context): a smaller held-out gain.
  EXPECT_LT(rotation_error, 0.9 * rotation_mean_error);
  // Training variance at the leaves against the root's.
  auto leaf_share = [](const auto& jungle) {
    double leaf = 0.0, count = 0.0, root = 0.0;
    for (const auto& dag : jungle) {
      for (const auto& level : dag.levels) {
        for (const auto& node : level) {
          if (node.left >= 0) continue;
          leaf += node.stats.Count() * node.stats.Impurity();
          count += node.stats.Count();
        }
      }
      root += dag.levels[0][0].stats.Impurity() / double(jungle.size());
    }
    return leaf / count / root;
  };
  const double offset_share = leaf_share(offset_jungle);
  const double rotation_share = leaf_share(rotation_jungle);
  std::printf(
      "training leaf variance / root variance: offsets %.2f, "
      "rotations %.2f\n",
      offset_share, rotation_share);
  EXPECT_LT(offset_share, 0.5);
  EXPECT_LT(rotation_share, 0.8);
}

}  // namespace
}  // namespace handtrack

namespace handtrack {
namespace {
namespace fs = std::filesystem;

TEST(ForestIo, SaveLoadGivesIdenticalPredictionsAndBadFilesAreErrors) {
  PartSet set(0, 30);
  const PixelData& data = set.data;
  std::vector<int>& labels = set.labels;
  const PartForest forest = Train(data, labels, 0);
  const fs::path dir = fs::temp_directory_path() / "handtrack_forest_io_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  SaveForest(forest, dir / "parts.h5");
  const PartForest loaded =
      LoadForest<DepthPairFeature, ClassHistogram>(dir / "parts.h5");
  ASSERT_EQ(loaded.size(), forest.size());
  for (long i = 0; i < data.size(); ++i) {
    for (size_t t = 0; t < forest.size(); ++t) {
      ASSERT_EQ(loaded[t].Leaf(data, i).counts, forest[t].Leaf(data, i).counts);
    }
  }
  auto error_of = [](const std::function<void()>& f) {
    try {
      f();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  // The wrong statistics type.
  EXPECT_NE(error_of([&] {
              LoadForest<DepthPairFeature, VectorStats<3>>(dir / "parts.h5");
            }).find("expected depth_pair / vector_stats_3"),
            std::string::npos);
  // Truncated.
  const std::string bytes = ReadTextFile(dir / "parts.h5");
  std::ofstream(dir / "cut.h5", std::ios::binary)
      .write(bytes.data(), bytes.size() / 2);
  const std::string cut = error_of(
      [&] { LoadForest<DepthPairFeature, ClassHistogram>(dir / "cut.h5"); });
  EXPECT_NE(cut.find("cut.h5"), std::string::npos) << cut;
  // A newer version.
  {
    H5::H5File file((dir / "v2.h5").string(), H5F_ACC_TRUNC);
    H5::Group root = file.openGroup("/");
    H5::StrType type(H5::PredType::C_S1, H5T_VARIABLE);
    root.createAttribute("format", type, H5::DataSpace(H5S_SCALAR))
        .write(type, std::string("handtrack.forest"));
    const int version = 2;
    root.createAttribute("version", H5::PredType::NATIVE_INT32,
                         H5::DataSpace(H5S_SCALAR))
        .write(H5::PredType::NATIVE_INT32, &version);
  }
  EXPECT_NE(error_of([&] {
              LoadForest<DepthPairFeature, ClassHistogram>(dir / "v2.h5");
            }).find("unsupported handtrack.forest version 2"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              LoadForest<DepthPairFeature, ClassHistogram>(dir / "none.h5");
            }).find("not found"),
            std::string::npos);
  fs::remove_all(dir);
}

// Node tables are doubles: child indices of NaN or 1e300 must be errors,
// not undefined conversions to int; non-finite features are errors too.
TEST(ForestIo, NonIntegerChildrenAndNonFiniteFeaturesAreErrors) {
  ForestTables t;
  t.feature_type = "depth_pair";
  t.stats_type = "class_histogram";
  t.feature_width = 4;
  t.stats_width = 2;
  auto error_of = [&](const std::vector<double>& row) {
    t.trees = {row};
    try {
      ForestFromTables<DepthPairFeature, ClassHistogram>(t, "f.h5");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(error_of({-1, -1, 0.5, 0, 0, 0, 0, 1, 2}), "");
  for (double child : {nan, 1e300, -1e300, 0.5}) {
    EXPECT_NE(error_of({child, -1, 0.5, 0, 0, 0, 0, 1, 2})
                  .find("f.h5: tree 0 node 0 has invalid children"),
              std::string::npos)
        << child;
  }
  EXPECT_NE(error_of({-1, -1, 0.5, inf, 0, 0, 0, 1, 2}).find("non-finite"),
            std::string::npos);
  EXPECT_NE(error_of({-1, -1, nan, 0, 0, 0, 0, 1, 2}).find("non-finite"),
            std::string::npos);
  t.format = "handtrack.jungle";
  t.groups = {0};
  t.trees = {{nan, -1, 0.5, 0, 0, 0, 0, 1, 2}};
  try {
    JungleFromTables<DepthPairFeature, ClassHistogram>(t, "j.h5");
    ADD_FAILURE() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("j.h5: DAG 0 level 0 node 0 has "
                                         "invalid children"),
              std::string::npos)
        << e.what();
  }
}

// Probes far outside the image (a near-zero depth scales the offsets
// without bound) or at NaN read the background instead of converting an
// out-of-range float to int.
TEST(DepthFeature, ProbesFarOutsideReadTheBackground) {
  std::vector<DepthImage> images = {DepthImage(4, 4, 1.0f)};
  images[0](1, 1) = 1e-30f;
  PixelData data(&images, {500.0f}, 10.0f);
  data.Add({0, 1, 1});
  const DepthPairFeature far{0.1f, 0.0f, 0.0f, 0.0f};
  EXPECT_EQ(data.Response(far, 0), 10.0f - 1e-30f);
  const DepthPairFeature nan{std::numeric_limits<float>::quiet_NaN(), 0, 0, 0};
  EXPECT_EQ(data.Response(nan, 0), 10.0f - 1e-30f);
}

}  // namespace
}  // namespace handtrack

namespace handtrack {
namespace {

using PartJungle = Jungle<DepthPairFeature, ClassHistogram>;

PartJungle TrainPartJungle(const PixelData& data,
                           const std::vector<int>& labels, int threads,
                           int width) {
  JungleOptions options;
  options.num_dags = 3;
  options.max_width = width;
  options.max_depth = 14;
  options.num_threads = threads;
  return TrainJungle<DepthPairFeature, ClassHistogram>(
      data, options, [] { return ClassHistogram(kClasses); },
      [&](ClassHistogram& h, long i) { h.Add(labels[i]); },
      [](Rng& rng) { return DepthPairFeature::Random(0.1f, rng); });
}

TEST(Jungle, RespectsWidthReachesEveryNodeAndBeatsChance) {
  const PartSplit split;
  const PixelData& train = split.train;
  const PixelData& test = split.test;
  const std::vector<int>& train_labels = split.train_labels;
  const std::vector<int>& test_labels = split.test_labels;
  const int width = 32;
  const PartJungle jungle = TrainPartJungle(train, train_labels, 0, width);
  for (const auto& dag : jungle) {
    for (size_t l = 0; l < dag.levels.size(); ++l) {
      EXPECT_LE(int(dag.levels[l].size()), width);
      if (l == 0) continue;
      std::vector<char> reached(dag.levels[l].size(), 0);
      for (const auto& parent : dag.levels[l - 1]) {
        if (parent.left < 0) continue;
        reached[parent.left] = reached[parent.right] = 1;
      }
      for (char r : reached) EXPECT_TRUE(r) << "level " << l;
    }
  }
  long correct = 0;
  std::vector<long> counts(kClasses, 0);
  for (long i = 0; i < test.size(); ++i) {
    std::vector<double> p(kClasses, 0.0);
    for (const auto& dag : jungle) {
      const ClassHistogram& leaf = dag.Leaf(test, i);
      for (int c = 0; c < kClasses; ++c) p[c] += leaf.Probability(c);
    }
    correct +=
        int(std::max_element(p.begin(), p.end()) - p.begin()) == test_labels[i];
    counts[test_labels[i]]++;
  }
  const double accuracy = double(correct) / test.size();
  const double chance =
      double(*std::max_element(counts.begin(), counts.end())) / test.size();
  std::printf(
      "jungle held-out part accuracy %.3f (majority %.3f), %ld nodes "
      "in the first DAG of %zu levels\n",
      accuracy, chance, jungle[0].NumNodes(), jungle[0].levels.size());
  EXPECT_GT(accuracy, chance + 0.2);
}

TEST(Jungle, LSearchLowersTheTrainingObjective) {
  PartSet set(0, 40);
  auto objective = [&](int iterations) {
    JungleOptions options;
    options.num_dags = 1;
    options.max_width = 8;  // narrow: merged children make branches matter
    options.max_depth = 6;
    options.lsearch_iterations = iterations;
    const auto jungle = TrainJungle<DepthPairFeature, ClassHistogram>(
        set.data, options, [] { return ClassHistogram(kClasses); },
        [&](ClassHistogram& h, long i) { h.Add(set.labels[i]); },
        [](Rng& rng) { return DepthPairFeature::Random(0.1f, rng); });
    // Weighted entropy of the training pixels at the leaves they reach.
    std::map<const ClassHistogram*, ClassHistogram> leaves;
    for (long i = 0; i < set.data.size(); ++i) {
      const ClassHistogram* leaf = &jungle[0].Leaf(set.data, i);
      leaves.try_emplace(leaf, kClasses).first->second.Add(set.labels[i]);
    }
    double total = 0.0;
    for (const auto& [leaf, h] : leaves) total += h.Count() * h.Impurity();
    return total / set.data.size();
  };
  const double without = objective(0), with = objective(3);
  std::printf("leaf entropy %.3f bits without LSearch, %.3f with\n", without,
              with);
  EXPECT_LT(with, without);
}

TEST(Jungle, SaveLoadGivesIdenticalPredictions) {
  PartSet set(0, 30);
  const PartJungle jungle = TrainPartJungle(set.data, set.labels, 0, 16);
  const fs::path dir = fs::temp_directory_path() / "handtrack_jungle_io_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  SaveJungle(jungle, dir / "j.h5");
  const PartJungle loaded =
      LoadJungle<DepthPairFeature, ClassHistogram>(dir / "j.h5");
  ASSERT_EQ(loaded.size(), jungle.size());
  for (long i = 0; i < set.data.size(); ++i) {
    for (size_t g = 0; g < jungle.size(); ++g) {
      ASSERT_EQ(loaded[g].Leaf(set.data, i).counts,
                jungle[g].Leaf(set.data, i).counts);
    }
  }
  // A jungle file is not a forest file.
  try {
    LoadForest<DepthPairFeature, ClassHistogram>(dir / "j.h5");
    ADD_FAILURE() << "loaded a jungle as a forest";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("expected handtrack.forest"),
              std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}

TEST(Jungle, SameJungleWhateverTheThreadCount) {
  PartSet set(0, 30);
  const PixelData& data = set.data;
  std::vector<int>& labels = set.labels;
  const PartJungle a = TrainPartJungle(data, labels, 1, 16);
  const PartJungle b = TrainPartJungle(data, labels, 2, 16);
  for (size_t g = 0; g < a.size(); ++g) {
    ASSERT_EQ(a[g].levels.size(), b[g].levels.size());
    for (size_t l = 0; l < a[g].levels.size(); ++l) {
      ASSERT_EQ(a[g].levels[l].size(), b[g].levels[l].size());
      for (size_t n = 0; n < a[g].levels[l].size(); ++n) {
        EXPECT_EQ(a[g].levels[l][n].threshold, b[g].levels[l][n].threshold);
        EXPECT_EQ(a[g].levels[l][n].left, b[g].levels[l][n].left);
        EXPECT_EQ(a[g].levels[l][n].stats.counts,
                  b[g].levels[l][n].stats.counts);
      }
    }
  }
}

}  // namespace
}  // namespace handtrack
