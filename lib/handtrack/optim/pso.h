#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "handtrack/util/random.h"

namespace handtrack {

// Particle swarm optimization (Kennedy and Eberhart; the constriction
// coefficients of Clerc and Kennedy) with the extensions of the paper's
// model fitter, none of which knows what is being optimized:
//   - ages: particles of the same age form an independent swarm (social
//     attraction only towards the best of the same age); callers may
//     split swarms further by a group number;
//   - a per-generation `mutate` of a share of the particles;
//   - every `rerandomize_every` generations, ages grow (up to max_age) and
//     the worst share of the particles is handed to `rerandomize`, which
//     gives them new positions; those start again at age 0 with zero
//     velocity and forget their personal best.
// Deterministic for a seed: one random stream drives every decision, and
// the batch objective must be a pure function of the positions.
struct PsoOptions {
  int particles = 100;
  int generations = 30;          // evaluations of the whole population
  double inertia = 0.7298;       // w
  double cognitive = 1.4962;     // c1, towards the particle's own best
  double social = 1.4962;        // c2, towards its swarm's best
  double mutate_fraction = 0.5;  // share of particles mutated per generation
  int rerandomize_every = 3;     // 0 = never
  double rerandomize_fraction = 0.5;  // the worst share re-randomized
  bool use_ages = true;               // false: one swarm, no ages
  // Every local_every generations (0 = never; not after the last), the
  // best position so far goes to problem.local, a local search; an
  // improvement becomes that particle's position and personal best.
  int local_every = 0;
  int max_age = 3;  // A_max
  uint64_t seed = 1;
  // Keep the best position after every generation (for convergence plots).
  bool record_positions = false;

  std::string Validate() const;

  // Every field by name, for the options serializer (io/options_json.h):
  // calls v(name, self.field) for each, v(name, self.field, to_name,
  // from_name) for enums.
  template <typename Self, typename Visitor>
  static void Fields(Self& self, Visitor& v) {
    v("particles", self.particles);
    v("generations", self.generations);
    v("inertia", self.inertia);
    v("cognitive", self.cognitive);
    v("social", self.social);
    v("mutate_fraction", self.mutate_fraction);
    v("rerandomize_every", self.rerandomize_every);
    v("rerandomize_fraction", self.rerandomize_fraction);
    v("use_ages", self.use_ages);
    v("max_age", self.max_age);
    v("local_every", self.local_every);
    v("seed", self.seed);
    v("record_positions", self.record_positions);
  }
};

struct Particle {
  Eigen::VectorXd x;                                   // position
  Eigen::VectorXd v;                                   // velocity
  Eigen::VectorXd best_x;                              // personal best position
  double f = std::numeric_limits<double>::infinity();  // energy of x
  double best_f = std::numeric_limits<double>::infinity();
  int age = 0;
  // Particles of the same (age, group) form a swarm; the caller may set
  // groups (e.g. by where a start came from). Reset keeps the group.
  int group = 0;

  // Puts the particle at `position` as new: zero velocity, age 0, no
  // personal best until evaluated.
  void Reset(const Eigen::VectorXd& position);
};

// What to minimize. Positions are `dim`-vectors; lower/upper bound each
// coordinate (equal bounds fix a coordinate; infinite ones leave it free).
struct PsoProblem {
  int dim = 0;
  Eigen::VectorXd lower, upper;
  // Energies of a batch of positions (the whole population at once, so it
  // may render on a GPU or in parallel); must fill (*f)[i] for every x[i].
  std::function<void(const std::vector<const Eigen::VectorXd*>& x,
                     std::vector<double>* f)>
      evaluate;
  // Starting positions: called once with the whole population.
  std::function<void(std::vector<Particle>* particles, Rng& rng)> initialize;
  // Optional: maps a moved position back onto the feasible set after the
  // bounds are applied (e.g. renormalizes a quaternion).
  std::function<void(Eigen::VectorXd* x)> project;
  // Optional: adjusts an attractor to the particle before the velocity
  // update (e.g. picks the sign of a quaternion nearer the particle's).
  std::function<void(const Eigen::VectorXd& x, Eigen::VectorXd* attractor)>
      align;
  // Optional local search (PsoOptions::local_every): improves *x, whose
  // energy is f, and returns the energy of the result (at most f).
  std::function<double(Eigen::VectorXd* x, double f)> local;
  // Optional per-generation change of one particle's position.
  std::function<void(Eigen::VectorXd* x, Rng& rng)> mutate;
  // Optional: gives new positions to particles[worst[k]] (their energies
  // are those of the last generation; the others are untouched and may be
  // read, e.g. for crossover). Default: nothing is re-randomized.
  std::function<void(const std::vector<int>& worst,
                     std::vector<Particle>* particles, Rng& rng)>
      rerandomize;
  // Optional: called at the start of every generation g >= 1; returns true
  // when `evaluate` has just changed (e.g. to a finer model, coarse to
  // fine). Every personal best and the overall best are then re-scored with
  // it (ParticleSwarm::Rescore), so that the rest of the run compares
  // energies of one objective.
  std::function<bool(int generation)> change_objective;
};

struct PsoSummary {
  Eigen::VectorXd best_x;
  double best_f = std::numeric_limits<double>::infinity();
  std::vector<double> generation_best;  // best energy so far, per generation
  // The position of generation_best[g], when options.record_positions.
  std::vector<Eigen::VectorXd> generation_best_x;
  long evaluations = 0;
  double evaluate_seconds = 0.0;  // time inside problem.evaluate
  double total_seconds = 0.0;
  // The swarm after the last generation (e.g. for the best of each
  // swarm).
  std::vector<Particle> particles;
};

// The swarm itself, for callers that drive generations by hand.
class ParticleSwarm {
 public:
  ParticleSwarm(const PsoProblem& problem, const PsoOptions& options);

  std::vector<Particle>& particles() { return particles_; }
  const std::vector<Particle>& particles() const { return particles_; }

  // Calls problem.initialize and clamps/projects the result.
  void Initialize(Rng& rng);
  // Evaluates every particle and updates personal and overall bests.
  void Evaluate(PsoSummary* summary);
  // Re-evaluates every personal best and the overall best (one batch, with
  // the overall best last; counted in the summary's evaluations), for a
  // changed objective.
  void Rescore(PsoSummary* summary);
  // The PSO velocity and position update of every particle (but those
  // re-randomized since the last evaluation), then bounds and projection.
  void Move(Rng& rng);
  // problem.mutate on a random mutate_fraction of the particles.
  void Mutate(Rng& rng);
  // Ages grow, the worst rerandomize_fraction are re-randomized.
  void Rerandomize(Rng& rng);
  // Indices of particles by ascending energy f (ties by index).
  std::vector<int> RankByEnergy() const;

 private:
  void Constrain(Eigen::VectorXd* x) const;

  const PsoProblem& problem_;
  PsoOptions options_;
  std::vector<Particle> particles_;
  std::vector<bool> fresh_;  // re-randomized since the last evaluation
};

// Runs options.generations generations: initialize and evaluate, then
// repeatedly re-randomize (every rerandomize_every-th generation), move,
// mutate and evaluate. Throws on invalid options or problem.
PsoSummary MinimizePso(const PsoProblem& problem, const PsoOptions& options);

}  // namespace handtrack
