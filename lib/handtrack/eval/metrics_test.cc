#include "handtrack/eval/metrics.h"

#include <gtest/gtest.h>

#include "handtrack/util/error.h"

namespace handtrack {
namespace {

TEST(Metrics, JointErrorsAreEuclidean) {
  Eigen::Matrix3Xd a(3, 2), b(3, 2);
  a << 0, 1, 0, 0, 0, 0;
  b << 0.003, 1, 0.004, 0, 0, 0.01;
  const Eigen::VectorXd e = JointErrors(a, b);
  EXPECT_NEAR(e[0], 0.005, 1e-12);
  EXPECT_NEAR(e[1], 0.01, 1e-12);
  EXPECT_THROW(JointErrors(a, Eigen::Matrix3Xd(3, 3)), Error);
}

TEST(Metrics, CurvesCountFramesAndJointsBelowEachThreshold) {
  // Frame 0: joints at 10 and 30 mm (mean 20, max 30); frame 1: 5 and 5 mm;
  // frame 2: no estimate.
  std::vector<Eigen::VectorXd> errors(3);
  errors[0] = Eigen::Vector2d(0.010, 0.030);
  errors[1] = Eigen::Vector2d(0.005, 0.005);
  const ErrorCurves c = ComputeErrorCurves(errors, 0.040, 0.001);
  ASSERT_EQ(c.eps.size(), 41u);
  auto at = [&](const std::vector<double>& v, int mm) { return v[mm]; };
  EXPECT_DOUBLE_EQ(at(c.average, 5), 0.0);  // strictly below
  EXPECT_DOUBLE_EQ(at(c.average, 6), 1.0 / 3);
  EXPECT_DOUBLE_EQ(at(c.average, 21), 2.0 / 3);
  EXPECT_DOUBLE_EQ(at(c.worst_case, 21), 1.0 / 3);
  EXPECT_DOUBLE_EQ(at(c.worst_case, 31), 2.0 / 3);
  // 6 joints in all (the missing frame's 2 count as wrong).
  EXPECT_DOUBLE_EQ(at(c.joints, 6), 2.0 / 6);
  EXPECT_DOUBLE_EQ(at(c.joints, 11), 3.0 / 6);
  EXPECT_DOUBLE_EQ(at(c.joints, 40), 4.0 / 6);
  EXPECT_DOUBLE_EQ(c.AverageAt(0.030), 2.0 / 3);
  EXPECT_NE(c.ToCsv().find("eps_mm,average,worst_case,joints\n0,0,0,0\n"),
            std::string::npos);
}

}  // namespace
}  // namespace handtrack
