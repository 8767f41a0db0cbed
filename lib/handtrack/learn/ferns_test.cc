#include "handtrack/learn/ferns.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "handtrack/dataset/test_data.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"

namespace handtrack {
namespace {

constexpr float kBg = 10.0f;

double Accuracy(const FernEnsemble& f, const std::vector<DepthImage>& rois,
                const std::vector<int>& labels) {
  long correct = 0;
  for (size_t i = 0; i < rois.size(); ++i) {
    correct += f.Classify(rois[i], kBg) == labels[i];
  }
  return double(correct) / rois.size();
}

TEST(Ferns, ClassifyProtoPosesFarAboveChanceOnHeldOutRois) {
  std::vector<DepthImage> train, test;
  std::vector<int> train_labels, test_labels;
  MakeProtoPoseRois(0, 600, &train, &train_labels);
  MakeProtoPoseRois(5000, 5150, &test, &test_labels);
  std::vector<int> counts(6, 0);
  for (int l : test_labels) counts[l]++;
  const double chance =
      double(*std::max_element(counts.begin(), counts.end())) / test.size();
  FernOptions options;
  options.roi_size = 32;
  options.num_ferns = 30;
  options.bits = 8;
  const FernEnsemble disc =
      FernEnsemble::Train(train, train_labels, 6, kBg, options);
  options.training = "naive_bayes";
  const FernEnsemble nb =
      FernEnsemble::Train(train, train_labels, 6, kBg, options);
  const double a_disc = Accuracy(disc, test, test_labels);
  const double a_nb = Accuracy(nb, test, test_labels);
  std::printf(
      "proto-pose accuracy: discriminative %.3f, naive Bayes %.3f, "
      "majority class %.3f, table %zu kB\n",
      a_disc, a_nb, chance, disc.MemoryBytes() / 1024);
  EXPECT_GT(a_disc, chance + 0.2);
  EXPECT_GT(a_nb, chance + 0.1);
  // Probabilities are a distribution.
  const auto p = disc.Probabilities(test[0], kBg);
  double sum = 0;
  for (float v : p) sum += v;
  EXPECT_NEAR(sum, 1.0, 1e-5);
}

TEST(Ferns, DeterministicAndRejectsBadInput) {
  std::vector<DepthImage> rois;
  std::vector<int> labels;
  MakeProtoPoseRois(0, 60, &rois, &labels);
  FernOptions options;
  options.roi_size = 32;
  options.num_ferns = 5;
  options.bits = 6;
  options.num_threads = 1;
  const FernEnsemble a = FernEnsemble::Train(rois, labels, 6, kBg, options);
  options.num_threads = 2;
  const FernEnsemble b = FernEnsemble::Train(rois, labels, 6, kBg, options);
  for (const auto& roi : rois)
    EXPECT_EQ(a.Scores(roi, kBg), b.Scores(roi, kBg));
  EXPECT_THROW(a.Scores(DepthImage(16, 16, kBg), kBg), Error);
  // Save -> load gives identical scores; damaged files are errors.
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / "handtrack_ferns_test";
  std::filesystem::remove_all(dir);
  a.Save(dir / "f.h5");
  const FernEnsemble loaded = FernEnsemble::Load(dir / "f.h5");
  for (const auto& roi : rois)
    EXPECT_EQ(loaded.Scores(roi, kBg), a.Scores(roi, kBg));
  const std::string bytes = ReadTextFile(dir / "f.h5");
  std::ofstream(dir / "cut.h5", std::ios::binary)
      .write(bytes.data(), bytes.size() / 2);
  EXPECT_THROW(FernEnsemble::Load(dir / "cut.h5"), Error);
  EXPECT_THROW(FernEnsemble::Load(dir / "missing.h5"), Error);
  std::filesystem::remove_all(dir);
  options.training = "svm";
  EXPECT_THROW(FernEnsemble::Train(rois, labels, 6, kBg, options), Error);
  options.training = "naive_bayes";
  labels[0] = 9;
  EXPECT_THROW(FernEnsemble::Train(rois, labels, 6, kBg, options), Error);
}

}  // namespace
}  // namespace handtrack
