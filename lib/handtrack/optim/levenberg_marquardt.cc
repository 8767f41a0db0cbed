#include "handtrack/optim/levenberg_marquardt.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>

#include "handtrack/util/error.h"

namespace handtrack {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

void CheckProblem(const LmProblem& p) {
  HT_CHECK(p.dim > 0, "LM problem: dim must be > 0");
  HT_CHECK(p.residuals > 0, "LM problem: residuals must be > 0");
  HT_CHECK(p.lower.size() == p.dim && p.upper.size() == p.dim,
           "LM problem: bounds must have ", p.dim, " entries");
  HT_CHECK((p.lower.array() <= p.upper.array()).all(),
           "LM problem: lower bounds must not exceed upper bounds");
  HT_CHECK(p.steps.size() == 0 || p.steps.size() == p.dim,
           "LM problem: steps must be empty or have ", p.dim, " entries");
  HT_CHECK(p.steps.size() == 0 || (p.steps.array() > 0).all(),
           "LM problem: steps must be positive");
  HT_CHECK(bool(p.evaluate), "LM problem: evaluate is required");
}

// problem.evaluate on a batch, checked; counts and times it.
std::vector<Eigen::VectorXd> Evaluate(const LmProblem& p,
                                      const std::vector<Eigen::VectorXd>& x,
                                      long* evaluations, double* seconds) {
  std::vector<const Eigen::VectorXd*> ptrs;
  for (const Eigen::VectorXd& xi : x) ptrs.push_back(&xi);
  std::vector<Eigen::VectorXd> r;
  const auto start = Clock::now();
  p.evaluate(ptrs, &r);
  if (seconds) *seconds += Seconds(start);
  HT_CHECK(r.size() == x.size(), "LM problem: evaluate returned ", r.size(),
           " residual vectors for ", x.size(), " positions");
  for (const Eigen::VectorXd& ri : r) {
    HT_CHECK(ri.size() == p.residuals, "LM problem: a residual vector has ",
             ri.size(), " entries, not ", p.residuals);
  }
  if (evaluations) *evaluations += long(x.size());
  return r;
}

Eigen::VectorXd Constrain(const LmProblem& p, Eigen::VectorXd x) {
  x = x.cwiseMax(p.lower).cwiseMin(p.upper);
  if (p.project) p.project(&x);
  return x;
}

double Cost(const Eigen::VectorXd& r) { return 0.5 * r.squaredNorm(); }

Eigen::MatrixXd Jacobian(const LmProblem& p, const Eigen::VectorXd& x,
                         const Eigen::VectorXd& r0, const LmOptions& o,
                         long* evaluations, double* seconds) {
  if (p.jacobian) {
    Eigen::MatrixXd j;
    p.jacobian(x, &j);
    HT_CHECK(j.rows() == p.residuals && j.cols() == p.dim,
             "LM problem: the Jacobian is ", j.rows(), "x", j.cols(), ", not ",
             p.residuals, "x", p.dim);
    return j;
  }
  // Neighbours: per free coordinate, +h (and -h), or -h at the upper bound.
  std::vector<Eigen::VectorXd> xs;
  std::vector<int> coordinate;
  std::vector<double> step;
  for (int d = 0; d < p.dim; ++d) {
    if (p.lower[d] == p.upper[d]) continue;
    const double h = p.steps.size() ? p.steps[d] : o.difference_step;
    const double room_up = p.upper[d] - x[d], room_down = x[d] - p.lower[d];
    auto push = [&](double s) {
      Eigen::VectorXd y = x;
      y[d] += s;
      xs.push_back(y);
      coordinate.push_back(d);
      step.push_back(s);
    };
    if (o.central_differences && room_up >= h && room_down >= h) {
      push(h);
      push(-h);
    } else {
      push(room_up >= h || room_up >= room_down ? std::min(h, room_up)
                                                : -std::min(h, room_down));
    }
  }
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(p.residuals, p.dim);
  if (xs.empty()) return j;
  const std::vector<Eigen::VectorXd> r = Evaluate(p, xs, evaluations, seconds);
  for (size_t k = 0; k < xs.size(); ++k) {
    const int d = coordinate[k];
    const bool central = k + 1 < xs.size() && coordinate[k + 1] == d;
    if (central) {
      j.col(d) = (r[k] - r[k + 1]) / (step[k] - step[k + 1]);
      ++k;
    } else if (step[k] != 0) {
      j.col(d) = (r[k] - r0) / step[k];
    }
  }
  return j;
}

// a = J'J and g = J'r over the free columns of `j`. Rows that are zero
// there (residuals no coordinate moves: the background of a rendered tile)
// add nothing and are left out.
void NormalEquations(const Eigen::MatrixXd& j, const Eigen::VectorXd& r,
                     const std::vector<int>& free, Eigen::MatrixXd* a,
                     Eigen::VectorXd* g) {
  const int n = int(free.size());
  std::vector<Eigen::Index> rows;
  for (Eigen::Index i = 0; i < j.rows(); ++i) {
    for (int k = 0; k < n; ++k) {
      if (j(i, free[size_t(k)]) != 0) {
        rows.push_back(i);
        break;
      }
    }
  }
  Eigen::MatrixXd used(Eigen::Index(rows.size()), n);
  Eigen::VectorXd r_used(Eigen::Index(rows.size()));
  for (int k = 0; k < n; ++k) {
    const int c = free[size_t(k)];
    for (size_t i = 0; i < rows.size(); ++i) {
      used(Eigen::Index(i), k) = j(rows[i], c);
    }
  }
  for (size_t i = 0; i < rows.size(); ++i) r_used[Eigen::Index(i)] = r[rows[i]];
  a->setZero(n, n);
  a->selfadjointView<Eigen::Lower>().rankUpdate(used.transpose());
  *a = a->selfadjointView<Eigen::Lower>();
  *g = used.transpose() * r_used;
}

}  // namespace

std::string LmOptions::Validate() const {
  if (max_iterations < 0) return "max_iterations must be >= 0";
  if (!(initial_damping > 0)) return "initial_damping must be > 0";
  if (!(gradient_tolerance >= 0 && step_tolerance >= 0)) {
    return "tolerances must be >= 0";
  }
  if (!(difference_step > 0)) return "difference_step must be > 0";
  return "";
}

Eigen::MatrixXd FiniteDifferenceJacobian(const LmProblem& problem,
                                         const Eigen::VectorXd& x,
                                         const Eigen::VectorXd& r0,
                                         const LmOptions& options,
                                         long* evaluations) {
  CheckProblem(problem);
  LmProblem fd = problem;
  fd.jacobian = nullptr;
  return Jacobian(fd, x, r0, options, evaluations, nullptr);
}

LmSummary MinimizeLm(const LmProblem& p, const Eigen::VectorXd& start,
                     const LmOptions& o) {
  const std::string invalid = o.Validate();
  HT_CHECK(invalid.empty(), "LM options: ", invalid);
  CheckProblem(p);
  HT_CHECK(start.size() == p.dim, "LM: the start has ", start.size(),
           " entries, not ", p.dim);
  const auto begin = Clock::now();
  LmSummary s;
  s.x = Constrain(p, start);
  Eigen::VectorXd r =
      Evaluate(p, {s.x}, &s.evaluations, &s.evaluate_seconds)[0];
  s.cost = s.initial_cost = Cost(r);
  s.termination = "max_iterations";
  std::vector<int> free;
  for (int d = 0; d < p.dim; ++d) {
    if (p.lower[d] != p.upper[d]) free.push_back(d);
  }
  const int n = int(free.size());
  if (n == 0) {
    s.termination = "no free coordinates";
    s.total_seconds = Seconds(begin);
    return s;
  }
  double mu = -1, nu = 2;
  bool fresh = true;  // the Jacobian must be (re)computed at s.x
  Eigen::MatrixXd a(n, n);
  Eigen::VectorXd g(n);
  while (s.iterations < o.max_iterations) {
    if (fresh) {
      const Eigen::MatrixXd j_full =
          Jacobian(p, s.x, r, o, &s.evaluations, &s.evaluate_seconds);
      NormalEquations(j_full, r, free, &a, &g);
      fresh = false;
      if (mu < 0)
        mu = o.initial_damping * std::max(a.diagonal().maxCoeff(), 1e-300);
    }
    if (g.lpNorm<Eigen::Infinity>() <= o.gradient_tolerance) {
      s.termination = "gradient_tolerance";
      break;
    }
    Eigen::MatrixXd damped = a;
    damped.diagonal().array() += mu;
    const Eigen::VectorXd h = damped.ldlt().solve(-g);
    // The step on the full vector, clipped to the bounds.
    Eigen::VectorXd x_new = s.x;
    for (int k = 0; k < n; ++k) x_new[free[size_t(k)]] += h[k];
    x_new = Constrain(p, x_new);
    Eigen::VectorXd taken(n);
    for (int k = 0; k < n; ++k) {
      taken[k] = x_new[free[size_t(k)]] - s.x[free[size_t(k)]];
    }
    if (taken.norm() <= o.step_tolerance * (s.x.norm() + o.step_tolerance)) {
      s.termination = "step_tolerance";
      break;
    }
    ++s.iterations;
    const Eigen::VectorXd r_new =
        Evaluate(p, {x_new}, &s.evaluations, &s.evaluate_seconds)[0];
    const double cost_new = Cost(r_new);
    // Predicted decrease of the linear model for the step taken.
    const double predicted = -(g.dot(taken) + 0.5 * taken.dot(a * taken));
    const double rho = predicted > 0 ? (s.cost - cost_new) / predicted : -1.0;
    if (cost_new < s.cost && rho > 0) {
      s.x = x_new;
      r = r_new;
      s.cost = cost_new;
      ++s.accepted;
      fresh = true;
      mu *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3));
      nu = 2;
    } else {
      mu *= nu;
      nu *= 2;
    }
  }
  s.total_seconds = Seconds(begin);
  return s;
}

}  // namespace handtrack
