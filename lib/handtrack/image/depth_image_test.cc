#include "handtrack/image/depth_image.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "handtrack/util/error.h"

namespace handtrack {
namespace {

TEST(TurnQuarters, TurnsExactlyAndFourTurnsAreNone) {
  // 3 x 3 with pixel (x, y) = 10 y + x.
  DepthImage d(3, 3);
  for (int y = 0; y < 3; ++y) {
    for (int x = 0; x < 3; ++x) d(x, y) = float(10 * y + x);
  }
  // One quarter: pixel (x, y) shows the source at (y, 2 - x).
  const DepthImage q = TurnQuarters(d, 1);
  for (int y = 0; y < 3; ++y) {
    for (int x = 0; x < 3; ++x) EXPECT_EQ(q(x, y), d(y, 2 - x)) << x << y;
  }
  EXPECT_EQ(q(0, 0), 20.0f);  // the bottom-left corner comes to the top left
  EXPECT_EQ(TurnQuarters(q, 3), d);
  EXPECT_EQ(TurnQuarters(d, 4), d);
  EXPECT_EQ(TurnQuarters(d, -1), TurnQuarters(d, 3));
  EXPECT_EQ(TurnQuarters(TurnQuarters(d, 1), 1), TurnQuarters(d, 2));
  EXPECT_THROW(TurnQuarters(DepthImage(3, 2), 1), Error);
}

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

TEST(FillDepthHoles, FillsHolesFromTheOutsideInAndLeavesStraightEdges) {
  const float bg = 10.0f;
  // A 9 x 9 plane at 1 m on the left 6 columns, background on the right,
  // with a 3 x 3 hole.
  DepthImage d(9, 9, bg);
  for (int y = 0; y < 9; ++y)
    for (int x = 0; x < 6; ++x) d(x, y) = 1.0f;
  for (int y = 3; y < 6; ++y)
    for (int x = 1; x < 4; ++x) d(x, y) = bg;
  DepthImage one = d;
  // Pass 1 fills the hole's corners (5 valid neighbours); pass 2 its edge
  // middles (3 + 2) and its centre (the 4 corners).
  EXPECT_EQ(FillDepthHoles(one, bg, 1, 4), 4);
  EXPECT_EQ(one(1, 3), 1.0f);
  EXPECT_EQ(one(2, 3), bg);
  EXPECT_EQ(one(2, 4), bg);
  DepthImage three = d;
  EXPECT_EQ(FillDepthHoles(three, bg, 5, 4), 9);  // pass 3 changes nothing
  for (int y = 0; y < 9; ++y) {
    for (int x = 0; x < 9; ++x) {
      EXPECT_EQ(three(x, y), x < 6 ? 1.0f : bg) << x << ", " << y;
    }
  }
  // min_neighbours 3 grows a straight edge by one pixel per pass.
  DepthImage grow = three;
  EXPECT_EQ(FillDepthHoles(grow, bg, 1, 3), 7);  // not the corner rows
  EXPECT_EQ(grow(6, 4), 1.0f);
  EXPECT_EQ(grow(7, 4), bg);
  // Zero passes change nothing; bad settings throw.
  DepthImage same = d;
  EXPECT_EQ(FillDepthHoles(same, bg, 0, 4), 0);
  EXPECT_EQ(same, d);
  EXPECT_THROW(FillDepthHoles(same, bg, 1, 0), Error);
  EXPECT_THROW(FillDepthHoles(same, bg, 1, 9), Error);
  EXPECT_THROW(FillDepthHoles(same, bg, -1, 4), Error);
}

TEST(FillDepthHoles, TakesTheMedianOfTheValidNeighbours) {
  const float bg = 10.0f;
  DepthImage d(3, 3, bg);
  const float values[] = {1.0f, 2.0f, 3.0f, 4.0f, 5.0f};
  const int xs[] = {0, 1, 2, 0, 2}, ys[] = {0, 0, 0, 1, 1};
  for (int k = 0; k < 5; ++k) d(xs[k], ys[k]) = values[k];
  EXPECT_EQ(FillDepthHoles(d, bg, 1, 5), 1);  // only the centre has 5
  EXPECT_EQ(d(1, 1), 3.0f);
  EXPECT_EQ(d(1, 2), bg);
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
