#include "handtrack/geometry/rotation.h"

#include <gtest/gtest.h>

#include "handtrack/util/random.h"

namespace handtrack {
namespace {

TEST(JointRotation, PositiveFlexionTurnsBoneTowardZ) {
  const Eigen::Vector3d bone =
      JointRotation(M_PI / 2, 0, 0) * Eigen::Vector3d::UnitY();
  EXPECT_NEAR((bone - Eigen::Vector3d::UnitZ()).norm(), 0, 1e-12);
}

TEST(JointRotation, PositiveAbductionTurnsBoneTowardMinusX) {
  const Eigen::Vector3d bone =
      JointRotation(0, M_PI / 2, 0) * Eigen::Vector3d::UnitY();
  EXPECT_NEAR((bone + Eigen::Vector3d::UnitX()).norm(), 0, 1e-12);
}

TEST(JointRotation, TwistKeepsBoneAxis) {
  const Eigen::Vector3d bone =
      JointRotation(0, 0, 1.0) * Eigen::Vector3d::UnitY();
  EXPECT_NEAR((bone - Eigen::Vector3d::UnitY()).norm(), 0, 1e-12);
}

TEST(UniformRandomRotation, IsUnitAndCoversSphere) {
  Rng rng(5);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const Eigen::Quaterniond q = UniformRandomRotation(rng);
    ASSERT_NEAR(q.norm(), 1.0, 1e-12);
    mean += q * Eigen::Vector3d::UnitZ();
  }
  EXPECT_LT((mean / n).norm(), 0.03);
}

}  // namespace
}  // namespace handtrack
