#include "handtrack/image/depth_image.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace handtrack {
namespace {

TEST(SanitizeDepth, ReplacesInvalidValues) {
  DepthImage d(4, 1);
  d(0, 0) = 0.5f;
  d(1, 0) = std::numeric_limits<float>::quiet_NaN();
  d(2, 0) = 0.0f;
  d(3, 0) = 20.0f;
  EXPECT_EQ(SanitizeDepth(d, 10.0f, 8.0), 3);
  EXPECT_EQ(d(0, 0), 0.5f);
  EXPECT_EQ(d(1, 0), 10.0f);
  EXPECT_EQ(d(2, 0), 10.0f);
  EXPECT_EQ(d(3, 0), 10.0f);
}

TEST(CropNearest, IntegerBoxCopiesPixels) {
  DepthImage d(8, 6);
  for (int y = 0; y < 6; ++y)
    for (int x = 0; x < 8; ++x) d(x, y) = float(10 * y + x);
  const DepthImage c = CropNearest(d, {2, 1, 6, 5}, 4, 4, -1.0f);
  for (int b = 0; b < 4; ++b)
    for (int a = 0; a < 4; ++a) EXPECT_EQ(c(a, b), d(a + 2, b + 1));
}

TEST(CropNearest, DownsamplesAndPadsOutside) {
  DepthImage d(8, 8, 1.0f);
  d(1, 1) = 5.0f;
  // Box [0, 16) at 4 px: output pixel a samples source 4a + 2.
  const DepthImage c = CropNearest(d, {0, 0, 16, 16}, 4, 4, -1.0f);
  EXPECT_EQ(c(0, 0), 1.0f);
  EXPECT_EQ(c(2, 0), -1.0f);  // source x = 10 is outside
  const DepthImage e = CropNearest(d, {0, 0, 4, 4}, 2, 2, -1.0f);
  EXPECT_EQ(e(0, 0), 5.0f);  // samples source (1, 1)
}

}  // namespace
}  // namespace handtrack
