#include "handtrack/track/calibration.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "handtrack/hand/kinematics.h"
#include "handtrack/hand/skeleton.h"
#include "handtrack/util/error.h"
#include "handtrack/util/random.h"

namespace handtrack {

namespace {

// A confidently tracked frame: its RoI and pose.
struct Sample {
  long index = 0;
  DepthImage tile, unfilled_tile;  // as Roi's
  RenderView view;
  Eigen::Vector3d centre;
  Eigen::VectorXd pose;
  // The reinitializer's distribution for the RoI (when the tracker uses
  // one): a refit with another shape may need a pose far from `pose`.
  std::optional<PoseDistribution> distribution;
  // The fitter's level of detail for the sample at the starting size: every
  // candidate shape renders it (ModelFitter::MeshLevel), as a candidate
  // scored on a coarser mesh than another would gain or lose by the mesh.
  int level = 0;
};

// The share of the observed hand's pixels (those of r's tile nearer than
// z_bg) that r's fit explains to within tau: 1 - E / (tau * |observed|),
// in [0, 1]. Unlike TrackResult::confidence, whose pixels include the
// rendered hand's, the denominator does not grow with the hand's size, so
// passes with hands of different sizes compare on the same pixels.
double ObservedConfidence(const TrackResult& r, float z_bg, float tau) {
  long pixels = 0;
  for (float z : r.roi.tile.pixels()) pixels += z < z_bg;
  if (pixels == 0) return 0.0;
  return std::clamp(1.0 - r.energy / (double(tau) * double(pixels)), 0.0, 1.0);
}

// The shape parameters and where they go in the pose vector.
class ShapeParams {
 public:
  ShapeParams(const HandModel& hand, const CalibrationOptions& o) {
    const PoseLayout& layout = hand.layout();
    lower_ = {o.global_scale_min, o.global_scale_min};
    upper_ = {o.global_scale_max, o.global_scale_max};
    offsets_ = {-1, -2};  // global x, y
    digit_ = {false, false};
    for (int j = 0; j < hand.skeleton.NumJoints(); ++j) {
      const JointDef& def = hand.skeleton.joints[j];
      const int offset = layout.JointOffset(j);
      if (offset < 0) continue;
      const bool wanted = def.digit < 0
                              ? o.hand_scale
                              : (def.segment == 0 && o.digit_scales) ||
                                    (def.segment == 1 && o.segment_scales);
      if (!wanted) continue;
      const DofRange r = j < int(hand.limits.ranges.size())
                             ? hand.limits.ranges[j][kDofScale]
                             : DofRange{0, 0};
      const bool bounded = std::isfinite(r.min) && std::isfinite(r.max) &&
                           r.min > 0 && r.max > r.min;
      lower_.push_back(bounded ? r.min : 0.8);
      upper_.push_back(bounded ? r.max : 1.25);
      offsets_.push_back(offset + kDofScale);
      digit_.push_back(def.digit >= 0);
      if (def.digit >= 0 && def.segment == 0) {
        digit_params_.push_back(int(offsets_.size()) - 1);
        digit_of_.push_back(def.digit);
      }
    }
  }
  int Dim() const { return int(offsets_.size()); }
  // Indices of the digits' first-joint scales (the whole digit's length).
  const std::vector<int>& DigitParams() const { return digit_params_; }
  // The digit (JointDef::digit) of DigitParams()[k].
  int DigitOf(size_t k) const { return digit_of_[k]; }
  // `p` with entry i multiplied by `g` (within bounds).
  Eigen::VectorXd Scaled(const Eigen::VectorXd& p, int i, double g) const {
    Eigen::VectorXd out = p;
    out[i] = std::clamp(p[i] * g, lower_[size_t(i)], upper_[size_t(i)]);
    return out;
  }
  Eigen::VectorXd Lower() const {
    return Eigen::Map<const Eigen::VectorXd>(lower_.data(), Dim());
  }
  Eigen::VectorXd Upper() const {
    return Eigen::Map<const Eigen::VectorXd>(upper_.data(), Dim());
  }

  // Writes the parameters' scales into `theta` (with `sizes_only`, only
  // the global and the wrist's: those that resize the whole hand).
  void Apply(const Eigen::VectorXd& p, Eigen::VectorXd* theta,
             bool sizes_only = false) const {
    for (int i = 0; i < Dim(); ++i) {
      if (sizes_only && digit_[i]) continue;
      if (offsets_[i] == -1)
        (*theta)[PoseLayout::kGlobalScale] = p[i];
      else if (offsets_[i] == -2)
        (*theta)[PoseLayout::kGlobalScale + 1] = p[i];
      else
        (*theta)[offsets_[i]] = p[i];
    }
    (*theta)[PoseLayout::kGlobalScale + 2] =
        std::sqrt((*theta)[PoseLayout::kGlobalScale] *
                  (*theta)[PoseLayout::kGlobalScale + 1]);
  }
  // `p` with its global x and y scales multiplied by `g` (within bounds).
  Eigen::VectorXd ScaledGlobal(const Eigen::VectorXd& p, double g) const {
    Eigen::VectorXd out = p;
    for (int i = 0; i < Dim(); ++i) {
      if (offsets_[i] < 0) out[i] = std::clamp(p[i] * g, lower_[i], upper_[i]);
    }
    return out;
  }
  // `p` with its global x scale (the width: palm and everything across
  // the hand) multiplied by `g` (within bounds); the length held.
  Eigen::VectorXd ScaledWidth(const Eigen::VectorXd& p, double g) const {
    Eigen::VectorXd out = p;
    for (int i = 0; i < Dim(); ++i) {
      if (offsets_[i] == -1)
        out[i] = std::clamp(p[i] * g, lower_[i], upper_[i]);
    }
    return out;
  }
  // The parameters of `theta`'s scales.
  Eigen::VectorXd Read(const Eigen::VectorXd& theta) const {
    Eigen::VectorXd p(Dim());
    for (int i = 0; i < Dim(); ++i) {
      p[i] = offsets_[i] == -1   ? theta[PoseLayout::kGlobalScale]
             : offsets_[i] == -2 ? theta[PoseLayout::kGlobalScale + 1]
                                 : theta[offsets_[i]];
    }
    return p.cwiseMax(Lower()).cwiseMin(Upper());
  }

 private:
  std::vector<double> lower_, upper_;
  std::vector<int> offsets_;  // -1 / -2: global x / y scale
  std::vector<bool> digit_;   // a digit's joint (not the whole hand's)
  std::vector<int> digit_params_;
  std::vector<int> digit_of_;
};

// One plain swarm (no ages, mutation or re-randomization): the shape and
// local digit searches are small, smooth problems.
PsoOptions PlainSwarm(int particles, int generations) {
  PsoOptions pso;
  pso.particles = particles;
  pso.generations = generations;
  pso.use_ages = false;
  pso.mutate_fraction = 0;
  pso.rerandomize_every = 0;
  return pso;
}

// A free angle of the pose vector and its joint limits.
struct LocalDof {
  int offset = 0;
  double lower = 0, upper = 0;
};

// The free angles (flexion, abduction, twist with a non-empty range) of
// digit `digit`'s joints.
std::vector<LocalDof> DigitAngles(const HandModel& hand, int digit) {
  std::vector<LocalDof> out;
  for (int j = 0; j < hand.skeleton.NumJoints(); ++j) {
    const int offset = hand.layout().JointOffset(j);
    if (offset < 0 || hand.skeleton.joints[j].digit != digit) continue;
    for (int dof = kDofFlexion; dof < kNumJointDofs; ++dof) {
      const DofRange r = j < int(hand.limits.ranges.size())
                             ? hand.limits.ranges[j][dof]
                             : DofRange{-M_PI, M_PI};
      const double lo = std::isfinite(r.min) ? r.min : -M_PI;
      const double hi = std::isfinite(r.max) ? r.max : M_PI;
      if (hi > lo) out.push_back({offset + dof, lo, hi});
    }
  }
  return out;
}

// The mean of the keypoints of `theta`.
Eigen::Vector3d KeypointCentre(const HandModel& hand,
                               const Eigen::VectorXd& theta) {
  return KeypointPositions(
             ForwardKinematics(hand.skeleton, hand.layout(), theta))
      .rowwise()
      .mean();
}

// `pose` with the scales of `p`. The hand's size changes about its middle,
// not its wrist (held at the wrist, any smaller hand than the one the poses
// were fitted with would lose to it): the translation moves so that the
// keypoints' mean of `pose` with `p`'s sizes stays at `centre`. A digit's
// scales then change about its base, the palm held where it is; were they
// held about the keypoints' mean too, a longer finger would shift the
// whole hand and lose to the shape the poses were fitted with.
Eigen::VectorXd Reshaped(const HandModel& hand, const ShapeParams& params,
                         const Eigen::VectorXd& pose,
                         const Eigen::Vector3d& centre,
                         const Eigen::VectorXd& p) {
  Eigen::VectorXd theta = pose;
  params.Apply(p, &theta, /*sizes_only=*/true);
  theta.segment<3>(PoseLayout::kTranslation) +=
      centre - KeypointCentre(hand, theta);
  params.Apply(p, &theta);
  return theta;
}

// Summed golden energy of each parameter vector over the samples.
void ShapeEnergies(const HandModel& hand, const ShapeParams& params,
                   const std::vector<Sample>& samples,
                   const ModelFitter& fitter, DepthRenderer* renderer,
                   const std::vector<const Eigen::VectorXd*>& x,
                   std::vector<double>* f) {
  f->assign(x.size(), 0.0);
  std::vector<float> e;
  for (const Sample& s : samples) {
    fitter.UseMeshLevel(s.level);
    const Eigen::Vector3d centre = KeypointCentre(hand, s.pose);
    PoseBatch batch;
    for (const Eigen::VectorXd* p : x) {
      const Eigen::VectorXd theta = Reshaped(hand, params, s.pose, centre, *p);
      batch.Append(SkinningMatrices(
          hand.skeleton,
          ForwardKinematics(hand.skeleton, hand.layout(), theta)));
    }
    renderer->Energies(s.view, batch, s.tile, &e);
    for (size_t i = 0; i < x.size(); ++i) (*f)[i] += double(e[i]);
  }
}

// Each sample's pose with the shape of `p` (reshaped as in the shape
// step), then only the angles `dofs` refitted by a small swarm started at
// that pose; the summed best energy. The swarm's seed depends only on
// `seed` and the sample, so candidates differ by their shapes (common
// random numbers). With `fitted`, the samples get the refitted poses.
double LocalRefit(const HandModel& hand, const ShapeParams& params,
                  std::vector<Sample>* samples, const ModelFitter& fitter,
                  DepthRenderer* renderer, const Eigen::VectorXd& p,
                  const std::vector<LocalDof>& dofs, PsoOptions pso,
                  uint64_t seed, bool fitted) {
  double energy = 0;
  std::vector<float> e;
  for (size_t i = 0; i < samples->size(); ++i) {
    Sample& s = (*samples)[i];
    fitter.UseMeshLevel(s.level);
    const Eigen::VectorXd base =
        Reshaped(hand, params, s.pose, KeypointCentre(hand, s.pose), p);
    PsoProblem problem;
    problem.dim = int(dofs.size());
    problem.lower.resize(problem.dim);
    problem.upper.resize(problem.dim);
    Eigen::VectorXd start(problem.dim);
    for (int d = 0; d < problem.dim; ++d) {
      problem.lower[d] = dofs[size_t(d)].lower;
      problem.upper[d] = dofs[size_t(d)].upper;
      start[d] = base[dofs[size_t(d)].offset];
    }
    auto theta_of = [&](const Eigen::VectorXd& x) {
      Eigen::VectorXd theta = base;
      for (int d = 0; d < problem.dim; ++d)
        theta[dofs[size_t(d)].offset] = x[d];
      return theta;
    };
    problem.evaluate = [&](const std::vector<const Eigen::VectorXd*>& x,
                           std::vector<double>* f) {
      PoseBatch batch;
      for (const Eigen::VectorXd* xi : x) {
        batch.Append(SkinningMatrices(
            hand.skeleton,
            ForwardKinematics(hand.skeleton, hand.layout(), theta_of(*xi))));
      }
      renderer->Energies(s.view, batch, s.tile, &e);
      f->resize(x.size());
      for (size_t k = 0; k < x.size(); ++k) (*f)[k] = double(e[k]);
    };
    problem.initialize = [&](std::vector<Particle>* particles, Rng& rng) {
      for (size_t k = 0; k < particles->size(); ++k) {
        Eigen::VectorXd x = start;
        if (k > 0) {
          for (int d = 0; d < problem.dim; ++d) x[d] += rng.Uniform(-0.3, 0.3);
        }
        (*particles)[k].Reset(x);
      }
    };
    pso.seed = Rng(seed, uint64_t(i))();
    const PsoSummary r = MinimizePso(problem, pso);
    energy += r.best_f;
    if (fitted) s.pose = theta_of(r.best_x);
  }
  return energy;
}

}  // namespace

std::string CalibrationOptions::Validate() const {
  if (frames < 3) return StrCat("frames must be >= 3, got ", frames);
  if (!(min_confidence >= 0 && min_confidence <= 1)) {
    return StrCat("min_confidence must be in [0, 1], got ", min_confidence);
  }
  if (rounds < 0) return StrCat("rounds must be >= 0, got ", rounds);
  if (digit_rounds < 0) {
    return StrCat("digit_rounds must be >= 0, got ", digit_rounds);
  }
  if (local_rounds < 0) {
    return StrCat("local_rounds must be >= 0, got ", local_rounds);
  }
  if (local_particles < 2 || local_generations < 1) {
    return "local_particles must be >= 2 and local_generations >= 1";
  }
  for (double g : local_factors) {
    if (!(g > 0)) return StrCat("local factors must be positive, got ", g);
  }
  if (width_rounds < 0) {
    return StrCat("width_rounds must be >= 0, got ", width_rounds);
  }
  if (radius_rounds < 0) {
    return StrCat("radius_rounds must be >= 0, got ", radius_rounds);
  }
  for (double g : radius_factors) {
    if (!(g > 0)) return StrCat("radius factors must be positive, got ", g);
  }
  for (double g : width_factors) {
    if (!(g > 0)) return StrCat("width factors must be positive, got ", g);
  }
  for (double g : digit_factors) {
    if (!(g > 0)) return StrCat("digit factors must be positive, got ", g);
  }
  if (particles < 2 || generations < 1) {
    return "particles must be >= 2 and generations >= 1";
  }
  if (!(global_scale_min > 0 && global_scale_max > global_scale_min)) {
    return "global scale bounds must satisfy 0 < min < max";
  }
  if (!(scale_step > 0)) return "scale_step must be positive";
  if (start_scales.empty()) return "start_scales is empty";
  for (double s : start_scales) {
    if (!(s >= global_scale_min && s <= global_scale_max)) {
      return StrCat("start scale ", s, " is outside [", global_scale_min, ", ",
                    global_scale_max, "]");
    }
  }
  return "";
}

CalibrationResult CalibrateShape(Tracker* tracker,
                                 const std::function<DepthImage(long)>& frame,
                                 long count, const CalibrationOptions& o,
                                 const ProgressFn& progress) {
  const std::string problem = o.Validate();
  HT_CHECK(problem.empty(), "calibration: ", problem);
  HT_CHECK(count > 0, "calibration: no frames");
  // The tracker's hand; a radius search (step 2e) replaces it by `given`
  // with other radii (the same skeleton).
  const HandModel given = tracker->hand();
  const HandModel& hand = tracker->hand();
  const PoseLayout& layout = hand.layout();
  const ShapeParams params(hand, o);

  // 1. The first pass, once per starting size: the pass whose fits explain
  // most of the observed hand (ObservedConfidence summed, 0 for frames
  // without a fit) gives the frames and the starting size. A hand far from
  // the given one is tracked too wrongly at that size for the later refits
  // to recover.
  std::vector<Sample> tracked;
  double start_scale = 1.0, best_confidence = -1;
  const long work = count * long(o.start_scales.size()) + 2 +
                    long(o.digit_rounds) + long(o.local_rounds) +
                    long(o.width_rounds) + long(o.radius_rounds) +
                    long(o.rounds) * 2;
  long done = 0;
  for (const double scale : o.start_scales) {
    Eigen::VectorXd theta = layout.RestPose();
    theta.segment<3>(PoseLayout::kGlobalScale).setConstant(scale);
    tracker->SetShape(theta);
    tracker->Reset();
    std::vector<Sample> pass;
    double confidence = 0;
    for (long i = 0; i < count; ++i) {
      const TrackResult r = tracker->Track(frame(i));
      if (r.hand_found && !r.lost) {
        confidence +=
            ObservedConfidence(r, tracker->model()->background_depth(),
                               tracker->renderer().options().truncation);
      }
      if (r.hand_found && !r.lost && r.confidence >= o.min_confidence) {
        // The RoI is in the tracker's working frame; so must the pose be.
        pass.push_back({i, r.roi.tile, r.roi.unfilled_tile,
                        r.roi.View(tracker->camera()), r.roi.center,
                        tracker->WorkingPose(r.pose), std::nullopt});
      }
      if (progress) progress(++done, work);
    }
    if (confidence > best_confidence) {
      best_confidence = confidence;
      start_scale = scale;
      tracked = std::move(pass);
    }
  }
  CalibrationResult result;
  result.frames_tracked = long(tracked.size());
  if (tracked.empty()) {
    HT_THROW("no hand found in any frame (of ", count,
             ") with confidence >= ", o.min_confidence);
  }
  HT_CHECK(tracked.size() >= 3, "only ", tracked.size(), " of ", count,
           " frames were tracked with confidence >= ", o.min_confidence,
           "; calibration needs at least 3");
  // Spread over the tracked frames.
  std::vector<Sample> samples;
  const size_t k = std::min(tracked.size(), size_t(o.frames));
  for (size_t i = 0; i < k; ++i) {
    samples.push_back(tracked[(2 * i + 1) * tracked.size() / (2 * k)]);
    Sample& s = samples.back();
    result.frames.push_back(s.index);
    const ReinitModel& model = *tracker->model();
    if (model.Complete() && tracker->options().use_reinitializer) {
      s.distribution = model.Infer(s.unfilled_tile, s.view.OutputCamera(),
                                   Rng(o.seed, uint64_t(s.index))(),
                                   tracker->options().reinit_ablation);
    }
  }
  tracked.clear();

  DepthRenderer* renderer = &tracker->renderer();
  Eigen::VectorXd current = params.Read(layout.RestPose());
  current = params.ScaledGlobal(current, start_scale);
  {
    Eigen::VectorXd theta = layout.RestPose();
    params.Apply(current, &theta);
    tracker->SetShape(theta);
    for (Sample& s : samples) {
      s.level = tracker->fitter().MeshLevel(s.view, s.centre.z());
    }
  }
  {
    std::vector<double> f;
    ShapeEnergies(hand, params, samples, tracker->fitter(), renderer,
                  {&current}, &f);
    result.energy_start = f[0];
  }
  // Every sample's pose refitted with the shape of `p` from its pose
  // reshaped about its keypoints' mean; the summed energy. The seeds are
  // the same for every `p` (common random numbers), so that energies of
  // different shapes differ by the shapes more than by the search.
  auto refit = [&](const Eigen::VectorXd& p, std::vector<Sample>* fitted) {
    Eigen::VectorXd theta = layout.RestPose();
    params.Apply(p, &theta);
    tracker->SetShape(theta);
    double energy = 0;
    for (size_t i = 0; i < samples.size(); ++i) {
      Sample s = samples[i];
      s.pose = Reshaped(hand, params, s.pose, KeypointCentre(hand, s.pose), p);
      FitInputs in;
      in.observed = s.tile;
      in.view = s.view;
      in.roi_centre = s.centre;
      in.previous = &s.pose;
      if (s.distribution) in.distribution = &*s.distribution;
      in.mesh_level = s.level;
      const FitSummary fit = tracker->fitter().Fit(in, Rng(o.seed, i)());
      energy += fit.energy;
      if (fitted) {
        s.pose = fit.pose;
        (*fitted)[i] = std::move(s);
      }
    }
    return energy;
  };

  // 2. The overall size: held poses cannot tell it (poses fitted with a
  // hand of the wrong size compensate with depth and curl), so each
  // candidate scale refits every pose. A coarse grid, then a finer one
  // about the best.
  // Factors that the bounds clamp onto a size already tried are skipped:
  // the refits are deterministic, so they would score the same.
  double best_factor = 1.0, best_energy = refit(current, nullptr);
  std::vector<Eigen::VectorXd> tried = {current};
  auto try_factor = [&](double g) {
    const Eigen::VectorXd p = params.ScaledGlobal(current, g);
    for (const Eigen::VectorXd& t : tried) {
      if (t == p) return;
    }
    tried.push_back(p);
    const double e = refit(p, nullptr);
    if (e < best_energy) best_energy = e, best_factor = g;
  };
  for (double g = o.global_scale_min; g <= o.global_scale_max + 1e-9;
       g += o.scale_step) {
    if (std::abs(g - 1.0) > 1e-9) try_factor(g);
  }
  if (progress) progress(++done, work);
  const double coarse = best_factor;
  for (double g : {coarse - 0.6 * o.scale_step, coarse - 0.3 * o.scale_step,
                   coarse + 0.3 * o.scale_step, coarse + 0.6 * o.scale_step}) {
    try_factor(g);
  }
  current = params.ScaledGlobal(current, best_factor);
  refit(current, &samples);
  if (progress) progress(++done, work);

  // 2d. The width against the length (`width_rounds`): the size step
  // scales both together; the width alone, every pose refitted per
  // candidate, the best kept.
  for (int round = 0; round < o.width_rounds; ++round) {
    double best = refit(current, nullptr);
    Eigen::VectorXd best_p = current;
    for (const double g : o.width_factors) {
      const Eigen::VectorXd p = params.ScaledWidth(current, g);
      if (p == current) continue;
      const double e = refit(p, nullptr);
      if (e < best) best = e, best_p = p;
    }
    current = best_p;
    refit(current, &samples);
    if (progress) progress(++done, work);
  }

  // 2e. The digits' radii together (`radius_rounds`): a mesh change
  // (ScaleDigitRadii of the given hand), every pose refitted per
  // candidate, the best kept; the tracker keeps that hand.
  double radius = 1.0;
  for (int round = 0; round < o.radius_rounds; ++round) {
    double best = refit(current, nullptr), best_radius = radius;
    for (const double g : o.radius_factors) {
      tracker->SetHand(ScaleDigitRadii(
          given, std::vector<double>(DigitNames().size(), radius * g)));
      const double e = refit(current, nullptr);
      if (e < best) best = e, best_radius = radius * g;
    }
    radius = best_radius;
    tracker->SetHand(ScaleDigitRadii(
        given, std::vector<double>(DigitNames().size(), radius)));
    refit(current, &samples);
    if (progress) progress(++done, work);
  }

  // 2b. Each digit's length, as the size: held poses cannot tell it either
  // (a finger fitted too short straightens, one too long curls), so each
  // candidate refits every pose; one digit at a time, the others at their
  // best so far, `digit_rounds` times.
  for (int round = 0; round < o.digit_rounds; ++round) {
    double best = refit(current, nullptr);
    for (const int d : params.DigitParams()) {
      Eigen::VectorXd best_p = current;
      for (const double g : o.digit_factors) {
        const Eigen::VectorXd p = params.Scaled(current, d, g);
        if (p == current) continue;
        const double e = refit(p, nullptr);
        if (e < best) best = e, best_p = p;
      }
      current = best_p;
    }
    refit(current, &samples);
    if (progress) progress(++done, work);
  }

  // 2c. Each digit's length with only its own angles refitted: the cheap
  // local swarms let candidates be compared on the same frames with
  // little search noise. Then the overall size again about the result.
  if (o.local_rounds > 0) {
    const PsoOptions local = PlainSwarm(o.local_particles, o.local_generations);
    for (int round = 0; round < o.local_rounds; ++round) {
      const std::vector<int>& digits = params.DigitParams();
      for (size_t k = 0; k < digits.size(); ++k) {
        const std::vector<LocalDof> dofs = DigitAngles(hand, params.DigitOf(k));
        if (dofs.empty()) continue;
        const uint64_t seed = Rng(o.seed, 2000 + uint64_t(round) * 16 + k)();
        Eigen::VectorXd best_p = current;
        double best = LocalRefit(hand, params, &samples, tracker->fitter(),
                                 renderer, current, dofs, local, seed, false);
        for (const double g : o.local_factors) {
          const Eigen::VectorXd p = params.Scaled(current, digits[k], g);
          if (p == current) continue;
          const double e = LocalRefit(hand, params, &samples, tracker->fitter(),
                                      renderer, p, dofs, local, seed, false);
          if (e < best) best = e, best_p = p;
        }
        LocalRefit(hand, params, &samples, tracker->fitter(), renderer, best_p,
                   dofs, local, seed, true);
        current = best_p;
      }
      if (progress) progress(++done, work);
    }
    best_factor = 1.0;
    best_energy = refit(current, nullptr);
    tried = {current};
    for (double g : {1 - 0.6 * o.scale_step, 1 - 0.3 * o.scale_step,
                     1 + 0.3 * o.scale_step, 1 + 0.6 * o.scale_step}) {
      try_factor(g);  // about `current`
    }
    current = params.ScaledGlobal(current, best_factor);
    refit(current, &samples);
  }

  PsoOptions pso = PlainSwarm(o.particles, o.generations);
  for (int round = 0; round < o.rounds; ++round) {
    // 3a. Shape step: the poses held (reshaped about their middle).
    PsoProblem shape;
    shape.dim = params.Dim();
    shape.lower = params.Lower();
    shape.upper = params.Upper();
    shape.evaluate = [&](const std::vector<const Eigen::VectorXd*>& x,
                         std::vector<double>* f) {
      ShapeEnergies(hand, params, samples, tracker->fitter(), renderer, x, f);
    };
    const Eigen::VectorXd start = current;
    shape.initialize = [&](std::vector<Particle>* particles, Rng& rng) {
      for (size_t i = 0; i < particles->size(); ++i) {
        Eigen::VectorXd x = start;
        if (i > 0) {
          for (int d = 0; d < x.size(); ++d) {
            x[d] *= 1.0 + rng.Uniform(-0.08, 0.08);
          }
        }
        (*particles)[i].Reset(x);
      }
    };
    pso.seed = Rng(o.seed, uint64_t(round) + 1000)();
    current = MinimizePso(shape, pso).best_x;
    if (progress) progress(++done, work);
    // 3b. Pose step: each sample refitted with the shape.
    result.round_energy.push_back(refit(current, &samples));
    if (progress) progress(++done, work);
  }
  result.shape = layout.RestPose();
  params.Apply(current, &result.shape);
  result.size_ratio = HandSizeRatio(hand, result.shape);
  result.digit_radii.assign(DigitNames().size(), radius);
  tracker->SetShape(result.shape);
  tracker->Reset();
  return result;
}

HandModel ScaleDigitRadii(const HandModel& hand,
                          const std::vector<double>& factors) {
  HT_CHECK(factors.size() == DigitNames().size(),
           "ScaleDigitRadii: ", factors.size(), " factors for ",
           DigitNames().size(), " digits");
  for (double f : factors) {
    HT_CHECK(f > 0, "ScaleDigitRadii: factors must be positive, got ", f);
  }
  const Skeleton& skeleton = hand.skeleton;
  const int n = skeleton.NumJoints();
  // The bone of each digit joint: from it to its child in the same digit.
  std::vector<int> child(size_t(n), -1);
  for (int j = 0; j < n; ++j) {
    const int parent = skeleton.joints[j].parent;
    if (parent >= 0 && skeleton.joints[j].digit >= 0 &&
        skeleton.joints[parent].digit == skeleton.joints[j].digit) {
      child[size_t(parent)] = j;
    }
  }
  HandModel out = hand;
  const HandMesh& mesh = hand.mesh;
  for (int i = 0; i < mesh.NumVertices(); ++i) {
    const Eigen::Vector3d v = mesh.rest_vertices.col(i).cast<double>();
    Eigen::Vector3d move = Eigen::Vector3d::Zero();
    for (int k = 0; k < kMaxInfluences; ++k) {
      const double w = mesh.weights(k, i);
      const int j = mesh.joints(k, i);
      if (w <= 0 || child[size_t(j)] < 0) continue;
      const double f = factors[size_t(skeleton.joints[j].digit)];
      const Eigen::Vector3d a = skeleton.RestPosition(j);
      const Eigen::Vector3d axis =
          (skeleton.RestPosition(child[size_t(j)]) - a).normalized();
      // The part of v off the bone's line (the line, not the segment: the
      // length stays).
      Eigen::Vector3d off = v - a;
      off -= off.dot(axis) * axis;
      move += w * (f - 1) * off;
    }
    out.mesh.rest_vertices.col(i) = (v + move).cast<float>();
  }
  return out;
}

HandModel BakeShape(const HandModel& hand, const Eigen::VectorXd& shape) {
  const PoseLayout& layout = hand.layout();
  Eigen::VectorXd rest = layout.RestPose();
  for (int i = 0; i < 3; ++i) rest[PoseLayout::kGlobalScale + i] = shape[i];
  for (int j = 0; j < hand.skeleton.NumJoints(); ++j) {
    const int offset = layout.JointOffset(j);
    if (offset >= 0) rest[offset + kDofScale] = shape[offset + kDofScale];
  }
  const std::string bad = layout.Validate(rest);
  HT_CHECK(bad.empty(), "BakeShape: ", bad);
  const auto frames = ForwardKinematics(hand.skeleton, layout, rest);
  HandModel out = hand;
  out.mesh.rest_vertices =
      LinearBlendSkin(hand.mesh, SkinningMatrices(hand.skeleton, frames));
  for (int j = 0; j < hand.skeleton.NumJoints(); ++j) {
    out.skeleton.model_from_joint_rest[j].translation() =
        frames[j].translation();
  }
  out.skeleton.Validate();
  return out;
}

}  // namespace handtrack
