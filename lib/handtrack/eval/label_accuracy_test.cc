#include "handtrack/eval/label_accuracy.h"

#include <gtest/gtest.h>

#include <cmath>

namespace handtrack {
namespace {

TEST(LabelAccuracy, AveragesThePresentScoredLabels) {
  // Truth: 4 palm (2) pixels, 2 thumb (3) pixels, forearm (1) and
  // background ignored.
  LabelImage truth(4, 3, 0), inferred(4, 3, 0);
  for (int x = 0; x < 4; ++x) truth(x, 0) = 2;
  truth(0, 1) = 3;
  truth(1, 1) = 3;
  truth(2, 1) = 1;
  // 3 of 4 palm pixels right, 1 of 2 thumb pixels; the forearm pixel wrong.
  for (int x = 0; x < 3; ++x) inferred(x, 0) = 2;
  inferred(3, 0) = 4;
  inferred(0, 1) = 3;
  inferred(1, 1) = 2;
  inferred(2, 1) = 5;
  std::vector<double> per_label;
  EXPECT_DOUBLE_EQ(LabelAccuracy(truth, inferred, &per_label),
                   (0.75 + 0.5) / 2);
  ASSERT_EQ(per_label.size(), 6u);
  EXPECT_DOUBLE_EQ(per_label[0], 0.75);
  EXPECT_DOUBLE_EQ(per_label[1], 0.5);
  for (int l = 2; l < 6; ++l) EXPECT_TRUE(std::isnan(per_label[l]));
}

TEST(LabelAccuracy, NoScoredLabelGivesMinusOne) {
  LabelImage truth(2, 2, 1), inferred(2, 2, 1);
  std::vector<double> per_label;
  EXPECT_EQ(LabelAccuracy(truth, inferred, &per_label), -1.0);
}

}  // namespace
}  // namespace handtrack
