#include "handtrack/util/random.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace handtrack {
namespace {

TEST(MersenneTwister64, GivesTheNumbersOfTheStandardEngine) {
  // The standard's own check: the 10000th number of the default seed.
  MersenneTwister64 standard(std::mt19937_64::default_seed);
  for (int i = 1; i < 10000; ++i) standard();
  EXPECT_EQ(standard(), 9981545732273789042ULL);
  // Several seeds (0, all ones and mixed ones), across several refills.
  for (const uint64_t seed :
       {uint64_t(0), ~uint64_t(0), MixSeed(1, 0), MixSeed(7, 3)}) {
    MersenneTwister64 ours(seed);
    std::mt19937_64 theirs(seed);
    for (int i = 0; i < 5 * MersenneTwister64::kStateSize + 7; ++i) {
      ASSERT_EQ(ours(), theirs()) << "seed " << seed << " number " << i;
    }
  }
}

TEST(Rng, SameSeedAndStreamGiveSameSequence) {
  Rng a(42, 7), b(42, 7), c(42, 8);
  bool differs = false;
  for (int i = 0; i < 100; ++i) {
    const double x = a.Uniform();
    EXPECT_EQ(x, b.Uniform());
    differs |= x != c.Uniform();
  }
  EXPECT_TRUE(differs);
}

TEST(Rng, UniformAndNormalMoments) {
  Rng rng(1);
  double sum = 0, sum_sq = 0, nsum = 0, nsum_sq = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double u = rng.Uniform(2.0, 4.0);
    ASSERT_GE(u, 2.0);
    ASSERT_LT(u, 4.0);
    sum += u;
    sum_sq += u * u;
    const double g = rng.Normal(1.0, 2.0);
    nsum += g;
    nsum_sq += g * g;
  }
  EXPECT_NEAR(sum / n, 3.0, 0.01);
  EXPECT_NEAR(sum_sq / n - (sum / n) * (sum / n), 1.0 / 3.0, 0.01);
  EXPECT_NEAR(nsum / n, 1.0, 0.02);
  EXPECT_NEAR(nsum_sq / n - (nsum / n) * (nsum / n), 4.0, 0.05);
}

TEST(Rng, UniformIntCoversRange) {
  Rng rng(3);
  int counts[5] = {};
  for (int i = 0; i < 5000; ++i) counts[rng.UniformInt(5)]++;
  for (int c : counts) EXPECT_GT(c, 800);
}

}  // namespace
}  // namespace handtrack
