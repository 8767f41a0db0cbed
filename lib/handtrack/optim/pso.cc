#include "handtrack/optim/pso.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>

#include "handtrack/util/error.h"

namespace handtrack {
namespace {

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since)
      .count();
}

}  // namespace

std::string PsoOptions::Validate() const {
  if (particles < 1) return "particles must be >= 1";
  if (generations < 1) return "generations must be >= 1";
  if (!(inertia >= 0 && cognitive >= 0 && social >= 0)) {
    return "inertia, cognitive and social must be >= 0";
  }
  if (!(mutate_fraction >= 0 && mutate_fraction <= 1)) {
    return "mutate_fraction must be in [0, 1]";
  }
  if (rerandomize_every < 0) return "rerandomize_every must be >= 0";
  if (!(rerandomize_fraction >= 0 && rerandomize_fraction <= 1)) {
    return "rerandomize_fraction must be in [0, 1]";
  }
  if (max_age < 0) return "max_age must be >= 0";
  if (local_every < 0) return "local_every must be >= 0";
  return "";
}

void Particle::Reset(const Eigen::VectorXd& position) {  // keeps group
  x = position;
  v = Eigen::VectorXd::Zero(position.size());
  best_x = position;
  f = best_f = std::numeric_limits<double>::infinity();
  age = 0;
}

ParticleSwarm::ParticleSwarm(const PsoProblem& problem,
                             const PsoOptions& options)
    : problem_(problem), options_(options) {
  const std::string invalid = options.Validate();
  HT_CHECK(invalid.empty(), "PSO options: ", invalid);
  HT_CHECK(problem.dim > 0, "PSO problem: dim must be > 0");
  HT_CHECK(problem.lower.size() == problem.dim &&
               problem.upper.size() == problem.dim,
           "PSO problem: bounds must have ", problem.dim, " entries");
  HT_CHECK((problem.lower.array() <= problem.upper.array()).all(),
           "PSO problem: lower bounds must not exceed upper bounds");
  HT_CHECK(problem.evaluate && problem.initialize,
           "PSO problem: evaluate and initialize are required");
  particles_.resize(options.particles);
  fresh_.assign(particles_.size(), false);
}

void ParticleSwarm::Constrain(Eigen::VectorXd* x) const {
  *x = x->cwiseMax(problem_.lower).cwiseMin(problem_.upper);
  if (problem_.project) problem_.project(x);
}

void ParticleSwarm::Initialize(Rng& rng) {
  for (Particle& p : particles_) p.Reset(Eigen::VectorXd::Zero(problem_.dim));
  problem_.initialize(&particles_, rng);
  for (Particle& p : particles_) {
    HT_CHECK(p.x.size() == problem_.dim,
             "PSO initialize: a particle has the wrong dimension");
    Constrain(&p.x);
    p.v = Eigen::VectorXd::Zero(problem_.dim);
    p.best_x = p.x;
  }
}

void ParticleSwarm::Evaluate(PsoSummary* summary) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<const Eigen::VectorXd*> xs;
  xs.reserve(particles_.size());
  for (const Particle& p : particles_) xs.push_back(&p.x);
  std::vector<double> f(particles_.size(),
                        std::numeric_limits<double>::quiet_NaN());
  problem_.evaluate(xs, &f);
  std::fill(fresh_.begin(), fresh_.end(), false);
  summary->evaluate_seconds += Seconds(start);
  summary->evaluations += long(particles_.size());
  HT_CHECK(f.size() == particles_.size(),
           "PSO evaluate must return one energy per particle");
  for (size_t i = 0; i < particles_.size(); ++i) {
    Particle& p = particles_[i];
    // NaN energies count as infinitely bad.
    p.f = std::isnan(f[i]) ? std::numeric_limits<double>::infinity() : f[i];
    if (p.f < p.best_f) {
      p.best_f = p.f;
      p.best_x = p.x;
    }
    if (p.f < summary->best_f) {
      summary->best_f = p.f;
      summary->best_x = p.x;
    }
  }
  summary->generation_best.push_back(summary->best_f);
  if (options_.record_positions) {
    summary->generation_best_x.push_back(summary->best_x);
  }
}

void ParticleSwarm::Rescore(PsoSummary* summary) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<const Eigen::VectorXd*> xs;
  xs.reserve(particles_.size() + 1);
  for (const Particle& p : particles_) xs.push_back(&p.best_x);
  const bool have_best = summary->best_x.size() == problem_.dim;
  if (have_best) xs.push_back(&summary->best_x);
  std::vector<double> f(xs.size(), std::numeric_limits<double>::quiet_NaN());
  problem_.evaluate(xs, &f);
  summary->evaluate_seconds += Seconds(start);
  summary->evaluations += long(xs.size());
  HT_CHECK(f.size() == xs.size(),
           "PSO evaluate must return one energy per position");
  auto energy = [](double e) {
    return std::isnan(e) ? std::numeric_limits<double>::infinity() : e;
  };
  summary->best_f =
      have_best ? energy(f.back()) : std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < particles_.size(); ++i) {
    Particle& p = particles_[i];
    // Fresh particles have no personal best yet.
    if (fresh_[i]) continue;
    p.best_f = energy(f[i]);
    if (p.best_f < summary->best_f) {
      summary->best_f = p.best_f;
      summary->best_x = p.best_x;
    }
  }
}

void ParticleSwarm::Move(Rng& rng) {
  // The best personal best of every swarm: particles of one (age, group).
  auto swarm_of = [&](const Particle& p) {
    return std::make_pair(options_.use_ages ? p.age : 0, p.group);
  };
  std::map<std::pair<int, int>, int> swarm_best;
  for (int i = 0; i < int(particles_.size()); ++i) {
    if (fresh_[i]) continue;
    auto [it, inserted] = swarm_best.emplace(swarm_of(particles_[i]), i);
    if (!inserted && particles_[i].best_f < particles_[it->second].best_f) {
      it->second = i;
    }
  }
  // Whose personal best each particle follows; its own and the social
  // attractor are copied into buffers reused across particles (align may
  // flip their quaternions).
  std::vector<int> social(particles_.size());
  for (int i = 0; i < int(particles_.size()); ++i) {
    const auto it = swarm_best.find(swarm_of(particles_[i]));
    social[i] = it != swarm_best.end() ? it->second : i;
  }
  Eigen::VectorXd own(problem_.dim), best(problem_.dim), before(problem_.dim);
  for (int i = 0; i < int(particles_.size()); ++i) {
    if (fresh_[i]) continue;
    Particle& p = particles_[i];
    own = p.best_x;
    best = particles_[social[i]].best_x;
    if (problem_.align) {
      problem_.align(p.x, &own);
      problem_.align(p.x, &best);
    }
    for (int d = 0; d < problem_.dim; ++d) {
      const double r1 = rng.Uniform(), r2 = rng.Uniform();
      p.v[d] = options_.inertia * p.v[d] +
               options_.cognitive * r1 * (own[d] - p.x[d]) +
               options_.social * r2 * (best[d] - p.x[d]);
    }
    before = p.x;
    p.x += p.v;
    Constrain(&p.x);
    // Velocity stays consistent with the move actually made (zero along a
    // bound the particle hit).
    for (int d = 0; d < problem_.dim; ++d) {
      if (p.x[d] <= problem_.lower[d] || p.x[d] >= problem_.upper[d]) {
        p.v[d] = p.x[d] - before[d];
      }
    }
  }
}

void ParticleSwarm::Mutate(Rng& rng) {
  if (!problem_.mutate || options_.mutate_fraction <= 0) return;
  for (size_t i = 0; i < particles_.size(); ++i) {
    if (rng.Uniform() < options_.mutate_fraction && !fresh_[i]) {
      problem_.mutate(&particles_[i].x, rng);
      Constrain(&particles_[i].x);
    }
  }
}

std::vector<int> ParticleSwarm::RankByEnergy() const {
  std::vector<int> order(particles_.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return particles_[a].f < particles_[b].f;
  });
  return order;
}

void ParticleSwarm::Rerandomize(Rng& rng) {
  if (options_.use_ages) {
    for (Particle& p : particles_)
      p.age = std::min(p.age + 1, options_.max_age);
  }
  if (!problem_.rerandomize) return;
  const std::vector<int> order = RankByEnergy();
  const int count = int(
      std::lround(options_.rerandomize_fraction * double(particles_.size())));
  if (count <= 0) return;
  std::vector<int> worst(order.end() - count, order.end());
  problem_.rerandomize(worst, &particles_, rng);
  for (int i : worst) {
    Particle& p = particles_[i];
    HT_CHECK(p.x.size() == problem_.dim,
             "PSO rerandomize: a particle has the wrong dimension");
    Constrain(&p.x);
    p.Reset(p.x);
    fresh_[i] = true;
  }
}

PsoSummary MinimizePso(const PsoProblem& problem, const PsoOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  ParticleSwarm swarm(problem, options);
  Rng rng(options.seed);
  PsoSummary summary;
  swarm.Initialize(rng);
  swarm.Evaluate(&summary);
  for (int g = 1; g < options.generations; ++g) {
    if (problem.change_objective && problem.change_objective(g)) {
      swarm.Rescore(&summary);
    }
    // Re-randomization ranks by the energies just evaluated; the particles
    // it replaces sit out this generation's move and mutation.
    if (options.rerandomize_every > 0 && g % options.rerandomize_every == 0) {
      swarm.Rerandomize(rng);
    }
    swarm.Move(rng);
    swarm.Mutate(rng);
    swarm.Evaluate(&summary);
    if (problem.local && options.local_every > 0 &&
        (g + 1) % options.local_every == 0 && g + 1 < options.generations) {
      // The particle holding the best position so far takes the result.
      std::vector<Particle>& ps = swarm.particles();
      size_t holder = 0;
      for (size_t i = 1; i < ps.size(); ++i) {
        if (ps[i].best_f < ps[holder].best_f) holder = i;
      }
      Eigen::VectorXd x = summary.best_x;
      const double f = problem.local(&x, summary.best_f);
      if (f < summary.best_f) {
        summary.best_f = f;
        summary.best_x = x;
        Particle& p = ps[holder];
        p.x = p.best_x = x;
        p.f = p.best_f = f;
      }
    }
  }
  summary.particles = std::move(swarm.particles());  // the swarm is done
  summary.total_seconds = Seconds(start);
  return summary;
}

}  // namespace handtrack
