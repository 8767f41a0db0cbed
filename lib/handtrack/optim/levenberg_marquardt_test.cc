#include "handtrack/optim/levenberg_marquardt.h"

#include <gtest/gtest.h>

#include <cmath>

namespace handtrack {
namespace {

// r(x) for one position, lifted to the batch interface.
LmProblem Problem(int dim, int residuals,
                  std::function<Eigen::VectorXd(const Eigen::VectorXd&)> r) {
  LmProblem p;
  p.dim = dim;
  p.residuals = residuals;
  p.lower = Eigen::VectorXd::Constant(dim, -1e9);
  p.upper = Eigen::VectorXd::Constant(dim, 1e9);
  p.evaluate = [r](const std::vector<const Eigen::VectorXd*>& x,
                   std::vector<Eigen::VectorXd>* out) {
    out->clear();
    for (const Eigen::VectorXd* xi : x) out->push_back(r(*xi));
  };
  return p;
}

// Rosenbrock's function as least squares: r = (10 (y - x^2), 1 - x).
Eigen::VectorXd Rosenbrock(const Eigen::VectorXd& x) {
  return Eigen::Vector2d(10 * (x[1] - x[0] * x[0]), 1 - x[0]);
}

Eigen::MatrixXd RosenbrockJacobian(const Eigen::VectorXd& x) {
  Eigen::MatrixXd j(2, 2);
  j << -20 * x[0], 10, -1, 0;
  return j;
}

TEST(FiniteDifferenceJacobian, MatchesTheAnalyticJacobian) {
  const LmProblem p = Problem(2, 2, Rosenbrock);
  const Eigen::Vector2d x(0.7, -0.3);
  LmOptions o;
  o.difference_step = 1e-6;
  long evaluations = 0;
  const Eigen::MatrixXd forward =
      FiniteDifferenceJacobian(p, x, Rosenbrock(x), o, &evaluations);
  EXPECT_EQ(evaluations, 2);
  EXPECT_LT((forward - RosenbrockJacobian(x)).cwiseAbs().maxCoeff(), 1e-4);
  o.central_differences = true;
  o.difference_step = 1e-4;
  const Eigen::MatrixXd central =
      FiniteDifferenceJacobian(p, x, Rosenbrock(x), o, &evaluations);
  EXPECT_EQ(evaluations, 6);
  EXPECT_LT((central - RosenbrockJacobian(x)).cwiseAbs().maxCoeff(), 1e-7);
}

TEST(FiniteDifferenceJacobian, StepsBackwardsAtAnUpperBoundAndSkipsFixed) {
  LmProblem p = Problem(3, 2, [](const Eigen::VectorXd& x) {
    return Eigen::Vector2d(x[0] * x[0], 3 * x[1] + x[2]);
  });
  p.upper << 1.0, 1e9, 0.5;
  p.lower[2] = 0.5;  // fixed
  const Eigen::Vector3d x(1.0, 2.0, 0.5);
  LmOptions o;
  o.difference_step = 1e-6;
  const Eigen::MatrixXd j =
      FiniteDifferenceJacobian(p, x, Eigen::Vector2d(1.0, 6.5), o);
  EXPECT_NEAR(j(0, 0), 2.0, 1e-5);  // from below the bound
  EXPECT_NEAR(j(1, 1), 3.0, 1e-6);
  EXPECT_EQ(j(1, 2), 0.0);
}

TEST(MinimizeLm, SolvesRosenbrockWithFiniteDifferences) {
  const LmProblem p = Problem(2, 2, Rosenbrock);
  LmOptions o;
  o.max_iterations = 200;
  o.difference_step = 1e-7;
  const LmSummary s = MinimizeLm(p, Eigen::Vector2d(-1.2, 1.0), o);
  EXPECT_NEAR(s.x[0], 1.0, 1e-5);
  EXPECT_NEAR(s.x[1], 1.0, 1e-5);
  EXPECT_LT(s.cost, 1e-10);
  EXPECT_NEAR(s.initial_cost, 0.5 * (4.4 * 4.4 + 2.2 * 2.2), 1e-9);
  EXPECT_GT(s.accepted, 5);
  EXPECT_LE(s.accepted, s.iterations);
}

TEST(MinimizeLm, FitsAnExponentialWithAnAnalyticJacobian) {
  // y = a exp(b t) at 10 points, from a = 2, b = -0.5.
  Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(10, 0, 4.5);
  Eigen::VectorXd y = 2.0 * (-0.5 * t.array()).exp();
  LmProblem p = Problem(2, 10, [&](const Eigen::VectorXd& x) {
    return Eigen::VectorXd(x[0] * (x[1] * t.array()).exp() - y.array());
  });
  long analytic_calls = 0;
  p.jacobian = [&](const Eigen::VectorXd& x, Eigen::MatrixXd* j) {
    ++analytic_calls;
    j->resize(10, 2);
    j->col(0) = (x[1] * t.array()).exp();
    j->col(1) = x[0] * t.array() * (x[1] * t.array()).exp();
  };
  LmOptions o;
  o.max_iterations = 50;
  const LmSummary s = MinimizeLm(p, Eigen::Vector2d(1.0, 0.0), o);
  EXPECT_NEAR(s.x[0], 2.0, 1e-6);
  EXPECT_NEAR(s.x[1], -0.5, 1e-6);
  EXPECT_GT(analytic_calls, 0);
  // Analytic Jacobians: one residual vector per step, plus the start.
  EXPECT_EQ(s.evaluations, long(s.iterations) + 1);
}

TEST(MinimizeLm, StaysInTheBoundsAndNeverRaisesTheCost) {
  // Minimum at (3, -2); the box stops x at 1; y is fixed at 0.5.
  LmProblem p = Problem(2, 2, [](const Eigen::VectorXd& x) {
    return Eigen::Vector2d(x[0] - 3, x[1] + 2);
  });
  p.upper << 1.0, 0.5;
  p.lower << -1.0, 0.5;
  const LmSummary s = MinimizeLm(p, Eigen::Vector2d(0, 7), LmOptions());
  EXPECT_NEAR(s.x[0], 1.0, 1e-9);
  EXPECT_EQ(s.x[1], 0.5);  // the start, clipped into the box
  EXPECT_LE(s.cost, s.initial_cost);
  EXPECT_NEAR(s.cost, 0.5 * (4 + 6.25), 1e-9);
}

TEST(MinimizeLm, IsDeterministic) {
  const LmProblem p = Problem(2, 2, Rosenbrock);
  const LmSummary a = MinimizeLm(p, Eigen::Vector2d(-1.2, 1.0), LmOptions());
  const LmSummary b = MinimizeLm(p, Eigen::Vector2d(-1.2, 1.0), LmOptions());
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.cost, b.cost);
  EXPECT_EQ(a.evaluations, b.evaluations);
}

TEST(MinimizeLm, RejectsBadOptionsAndProblems) {
  const LmProblem p = Problem(2, 2, Rosenbrock);
  LmOptions o;
  o.difference_step = 0;
  EXPECT_THROW(MinimizeLm(p, Eigen::Vector2d(0, 0), o), std::exception);
  EXPECT_THROW(MinimizeLm(p, Eigen::Vector3d(0, 0, 0), LmOptions()),
               std::exception);
  LmProblem wrong = Problem(2, 3, Rosenbrock);  // returns 2 residuals
  EXPECT_THROW(MinimizeLm(wrong, Eigen::Vector2d(0, 0), LmOptions()),
               std::exception);
  LmProblem crossed = p;
  crossed.lower[0] = 2;
  crossed.upper[0] = 1;
  EXPECT_THROW(MinimizeLm(crossed, Eigen::Vector2d(0, 0), LmOptions()),
               std::exception);
}

}  // namespace
}  // namespace handtrack
