#include "handtrack/hand/shape_sampler.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "handtrack/util/error.h"

namespace handtrack {
namespace {

bool SameShape(const HandShape& a, const HandShape& b) {
  if (a.scale != b.scale || a.wrist_width != b.wrist_width ||
      a.forearm_length != b.forearm_length ||
      a.forearm_width_far != b.forearm_width_far ||
      a.palm_thickness_wrist != b.palm_thickness_wrist) {
    return false;
  }
  for (size_t k = 0; k < a.digits.size(); ++k) {
    const DigitShape &x = a.digits[k], &y = b.digits[k];
    if (x.base != y.base || x.rest_rotation_deg != y.rest_rotation_deg ||
        x.lengths != y.lengths || x.radii != y.radii) {
      return false;
    }
  }
  return true;
}

TEST(ShapeSampler, TheSameSeedGivesTheSameShapeAndOthersDiffer) {
  const HandShape base = DefaultHandShape();
  const ShapeDistribution d;
  EXPECT_TRUE(
      SameShape(SampleHandShape(base, d, 7), SampleHandShape(base, d, 7)));
  std::set<double> scales;
  for (uint64_t seed = 0; seed < 20; ++seed) {
    scales.insert(SampleHandShape(base, d, seed).scale);
  }
  EXPECT_EQ(scales.size(), 20u);
  EXPECT_EQ(SampleHandShape(base, d, 7).name, "adult_medium_random_7");
}

TEST(ShapeSampler, DrawsStayInTheDistributionAndAreValidHands) {
  const HandShape base = DefaultHandShape();
  const ShapeDistribution d;
  double lo = 10, hi = 0, sum = 0;
  constexpr int kDraws = 2000;
  for (int seed = 0; seed < kDraws; ++seed) {
    const HandShape s = SampleHandShape(base, d, uint64_t(seed));
    ASSERT_EQ(s.Validate(), "") << seed;
    lo = std::min(lo, s.scale);
    hi = std::max(hi, s.scale);
    sum += s.scale;
    EXPECT_GE(s.forearm_length * s.scale, 0.15);
    for (size_t k = 0; k < s.digits.size(); ++k) {
      for (int b = 0; b < 3; ++b) {
        const double ratio = s.digits[k].lengths[b] / base.digits[k].lengths[b];
        EXPECT_GE(ratio, 0.85 * 0.95 - 1e-12);
        EXPECT_LE(ratio, 1.15 * 1.05 + 1e-12);
      }
      const double r = s.digits[k].radii[0] / base.digits[k].radii[0];
      EXPECT_GE(r, 0.85 - 1e-12);
      EXPECT_LE(r, 1.15 + 1e-12);
    }
    const double width = s.wrist_width / base.wrist_width;
    EXPECT_GE(width, 0.9 - 1e-12);
    EXPECT_LE(width, 1.1 + 1e-12);
    // The palm's width moves every finger base by the same factor.
    EXPECT_NEAR(s.digits[1].base.x() / base.digits[1].base.x(), width, 1e-12);
    EXPECT_LE((s.digits[0].rest_rotation_deg - base.digits[0].rest_rotation_deg)
                  .cwiseAbs()
                  .maxCoeff(),
              10.0 + 1e-12);
  }
  // Uniform on [0.70, 1.15]: the extremes are reached and the mean is the
  // middle (standard error of the mean 0.003).
  EXPECT_LT(lo, 0.71);
  EXPECT_GT(hi, 1.14);
  EXPECT_NEAR(sum / kDraws, 0.925, 0.012);
}

TEST(ShapeSampler, ANarrowDistributionGivesTheBaseShapeScaled) {
  ShapeDistribution d{};
  d.scale_min = d.scale_max = 0.8;
  d.digit_length = d.bone_length = d.palm_width = d.palm_length = 0;
  d.palm_thickness = d.radius = d.thumb_base_m = d.thumb_rotation_deg = 0;
  d.forearm_size = d.forearm_length = 0;
  HandShape base = DefaultHandShape();
  const HandShape s = SampleHandShape(base, d, 3);
  base.scale = 0.8;
  EXPECT_TRUE(SameShape(s, base));
}

TEST(ShapeSampler, BadDistributionsAreErrors) {
  ShapeDistribution d;
  d.scale_min = 1.2;
  EXPECT_NE(d.Validate(), "");
  EXPECT_THROW(SampleHandShape(DefaultHandShape(), d, 0), Error);
  d = ShapeDistribution{};
  d.radius = -0.1;
  EXPECT_NE(d.Validate().find("radius"), std::string::npos);
  d = ShapeDistribution{};
  d.thumb_rotation_deg = 90;
  EXPECT_NE(d.Validate().find("thumb_rotation_deg"), std::string::npos);
}

}  // namespace
}  // namespace handtrack
