#include "handtrack/learn/convnet.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "handtrack/dataset/test_data.h"
#include "handtrack/image/depth_image.h"
#include "handtrack/learn/ferns.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"
#include "handtrack/util/random.h"

namespace handtrack {
namespace {

constexpr float kBg = 10.0f;

TEST(ConvNet, GemmMatchesTheTextbookProduct) {
  Rng rng(3);
  for (const auto& [m, n, k] :
       {std::tuple{1, 1, 1}, std::tuple{7, 33, 5}, std::tuple{13, 48, 19},
        std::tuple{6, 16, 64}}) {
    const int lda = k + 2, ldb = n + 3, ldc = n + 1;
    std::vector<float> a(size_t(m) * lda), b(size_t(k) * ldb),
        c(size_t(m) * ldc);
    for (float& v : a) v = float(rng.Uniform(-1, 1));
    for (float& v : b) v = float(rng.Uniform(-1, 1));
    for (float& v : c) v = float(rng.Uniform(-1, 1));
    for (bool accumulate : {false, true}) {
      std::vector<float> out = c;
      convnet_internal::Gemm(m, n, k, a.data(), lda, b.data(), ldb, out.data(),
                             ldc, accumulate);
      for (int i = 0; i < m; ++i) {
        for (int j = 0; j < n; ++j) {
          double want = accumulate ? c[i * ldc + j] : 0.0;
          for (int p = 0; p < k; ++p) {
            want += double(a[i * lda + p]) * b[p * ldb + j];
          }
          EXPECT_NEAR(out[i * ldc + j], want, 1e-4)
              << m << " " << n << " " << k;
        }
      }
    }
  }
  std::vector<float> in = {1, 2, 3, 4, 5, 6}, out(6);
  convnet_internal::Transpose(2, 3, in.data(), out.data());
  EXPECT_EQ(out, (std::vector<float>{1, 4, 2, 5, 3, 6}));
}

TEST(ConvNet, GradientMatchesFiniteDifferences) {
  ConvNetOptions o;
  o.channels = "3,4";
  o.hidden = 5;
  ConvNet net(o, 8, 4);
  Rng rng(11);
  // Small random biases, so that ReLUs are on both sides of zero.
  for (float& v : net.params()) v += float(rng.Uniform(-0.05, 0.05));
  std::vector<float> inputs(3 * 64);
  for (float& v : inputs) v = float(rng.Uniform(-1, 1));
  const std::vector<int> labels = {0, 3, 2};
  std::vector<float> grad(net.params().size(), 0.0f);
  convnet_internal::LossAndGradient(net, inputs.data(), labels.data(), 3,
                                    &grad);
  // Every parameter of the smaller layers, a sample of the others.
  int checked = 0;
  for (size_t i = 0; i < net.params().size(); i += 1 + i / 40) {
    const float keep = net.params()[i];
    const float h = 1e-3f;
    std::vector<float> unused(grad.size());
    net.params()[i] = keep + h;
    const double up = convnet_internal::LossAndGradient(
        net, inputs.data(), labels.data(), 3, &unused);
    net.params()[i] = keep - h;
    const double down = convnet_internal::LossAndGradient(
        net, inputs.data(), labels.data(), 3, &unused);
    net.params()[i] = keep;
    const double numeric = (up - down) / (2.0 * h);
    EXPECT_NEAR(grad[i], numeric, 2e-3 + 0.05 * std::abs(numeric)) << i;
    ++checked;
  }
  EXPECT_GE(checked, 100);
}

TEST(ConvNet, ClassifiesProtoPosesFarAboveChanceOnHeldOutRois) {
  std::vector<DepthImage> train, test;
  std::vector<int> train_labels, test_labels;
  MakeProtoPoseRois(0, 600, &train, &train_labels);
  MakeProtoPoseRois(5000, 5150, &test, &test_labels);
  std::vector<int> counts(6, 0);
  for (int l : test_labels) counts[l]++;
  const double chance =
      double(*std::max_element(counts.begin(), counts.end())) / test.size();
  ConvNetOptions o;
  o.channels = "8,16,16";
  o.hidden = 32;
  o.epochs = 12;
  o.batch = 16;
  o.learning_rate = 3e-3;
  std::vector<ConvNetEpoch> epochs;
  const ConvNet net =
      ConvNet::Train(train, train_labels, 6, kBg, o, nullptr, &epochs);
  ASSERT_EQ(epochs.size(), 12u);
  EXPECT_LT(epochs.back().train_loss, epochs.front().train_loss);
  long correct = 0;
  for (size_t i = 0; i < test.size(); ++i) {
    const std::vector<float> p = net.Probabilities(test[i], kBg);
    double sum = 0;
    for (float v : p) sum += v;
    EXPECT_NEAR(sum, 1.0, 1e-5);
    correct +=
        std::max_element(p.begin(), p.end()) - p.begin() == test_labels[i];
  }
  const double accuracy = double(correct) / test.size();
  std::printf("proto-pose accuracy: convnet %.3f, majority class %.3f\n",
              accuracy, chance);
  EXPECT_GT(accuracy, chance + 0.2);
}

TEST(ConvNet, DeterministicAcrossThreadsAndRejectsBadInput) {
  std::vector<DepthImage> rois;
  std::vector<int> labels;
  MakeProtoPoseRois(0, 60, &rois, &labels);
  ConvNetOptions o;
  o.channels = "4,8";
  o.hidden = 16;
  o.epochs = 2;
  o.batch = 24;  // three chunks, the last one short
  o.validation_share = 0.1;
  o.num_threads = 1;
  const ConvNet a = ConvNet::Train(rois, labels, 6, kBg, o);
  o.num_threads = 2;
  const ConvNet b = ConvNet::Train(rois, labels, 6, kBg, o);
  EXPECT_EQ(a.params(), b.params());
  o.seed = 2;
  EXPECT_NE(ConvNet::Train(rois, labels, 6, kBg, o).params(), a.params());
  EXPECT_THROW(a.Scores(DepthImage(16, 16, kBg), kBg), Error);

  // Save -> load gives identical scores; damaged and wrong files are errors.
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / "handtrack_convnet_test";
  std::filesystem::remove_all(dir);
  a.Save(dir / "n.h5");
  const ConvNet loaded = ConvNet::Load(dir / "n.h5");
  EXPECT_EQ(loaded.params(), a.params());
  for (const auto& roi : rois) {
    EXPECT_EQ(loaded.Scores(roi, kBg), a.Scores(roi, kBg));
  }
  const std::string bytes = ReadTextFile(dir / "n.h5");
  std::ofstream(dir / "cut.h5", std::ios::binary)
      .write(bytes.data(), bytes.size() / 2);
  EXPECT_THROW(ConvNet::Load(dir / "cut.h5"), Error);
  EXPECT_THROW(ConvNet::Load(dir / "missing.h5"), Error);
  FernOptions fo;
  fo.roi_size = 32;
  fo.num_ferns = 2;
  fo.bits = 4;
  FernEnsemble::Train(rois, labels, 6, kBg, fo).Save(dir / "ferns.h5");
  try {
    ConvNet::Load(dir / "ferns.h5");
    ADD_FAILURE() << "a ferns file loaded as a network";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not handtrack.convnet"),
              std::string::npos)
        << e.what();
  }
  std::filesystem::remove_all(dir);

  o.channels = "4,x";
  EXPECT_THROW(ConvNet::Train(rois, labels, 6, kBg, o), Error);
  o.channels = "4,8,8,8,8,8";  // 32 is not divisible by 2^6
  EXPECT_THROW(ConvNet::Train(rois, labels, 6, kBg, o), Error);
  o.channels = "4";
  labels[0] = 9;
  EXPECT_THROW(ConvNet::Train(rois, labels, 6, kBg, o), Error);
}

// Random turns: the turned image goes with its turned label. Every
// training image is unturned with label 0, and the labels given for quarter
// turn q are q, so the network can only learn the turn from the turned
// copies it makes; held-out RoIs turned by q must come out as q.
TEST(ConvNet, RandomTurnsPairEachTurnedImageWithItsLabel) {
  std::vector<DepthImage> train, test;
  std::vector<int> unused;
  MakeProtoPoseRois(0, 300, &train, &unused);
  MakeProtoPoseRois(5000, 5060, &test, &unused);
  const std::vector<int> labels(train.size(), 0);
  std::vector<std::vector<int>> quarters;
  for (int q = 0; q < 4; ++q) quarters.emplace_back(train.size(), q);
  ConvNetOptions o;
  o.channels = "8,16,16";
  o.hidden = 32;
  o.epochs = 6;
  o.batch = 16;
  o.learning_rate = 3e-3;
  o.random_turns = 4;
  o.validation_share = 0.0;
  const ConvNet net =
      ConvNet::Train(train, labels, 4, kBg, o, nullptr, nullptr, &quarters);
  long correct = 0;
  for (const DepthImage& roi : test) {
    for (int q = 0; q < 4; ++q) {
      const std::vector<float> p = net.Probabilities(TurnQuarters(roi, q), kBg);
      correct += std::max_element(p.begin(), p.end()) - p.begin() == q;
    }
  }
  const double accuracy = double(correct) / double(4 * test.size());
  std::printf("quarter turn recognised: %.3f (chance 0.25)\n", accuracy);
  EXPECT_GT(accuracy, 0.6);

  // 1 and 2 threads agree; the turns change the result; bad input throws.
  o.epochs = 1;
  o.channels = "4,8";
  o.hidden = 16;
  o.num_threads = 1;
  const ConvNet a =
      ConvNet::Train(train, labels, 4, kBg, o, nullptr, nullptr, &quarters);
  o.num_threads = 2;
  EXPECT_EQ(
      ConvNet::Train(train, labels, 4, kBg, o, nullptr, nullptr, &quarters)
          .params(),
      a.params());
  o.random_turns = 1;
  EXPECT_NE(ConvNet::Train(train, labels, 4, kBg, o).params(), a.params());
  o.random_turns = 4;
  EXPECT_THROW(ConvNet::Train(train, labels, 4, kBg, o), Error);
  quarters[3][0] = 7;
  EXPECT_THROW(
      ConvNet::Train(train, labels, 4, kBg, o, nullptr, nullptr, &quarters),
      Error);
  quarters[3].pop_back();
  EXPECT_THROW(
      ConvNet::Train(train, labels, 4, kBg, o, nullptr, nullptr, &quarters),
      Error);
  o.random_turns = 3;
  EXPECT_NE(o.Validate(), "");
}

}  // namespace
}  // namespace handtrack
