#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "handtrack/hand/hand_model.h"
#include "handtrack/hand/mesh_simplify.h"
#include "handtrack/hand/pose_perturbation.h"
#include "handtrack/image/image.h"
#include "handtrack/optim/levenberg_marquardt.h"
#include "handtrack/optim/pso.h"
#include "handtrack/reinit/reinit_model.h"
#include "handtrack/render/depth_renderer.h"
#include "handtrack/track/surface_terms.h"

namespace handtrack {

// The local refinement after the swarm (issue 16; docs/fitter.md).
enum class Refinement {
  kNone,  // the swarm's best, as the paper
  kLm,    // Levenberg-Marquardt on the truncated depth residuals
  kIcp,   // LM on ICP surface terms (SurfaceTerms), then as kLm
};
Refinement ParseRefinement(const std::string& name);  // "none", "lm", "icp"
std::string RefinementName(Refinement refinement);

// The paper's model fitter: PSO over the golden energy of the RoI, with
// per-generation finger adjustments, every-third-generation
// re-randomization of the worst particles (reinitializer draws, local
// perturbations, splicing) and particle ages (docs/fitter.md). Every
// extension can be switched off for ablations.
struct FitterOptions {
  // 100 particles x 30 generations, ages, A_max, seed (DefaultPso).
  PsoOptions pso = DefaultPso();

  // Per generation (pso.mutate_fraction of the particles): one digit
  // chosen uniformly; with probability abduction_share its base abduction
  // moves uniformly within +-abduction_deg, else one segment's flexion
  // within +-flexion_deg.
  bool adjust_fingers = true;
  double abduction_share = 0.25;
  double abduction_deg = 2.5;
  double flexion_deg = 10.0;

  // Every pso.rerandomize_every generations, the worst
  // pso.rerandomize_fraction are split into reinitializer draws, local
  // perturbations and splices by these shares (normalized).
  bool rerandomize = true;
  double reinit_share = 0.5;
  double perturb_share = 0.3;
  double splice_share = 0.2;
  // Not in the paper: reinitializer draws form one swarm per layer-1 bin
  // (within each age), so that draws of different bins converge to their
  // own modes instead of all following the first good score. Perturbations
  // join their source's swarm.
  bool swarm_per_bin = true;
  PerturbationOptions perturbation;

  // Particles' wrists stay within this distance (per axis) of the RoI
  // centre.
  double translation_range = 0.35;

  // After the swarm, `refine` polishes its best pose: with kLm,
  // Levenberg-Marquardt over the translation, a rotation increment and
  // every free joint angle, minimizing the golden energy itself written as
  // least squares (Residuals: r_i = sign(e_i) sqrt(2 min(|e_i|, tau)) per
  // pixel of the RoI tile, so 1/2 |r|^2 = E); the Jacobian by finite
  // differences with these steps, which also smooth the rasterization's
  // steps. The refined pose replaces the swarm's only when its golden
  // energy is lower.
  Refinement refine = Refinement::kNone;
  // Refined starts: the personal bests of the `refine_candidates` best
  // swarms (by their best energy; the overall best first); the lowest
  // golden energy after refinement wins. With kIcp, every start gets the
  // ICP stage and only the winner the golden-energy LM.
  int refine_candidates = 1;
  // Also during the swarm: every refine_every generations (0 = only
  // after it) the best so far is refined with refine_every_iterations
  // steps and, when better, replaces it (PsoOptions::local_every).
  int refine_every = 0;
  int refine_every_iterations = 3;
  LmOptions lm = DefaultLm();
  double refine_translation_step = 0.002;  // metres
  double refine_angle_step_deg = 1.0;      // joint angles and rotation
  // kIcp first runs icp_rounds rounds of ICP: the surface terms'
  // correspondences fixed at the current pose, then icp_iterations LM
  // steps on them (same coordinates and bounds as kLm; no rendering). With
  // icp_golden, the kLm refinement follows from the ICP pose when its golden
  // energy is lower than the start's (else from the start); the golden energy
  // accepts the result either way.
  int icp_rounds = 3;
  int icp_iterations = 5;
  bool icp_golden = true;
  // The surface terms are smooth (no rasterization), so their differences
  // are one-sided and finer, by this factor on the refinement's steps
  // (SYNTHETIC validation: as accurate as central differences at the full
  // steps, with half the evaluations).
  bool icp_central_differences = false;
  double icp_step_scale = 0.25;
  // The ICP steps' Jacobian by the chain rule (SurfaceTerms::Jacobian;
  // the two options above then only matter when this is off): one
  // evaluation of the surface terms per step instead of one per
  // coordinate.
  bool icp_analytic_jacobian = true;
  // A pose prior in the ICP steps: for each finger (not the thumb), the
  // residual icp_coupling_weight * (DIP flexion - icp_coupling_ratio * PIP
  // flexion), the two joints' anatomical coupling (weight in metres per
  // radian, against the data terms' metres; 0 = off).
  double icp_coupling_weight = 0.0;
  double icp_coupling_ratio = 2.0 / 3.0;
  SurfaceTermOptions surface;

  // Level of detail (issue 17; not in the paper): the hand's mesh is also
  // simplified to 1/r, 1/r^2, ... of its triangles (r = lod_level_ratio;
  // lod_levels meshes in all; 1 = the full mesh only; BuildMeshLevels), and
  // each fit renders the coarsest whose surface strays from the full mesh's
  // by at most lod_max_error_pixels tile pixels at the hand's scale and the
  // RoI centre's depth (SurfaceDeviation), so that triangles much smaller
  // than a pixel are not drawn. ICP surface terms always use the full mesh.
  int lod_levels = kDefaultLodLevels;
  double lod_level_ratio = kDefaultLodLevelRatio;
  double lod_max_error_pixels = kDefaultLodMaxErrorPixels;
  // Coarse to fine: the first round(lod_coarse_share * generations)
  // generations render the level lod_coarse_max_error_pixels picks; then
  // every personal best is re-scored with the level above (PsoProblem::
  // change_objective: one more population of renders) and the swarm goes
  // on with it. 0 = one level throughout.
  double lod_coarse_share = 0.0;
  double lod_coarse_max_error_pixels = 0.8;

  std::string Validate() const;

  // 10 iterations, central differences; the rest LmOptions' defaults.
  static LmOptions DefaultLm();

  // The paper's 100 x 30 with ages (A_max 3) and a gentler swarm than the
  // standard constriction coefficients (w 0.7298, c1 = c2 1.4962):
  // inertia 0.8, social 0.5, cognitive 1.4962. The paper only says
  // "standard PSO"; these won 5-6 points on the SYNTHETIC validation
  // split (docs/fitter.md).
  static PsoOptions DefaultPso();

  // Every field by name, for the options serializer (io/options_json.h):
  // calls v(name, self.field) for each, v(name, self.field, to_name,
  // from_name) for enums.
  template <typename Self, typename Visitor>
  static void Fields(Self& self, Visitor& v) {
    v("pso", self.pso);
    v("adjust_fingers", self.adjust_fingers);
    v("abduction_share", self.abduction_share);
    v("abduction_deg", self.abduction_deg);
    v("flexion_deg", self.flexion_deg);
    v("rerandomize", self.rerandomize);
    v("reinit_share", self.reinit_share);
    v("perturb_share", self.perturb_share);
    v("splice_share", self.splice_share);
    v("swarm_per_bin", self.swarm_per_bin);
    v("perturbation", self.perturbation);
    v("translation_range", self.translation_range);
    v("refine", self.refine, RefinementName, ParseRefinement);
    v("refine_candidates", self.refine_candidates);
    v("refine_every", self.refine_every);
    v("refine_every_iterations", self.refine_every_iterations);
    v("lm", self.lm);
    v("refine_translation_step", self.refine_translation_step);
    v("refine_angle_step_deg", self.refine_angle_step_deg);
    v("icp_rounds", self.icp_rounds);
    v("icp_iterations", self.icp_iterations);
    v("icp_golden", self.icp_golden);
    v("icp_central_differences", self.icp_central_differences);
    v("icp_step_scale", self.icp_step_scale);
    v("icp_analytic_jacobian", self.icp_analytic_jacobian);
    v("icp_coupling_weight", self.icp_coupling_weight);
    v("icp_coupling_ratio", self.icp_coupling_ratio);
    v("surface", self.surface);
    v("lod_levels", self.lod_levels);
    v("lod_level_ratio", self.lod_level_ratio);
    v("lod_max_error_pixels", self.lod_max_error_pixels);
    v("lod_coarse_share", self.lod_coarse_share);
    v("lod_coarse_max_error_pixels", self.lod_coarse_max_error_pixels);
  }
};

// One frame's problem.
struct FitInputs {
  DepthImage observed;  // the RoI tile, z_bg outside r2 and where invalid
  RenderView view;      // the RoI's box in the full camera image
  Eigen::Vector3d roi_centre = Eigen::Vector3d::Zero();
  // Pose to track from (the previous frame's result), if any.
  const Eigen::VectorXd* previous = nullptr;
  // Reinitializer distribution for this RoI, if any.
  const PoseDistribution* distribution = nullptr;
  // The level of detail to render (ModelFitter::MeshLevel; clamped to the
  // levels there are); negative: chosen by the hand's size in the tile.
  // A pinned level is rendered in every generation (no coarse ones).
  // Calibration pins it, so that candidate shapes of different sizes are
  // scored on the same mesh.
  int mesh_level = -1;
};

struct FitSummary {
  Eigen::VectorXd pose;                 // best pose found
  double energy = 0.0;                  // its golden energy
  std::vector<double> generation_best;  // best energy after each generation
  // The pose of generation_best[g], when options.pso.record_positions.
  std::vector<Eigen::VectorXd> generation_best_pose;
  long evaluations = 0;
  double render_seconds = 0.0;  // skinning + rendering + energies
  double total_seconds = 0.0;
  // The refinement (FitterOptions::refine), when it ran: the swarm's best
  // energy, the steps tried and taken, whether the refined pose replaced
  // the swarm's, its renders and time (also in the totals above).
  // With kIcp, icp_iterations of refine_iterations were ICP steps (they
  // render nothing).
  double swarm_energy = 0.0;
  int refine_iterations = 0;
  int icp_iterations = 0;
  int refine_accepted_steps = 0;
  bool refined = false;
  long refine_evaluations = 0;
  double refine_seconds = 0.0;
  // Triangles of the level of detail rendered (at the end), and of the
  // coarse generations' (FitterOptions::lod_coarse_share).
  int mesh_triangles = 0;
  int coarse_mesh_triangles = 0;
};

class ModelFitter {
 public:
  // `reinit` may be null (then no reinitializer draws). `renderer` must
  // outlive the fitter; its mesh is set to model.mesh. The shape (global
  // and joint scales) of every particle is taken from `shape`
  // (PoseLayout::Hand(); default: the rest pose's unit scales).
  ModelFitter(const HandModel& model, std::shared_ptr<const ReinitModel> reinit,
              DepthRenderer* renderer, const FitterOptions& options,
              const Eigen::VectorXd& shape = Eigen::VectorXd());

  const FitterOptions& options() const { return options_; }
  void set_options(const FitterOptions& options);
  // A new shape, as the constructor's `shape` (the renderer gets the full
  // mesh again); the levels of detail and the rest are kept.
  void set_shape(const Eigen::VectorXd& shape);

  // Fits the pose to inputs.observed. At least one of inputs.previous and
  // inputs.distribution (with a reinitializer) is required. Deterministic
  // for (options.pso.seed, seed).
  FitSummary Fit(const FitInputs& inputs, uint64_t seed) const;

  // From `start` (within the search box), the refinement of
  // options().refine (kIcp when it says so, else kLm): adds its cost to the
  // summary's evaluations, render_seconds and refine_* fields, and
  // replaces its pose and energy (setting `refined`) only when the refined
  // pose's golden energy is lower than `start_energy`.
  // `iterations` (> 0) overrides options().lm.max_iterations. With kIcp,
  // `icp` and `golden` pick its stages (ICP; the golden-energy LM when
  // options().icp_golden).
  void Refine(const FitInputs& inputs, const Eigen::VectorXd& start,
              double start_energy, FitSummary* summary, int iterations = 0,
              bool icp = true, bool golden = true) const;

  // The golden energy's residuals of each pose: per pixel of the tile
  // (row-major), with e = rendered - observed depth,
  // sign(e) sqrt(2 min(|e|, tau)); half their squared norm is E.
  std::vector<Eigen::VectorXd> Residuals(
      const std::vector<const Eigen::VectorXd*>& poses, const RenderView& view,
      const DepthImage& observed) const;

  // Residuals and Energies render the level of detail the last Fit chose
  // (the full mesh before any).
  // The golden energies of poses against a tile (as the fitter scores).
  std::vector<double> Energies(const std::vector<const Eigen::VectorXd*>& poses,
                               const RenderView& view,
                               const DepthImage& observed) const;

  // Building blocks, public for tests.
  void AdjustFinger(Eigen::VectorXd* theta, Rng& rng) const;
  void Splice(const Eigen::VectorXd& donor, Eigen::VectorXd* theta,
              Rng& rng) const;
  // Copies the shape's scales into theta and clamps joints to the limits.
  void ApplyShape(Eigen::VectorXd* theta) const;
  // The level of detail a fit of `view` with the hand at depth z renders
  // (0 = the full mesh; options().lod_*) for a surface error of at most
  // max_error_pixels (negative: options().lod_max_error_pixels), and its
  // mesh.
  int MeshLevel(const RenderView& view, double z,
                double max_error_pixels = -1.0) const;
  const HandMesh& LevelMesh(int level) const { return levels_.meshes[level]; }
  int NumMeshLevels() const { return levels_.NumLevels(); }
  // Sets the renderer's mesh to `level`'s (clamped to the levels there
  // are) unless it has it already; for callers that render with the
  // fitter's renderer themselves. Fit and set_shape set their own.
  void UseMeshLevel(int level) const;

 private:
  // The skinning matrices of poses, for the renderer (in batch_, valid
  // until the next call).
  const PoseBatch& Batch(
      const std::vector<const Eigen::VectorXd*>& poses) const;
  // A pose drawn from the reinitializer; *group receives its swarm.
  using Draw = std::function<Eigen::VectorXd(Rng& rng, int* group)>;
  // The refinement's coordinates around `start`: the translation, a
  // rotation increment and every free joint angle, with their bounds and
  // difference steps (no residuals yet), x at the start, and the pose of
  // an x.
  struct Coordinates {
    LmProblem problem;
    Eigen::VectorXd x0;
    std::vector<int> angles;  // the pose parameter of x[6 + k]
    std::function<Eigen::VectorXd(const Eigen::VectorXd&)> pose_of;
  };
  Coordinates RefineCoordinates(const FitInputs& inputs,
                                const Eigen::VectorXd& start) const;
  // The ICP stage from c.x0 on `terms` (their tile): icp_rounds rounds of
  // correspondences and LM steps on the surface terms and, with
  // icp_coupling_weight, the coupling prior; returns the x reached and
  // adds its steps to the summary.
  Eigen::VectorXd Icp(const Coordinates& c, SurfaceTerms* terms,
                      FitSummary* summary) const;
  // The search box: fixed scales, the wrist within translation_range of
  // roi_centre, joint angles within the limits.
  void SetBounds(const Eigen::Vector3d& roi_centre, PsoProblem* problem) const;
  // The every-third-generation step: the `worst` particles become
  // reinitializer draws (share `reinit_share`), perturbations of a better
  // particle's best or splices with one, by the options' shares.
  void Rerandomize(const std::vector<int>& worst, double reinit_share,
                   const Draw& draw, std::vector<Particle>* particles,
                   Rng& rng) const;

  HandModel model_;
  std::shared_ptr<const ReinitModel> reinit_;
  DepthRenderer* renderer_;
  SkinningChain chain_;  // model_'s skeleton
  MeshLevels levels_;
  int built_lod_levels_ = 0;         // options_.lod_levels of levels_
  double built_lod_ratio_ = 0.0;     // options_.lod_level_ratio of levels_
  mutable int renderer_level_ = -1;  // the level the renderer holds
  mutable PoseBatch batch_;          // Batch's
  FitterOptions options_;
  Eigen::VectorXd shape_;
  std::vector<int> global_params_;  // translation, rotation, wrist angles
  std::vector<int> finger_params_;  // digit joint angles
  struct DigitParams {
    int abduction = -1;         // base joint's abduction
    std::vector<int> flexions;  // proximal to distal
  };
  std::vector<DigitParams> digits_;
};

}  // namespace handtrack
