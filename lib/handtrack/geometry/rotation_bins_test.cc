#include "handtrack/geometry/rotation_bins.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "handtrack/geometry/rotation.h"
#include "handtrack/util/random.h"

namespace handtrack {
namespace {

TEST(RotationBins, DefaultHas128UnitBinsInTheUpperHemisphere) {
  const RotationBins& bins = RotationBins::Default();
  ASSERT_EQ(bins.size(), 128);
  for (const auto& q : bins.bins()) {
    EXPECT_NEAR(q.norm(), 1.0, 1e-12);
    EXPECT_GE(q.w(), 0.0);
  }
  // Each bin is its own nearest bin, and antipodes map to the same bin.
  for (int i = 0; i < bins.size(); ++i) {
    EXPECT_EQ(bins.Nearest(bins[i]), i);
    EXPECT_EQ(bins.Nearest(Eigen::Quaterniond(-bins[i].coeffs())), i);
  }
}

TEST(RotationBins, CoverSO3NearUniformly) {
  const RotationBins& bins = RotationBins::Default();
  Rng rng(99);  // independent of the construction's samples
  const int n = 20000;
  std::vector<int> counts(bins.size(), 0);
  double worst = 0.0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Quaterniond q = UniformRandomRotation(rng);
    const int b = bins.Nearest(q);
    counts[b]++;
    worst = std::max(worst, RotationAngle(q, bins[b]));
  }
  // Covering radius: every rotation is within this angle of a bin.
  // (A ball holding 1/128 of SO(3) has radius 30.3 deg; covering radii run
  // about a third larger.)
  EXPECT_LT(worst * 180.0 / M_PI, 45.0);
  std::printf(
      "covering radius %.1f deg, cell counts %d..%d (mean %.0f)\n",
      worst * 180.0 / M_PI, *std::min_element(counts.begin(), counts.end()),
      *std::max_element(counts.begin(), counts.end()), double(n) / bins.size());
  // Cells hold similar shares of SO(3): within a factor 2 of the mean.
  const double mean = double(n) / bins.size();
  for (int c : counts) {
    EXPECT_GT(c, 0.5 * mean);
    EXPECT_LT(c, 1.5 * mean);
  }
  // Neighbouring bins are not duplicates.
  double closest = M_PI;
  for (int i = 0; i < bins.size(); ++i) {
    for (int j = i + 1; j < bins.size(); ++j) {
      closest = std::min(closest, RotationAngle(bins[i], bins[j]));
    }
  }
  EXPECT_GT(closest * 180.0 / M_PI, 15.0);
}

TEST(RotationBins, ConstructionIsDeterministic) {
  const RotationBins a(32, 5, 2000), b(32, 5, 2000);
  for (int i = 0; i < 32; ++i) {
    EXPECT_EQ(a[i].coeffs(), b[i].coeffs());
  }
}

}  // namespace
}  // namespace handtrack
