#pragma once

#include <Eigen/Core>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace handtrack {

// Levenberg-Marquardt for bounded nonlinear least squares: minimizes
// F(x) = 1/2 |r(x)|^2 over lower <= x <= upper, with the damping update of
// Nielsen (1999; Madsen, Nielsen and Tingleff, "Methods for non-linear
// least squares problems", 2004, algorithm 3.16) and the Jacobian by
// finite differences unless the problem gives one. A step is solved
// unconstrained on the free coordinates (those whose bounds differ), then
// clipped to the bounds and the gain ratio taken with the clipped step;
// a step F does not decrease is rejected and the damping raised. Like
// optim/pso.h it knows nothing of what is optimized. Deterministic: no
// randomness, and the batch residuals must be a pure function of the
// positions.
struct LmOptions {
  int max_iterations = 10;        // steps tried, accepted or not
  double initial_damping = 1e-3;  // mu_0 = initial_damping * max diag(J'J)
  // Stop when |J'r|_inf falls below this, or a step below
  // step_tolerance * (|x| + step_tolerance).
  double gradient_tolerance = 1e-12;
  double step_tolerance = 1e-9;
  // Finite differences: the step of every coordinate when the problem
  // gives none; central differences cost twice the evaluations.
  double difference_step = 1e-4;
  bool central_differences = false;

  std::string Validate() const;

  template <typename Self, typename Visitor>
  static void Fields(Self& self, Visitor& v) {
    v("max_iterations", self.max_iterations);
    v("initial_damping", self.initial_damping);
    v("gradient_tolerance", self.gradient_tolerance);
    v("step_tolerance", self.step_tolerance);
    v("difference_step", self.difference_step);
    v("central_differences", self.central_differences);
  }
};

struct LmProblem {
  int dim = 0;
  int residuals = 0;             // length of r(x)
  Eigen::VectorXd lower, upper;  // equal bounds fix a coordinate
  // Residual vectors of a batch of positions (a position and its
  // finite-difference neighbours come in one batch, so they may render
  // together); must fill (*r)[i] (length `residuals`) for every x[i].
  std::function<void(const std::vector<const Eigen::VectorXd*>& x,
                     std::vector<Eigen::VectorXd>* r)>
      evaluate;
  // Optional analytic Jacobian (residuals x dim) at x.
  std::function<void(const Eigen::VectorXd& x, Eigen::MatrixXd* jacobian)>
      jacobian;
  // Finite-difference step per coordinate (empty: options.difference_step).
  Eigen::VectorXd steps;
  // Optional: maps a stepped position back onto the feasible set after the
  // bounds (e.g. renormalizes a quaternion).
  std::function<void(Eigen::VectorXd* x)> project;
};

struct LmSummary {
  Eigen::VectorXd x;  // the best position found
  double cost = std::numeric_limits<double>::infinity();  // F(x)
  double initial_cost = std::numeric_limits<double>::infinity();
  int iterations = 0;           // steps tried
  int accepted = 0;             // steps that lowered F
  long evaluations = 0;         // residual vectors computed
  double evaluate_seconds = 0;  // inside problem.evaluate
  double total_seconds = 0;
  std::string termination;  // why it stopped
};

// The residuals' Jacobian at x by forward (or central) differences, with
// r0 = r(x): a step that would leave the bounds is taken backwards.
// Fixed coordinates get zero columns. Adds the residual vectors computed
// to *evaluations when non-null.
Eigen::MatrixXd FiniteDifferenceJacobian(const LmProblem& problem,
                                         const Eigen::VectorXd& x,
                                         const Eigen::VectorXd& r0,
                                         const LmOptions& options,
                                         long* evaluations = nullptr);

// Runs Levenberg-Marquardt from `start` (clipped to the bounds). Throws on
// invalid options or problem.
LmSummary MinimizeLm(const LmProblem& problem, const Eigen::VectorXd& start,
                     const LmOptions& options);

}  // namespace handtrack
