#include "handtrack/optim/pso.h"

#include <gtest/gtest.h>

#include <cmath>

#include "handtrack/util/error.h"

namespace handtrack {
namespace {

// A problem on [-5, 5]^dim with uniform starts.
PsoProblem Box(int dim, double bound,
               const std::function<double(const Eigen::VectorXd&)>& f) {
  PsoProblem p;
  p.dim = dim;
  p.lower = Eigen::VectorXd::Constant(dim, -bound);
  p.upper = Eigen::VectorXd::Constant(dim, bound);
  p.evaluate = [f](const std::vector<const Eigen::VectorXd*>& x,
                   std::vector<double>* out) {
    for (size_t i = 0; i < x.size(); ++i) (*out)[i] = f(*x[i]);
  };
  p.initialize = [dim, bound](std::vector<Particle>* particles, Rng& rng) {
    for (Particle& q : *particles) {
      q.x.resize(dim);
      for (int d = 0; d < dim; ++d) q.x[d] = rng.Uniform(-bound, bound);
    }
  };
  return p;
}

double Sphere(const Eigen::VectorXd& x) { return x.squaredNorm(); }

double Rosenbrock(const Eigen::VectorXd& x) {
  double s = 0;
  for (int i = 0; i + 1 < x.size(); ++i) {
    s += 100 * std::pow(x[i + 1] - x[i] * x[i], 2) + std::pow(1 - x[i], 2);
  }
  return s;
}

PsoOptions Plain(int particles, int generations) {
  PsoOptions o;
  o.particles = particles;
  o.generations = generations;
  o.rerandomize_every = 0;
  o.use_ages = false;
  return o;
}

TEST(Pso, AChangedObjectiveRescoresTheBests) {
  // Coarse to fine: a sphere about the origin for 10 generations, then one
  // about (1, 1, 1). Without the re-scoring, personal bests would keep
  // their old, lower energies and hold the swarm near the origin.
  const Eigen::VectorXd target = Eigen::VectorXd::Ones(3);
  bool fine = false;
  PsoProblem p = Box(3, 5.0, [&](const Eigen::VectorXd& x) {
    return fine ? (x - target).squaredNorm() : x.squaredNorm();
  });
  std::vector<int> asked;
  p.change_objective = [&](int g) {
    asked.push_back(g);
    if (g != 10) return false;
    fine = true;
    return true;
  };
  const PsoSummary s = MinimizePso(p, Plain(30, 60));
  ASSERT_EQ(asked.size(), 59u);
  EXPECT_EQ(asked.front(), 1);
  // One extra population and the overall best.
  EXPECT_EQ(s.evaluations, 30 * 60 + 30 + 1);
  EXPECT_LT((s.best_x - target).norm(), 1e-3);
  EXPECT_NEAR(s.best_f, (s.best_x - target).squaredNorm(), 1e-12);
  for (const Particle& q : s.particles) {
    EXPECT_NEAR(q.best_f, (q.best_x - target).squaredNorm(), 1e-12);
  }
}

TEST(Pso, MinimizesSphere) {
  const PsoProblem p = Box(5, 5.0, Sphere);
  const PsoSummary s = MinimizePso(p, Plain(40, 200));
  EXPECT_LT(s.best_f, 1e-8);
  EXPECT_LT(s.best_x.norm(), 1e-4);
  EXPECT_EQ(s.evaluations, 40 * 200);
  ASSERT_EQ(s.generation_best.size(), 200u);
  for (size_t g = 1; g < s.generation_best.size(); ++g) {
    EXPECT_LE(s.generation_best[g], s.generation_best[g - 1]);
  }
}

TEST(Pso, RecordsTheBestPositionOfEveryGeneration) {
  const PsoProblem p = Box(3, 5.0, Sphere);
  PsoOptions o = Plain(20, 15);
  EXPECT_TRUE(MinimizePso(p, o).generation_best_x.empty());
  o.record_positions = true;
  const PsoSummary s = MinimizePso(p, o);
  ASSERT_EQ(s.generation_best_x.size(), s.generation_best.size());
  for (size_t g = 0; g < s.generation_best.size(); ++g) {
    EXPECT_DOUBLE_EQ(Sphere(s.generation_best_x[g]), s.generation_best[g]);
  }
  EXPECT_EQ(s.generation_best_x.back(), s.best_x);
}

TEST(Pso, MinimizesRosenbrock) {
  const PsoProblem p = Box(2, 5.0, Rosenbrock);
  const PsoSummary s = MinimizePso(p, Plain(40, 400));
  EXPECT_LT(s.best_f, 1e-4);
  EXPECT_NEAR(s.best_x[0], 1.0, 0.02);
  EXPECT_NEAR(s.best_x[1], 1.0, 0.04);
}

TEST(Pso, RespectsBoundsWhenTheMinimumIsOutside) {
  // The unconstrained minimum (3, -3, 3) lies outside [-1, 1]^3 on two axes;
  // coordinate 2 is fixed by equal bounds.
  PsoProblem p = Box(3, 1.0, [](const Eigen::VectorXd& x) {
    return (x - Eigen::Vector3d(3, -3, 3)).squaredNorm();
  });
  p.lower[2] = p.upper[2] = 0.25;
  bool inside = true;
  const auto evaluate = p.evaluate;
  p.evaluate = [&](const std::vector<const Eigen::VectorXd*>& x,
                   std::vector<double>* f) {
    for (const auto* xi : x) {
      inside = inside && (xi->array() >= p.lower.array()).all() &&
               (xi->array() <= p.upper.array()).all() && (*xi)[2] == 0.25;
    }
    evaluate(x, f);
  };
  const PsoSummary s = MinimizePso(p, Plain(20, 60));
  EXPECT_TRUE(inside);
  EXPECT_NEAR(s.best_x[0], 1.0, 1e-9);
  EXPECT_NEAR(s.best_x[1], -1.0, 1e-9);
  EXPECT_EQ(s.best_x[2], 0.25);
}

TEST(Pso, ProjectKeepsPositionsFeasible) {
  // Minimize the distance to (2, 0) on the unit circle: the answer is (1, 0).
  PsoProblem p = Box(2, 3.0, [](const Eigen::VectorXd& x) {
    return (x - Eigen::Vector2d(2, 0)).squaredNorm();
  });
  p.project = [](Eigen::VectorXd* x) {
    if (x->norm() > 0) x->normalize();
  };
  double worst_norm_error = 0;
  const auto evaluate = p.evaluate;
  p.evaluate = [&](const std::vector<const Eigen::VectorXd*>& x,
                   std::vector<double>* f) {
    for (const auto* xi : x)
      worst_norm_error = std::max(worst_norm_error, std::abs(xi->norm() - 1));
    evaluate(x, f);
  };
  const PsoSummary s = MinimizePso(p, Plain(20, 100));
  EXPECT_LT(worst_norm_error, 1e-12);
  EXPECT_NEAR(s.best_x[0], 1.0, 1e-4);
}

TEST(Pso, SameSeedSameResult) {
  const PsoProblem p = Box(4, 5.0, Rosenbrock);
  PsoOptions o = Plain(30, 50);
  const PsoSummary a = MinimizePso(p, o), b = MinimizePso(p, o);
  EXPECT_EQ(a.best_f, b.best_f);
  EXPECT_EQ(a.best_x, b.best_x);
  o.seed = 2;
  EXPECT_NE(MinimizePso(p, o).best_x, a.best_x);
}

TEST(Pso, RerandomizesTheWorstAndResetsTheirAges) {
  PsoProblem p = Box(2, 5.0, Sphere);
  std::vector<int> counts;
  std::vector<double> worst_energy_seen, best_kept_energy;
  p.rerandomize = [&](const std::vector<int>& worst,
                      std::vector<Particle>* particles, Rng& rng) {
    counts.push_back(int(worst.size()));
    // Every handed-over particle is at least as bad as every kept one.
    double min_worst = INFINITY, max_kept = -INFINITY;
    std::vector<bool> is_worst(particles->size(), false);
    for (int i : worst) {
      is_worst[i] = true;
      min_worst = std::min(min_worst, (*particles)[i].f);
    }
    for (size_t i = 0; i < particles->size(); ++i) {
      if (!is_worst[i]) max_kept = std::max(max_kept, (*particles)[i].f);
    }
    worst_energy_seen.push_back(min_worst);
    best_kept_energy.push_back(max_kept);
    for (int i : worst) {
      (*particles)[i].x = Eigen::Vector2d(rng.Uniform(-5, 5), 0.0);
    }
  };
  PsoOptions o;
  o.particles = 10;
  o.generations = 10;  // re-randomizes before generations 3, 6 and 9
  o.max_age = 2;
  ParticleSwarm swarm(p, o);
  Rng rng(7);
  PsoSummary s;
  swarm.Initialize(rng);
  swarm.Evaluate(&s);
  for (int g = 1; g < o.generations; ++g) {
    if (g % 3 == 0) {
      swarm.Rerandomize(rng);
      int fresh = 0;
      for (const Particle& q : swarm.particles()) {
        EXPECT_LE(q.age, o.max_age);
        if (q.age == 0) {
          ++fresh;
          EXPECT_EQ(q.v.norm(), 0.0);
          EXPECT_EQ(q.x[1], 0.0);
          EXPECT_TRUE(std::isinf(q.best_f));
        }
      }
      EXPECT_EQ(fresh, 5);
    }
    swarm.Move(rng);
    swarm.Evaluate(&s);
  }
  EXPECT_EQ(counts, (std::vector<int>{5, 5, 5}));
  for (size_t k = 0; k < counts.size(); ++k) {
    EXPECT_GE(worst_energy_seen[k], best_kept_energy[k]);
  }
  // Survivors of all three rounds are capped at max_age.
  int capped = 0;
  for (const Particle& q : swarm.particles()) capped += q.age == o.max_age;
  EXPECT_GT(capped, 0);
}

TEST(Pso, AgeSwarmsAttractOnlyWithinTheirAge) {
  // Two particles of different ages, no inertia or cognitive pull: each
  // is its own swarm's best, so neither moves.
  PsoProblem p = Box(1, 5.0, Sphere);
  p.initialize = [](std::vector<Particle>* particles, Rng&) {
    (*particles)[0].x = Eigen::VectorXd::Constant(1, 1.0);
    (*particles)[1].x = Eigen::VectorXd::Constant(1, 3.0);
  };
  PsoOptions o;
  o.particles = 2;
  o.inertia = 0;
  o.cognitive = 0;
  ParticleSwarm swarm(p, o);
  Rng rng(1);
  PsoSummary s;
  swarm.Initialize(rng);
  swarm.Evaluate(&s);
  swarm.particles()[1].age = 1;
  swarm.Move(rng);
  EXPECT_EQ(swarm.particles()[1].x[0], 3.0);
  // Same age: the worse one is pulled towards the better.
  swarm.particles()[1].age = 0;
  swarm.Move(rng);
  EXPECT_LT(swarm.particles()[1].x[0], 3.0);
  EXPECT_EQ(swarm.particles()[0].x[0], 1.0);
}

TEST(Pso, GroupsSplitSwarmsLikeAges) {
  // Same age, different groups: neither particle is pulled by the other.
  PsoProblem p = Box(1, 5.0, Sphere);
  p.initialize = [](std::vector<Particle>* particles, Rng&) {
    (*particles)[0].x = Eigen::VectorXd::Constant(1, 1.0);
    (*particles)[1].x = Eigen::VectorXd::Constant(1, 3.0);
    (*particles)[1].group = 7;
  };
  PsoOptions o;
  o.particles = 2;
  o.inertia = 0;
  o.cognitive = 0;
  ParticleSwarm swarm(p, o);
  Rng rng(1);
  PsoSummary s;
  swarm.Initialize(rng);
  swarm.Evaluate(&s);
  swarm.Move(rng);
  EXPECT_EQ(swarm.particles()[1].x[0], 3.0);
  // Re-randomization keeps a particle's group unless the hook changes it.
  swarm.particles()[1].Reset(Eigen::VectorXd::Constant(1, 2.0));
  EXPECT_EQ(swarm.particles()[1].group, 7);
  swarm.particles()[1].group = 0;
  swarm.Evaluate(&s);
  swarm.Move(rng);
  EXPECT_LT(swarm.particles()[1].x[0], 2.0);
}

// A local search every 2 generations (not after the last): its result
// becomes the best and the holder's personal best, so the swarm is
// attracted to it; without local_every it is never called.
TEST(Pso, LocalSearchImprovesTheBestEveryFewGenerations) {
  PsoProblem p = Box(2, 5.0, Sphere);
  std::vector<int> calls;
  int generation = 0;
  p.evaluate = [&](const std::vector<const Eigen::VectorXd*>& x,
                   std::vector<double>* out) {
    ++generation;
    for (size_t i = 0; i < x.size(); ++i) (*out)[i] = Sphere(*x[i]);
  };
  p.local = [&](Eigen::VectorXd* x, double f) {
    calls.push_back(generation);
    EXPECT_EQ(Sphere(*x), f);
    *x *= 0.01;  // much nearer the minimum
    return Sphere(*x);
  };
  PsoOptions o = Plain(6, 7);
  o.local_every = 2;
  const PsoSummary s = MinimizePso(p, o);
  EXPECT_EQ(calls, (std::vector<int>{2, 4, 6}));
  EXPECT_LT(s.best_f, 1e-6);
  bool held = false;
  for (const Particle& q : s.particles) held |= q.best_f == s.best_f;
  EXPECT_TRUE(held);
  calls.clear();
  generation = 0;
  o.local_every = 0;
  MinimizePso(p, o);
  EXPECT_TRUE(calls.empty());
  o.local_every = -1;
  EXPECT_NE(o.Validate(), "");
}

TEST(Pso, RejectsBadOptionsAndProblems) {
  PsoOptions o;
  o.particles = 0;
  EXPECT_NE(o.Validate(), "");
  o = PsoOptions();
  o.rerandomize_fraction = 1.5;
  EXPECT_NE(o.Validate(), "");
  EXPECT_EQ(PsoOptions().Validate(), "");
  PsoProblem p = Box(2, 1.0, Sphere);
  p.lower[0] = 2.0;
  EXPECT_THROW(MinimizePso(p, PsoOptions()), Error);
  p = Box(2, 1.0, Sphere);
  p.evaluate = nullptr;
  EXPECT_THROW(MinimizePso(p, PsoOptions()), Error);
}

}  // namespace
}  // namespace handtrack
