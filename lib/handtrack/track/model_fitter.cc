#include "handtrack/track/model_fitter.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>

#include "handtrack/hand/kinematics.h"
#include "handtrack/util/error.h"
#include "handtrack/util/parallel.h"

namespace handtrack {
namespace {

constexpr double kDeg = M_PI / 180.0;

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since)
      .count();
}

}  // namespace

Refinement ParseRefinement(const std::string& name) {
  if (name == "none") return Refinement::kNone;
  if (name == "lm") return Refinement::kLm;
  if (name == "icp") return Refinement::kIcp;
  HT_THROW("unknown refinement '", name, "' (none, lm or icp)");
}

std::string RefinementName(Refinement refinement) {
  switch (refinement) {
    case Refinement::kLm:
      return "lm";
    case Refinement::kIcp:
      return "icp";
    case Refinement::kNone:
      break;
  }
  return "none";
}

LmOptions FitterOptions::DefaultLm() {
  LmOptions lm;
  lm.max_iterations = 10;
  lm.central_differences = true;
  return lm;
}

PsoOptions FitterOptions::DefaultPso() {
  PsoOptions pso;
  pso.inertia = 0.8;
  pso.social = 0.5;
  return pso;
}

std::string FitterOptions::Validate() const {
  std::string pso_problem = pso.Validate();
  if (!pso_problem.empty()) return pso_problem;
  if (!(abduction_share >= 0 && abduction_share <= 1)) {
    return "abduction_share must be in [0, 1]";
  }
  if (!(abduction_deg >= 0 && flexion_deg >= 0)) {
    return "finger adjustments must be >= 0 degrees";
  }
  if (!(reinit_share >= 0 && perturb_share >= 0 && splice_share >= 0) ||
      reinit_share + perturb_share + splice_share <= 0) {
    return "re-randomization shares must be >= 0 and not all zero";
  }
  if (!(translation_range > 0)) return "translation_range must be > 0";
  const std::string lm_problem = lm.Validate();
  if (!lm_problem.empty()) return "lm: " + lm_problem;
  if (refine_candidates < 1) return "refine_candidates must be >= 1";
  if (refine_every < 0 || refine_every_iterations < 1) {
    return "refine_every must be >= 0 and refine_every_iterations >= 1";
  }
  if (!(refine_translation_step > 0 && refine_angle_step_deg > 0)) {
    return "refinement steps must be > 0";
  }
  if (icp_rounds < 1 || icp_iterations < 1) {
    return "icp_rounds and icp_iterations must be >= 1";
  }
  if (!(icp_step_scale > 0)) return "icp_step_scale must be > 0";
  if (!(icp_coupling_weight >= 0)) return "icp_coupling_weight must be >= 0";
  if (lod_levels < 1) return "lod_levels must be >= 1";
  if (!(lod_level_ratio > 1.0)) return "lod_level_ratio must be > 1";
  if (!(lod_max_error_pixels >= 0) || !(lod_coarse_max_error_pixels >= 0)) {
    return "lod_max_error_pixels and lod_coarse_max_error_pixels must be >= 0";
  }
  if (!(lod_coarse_share >= 0 && lod_coarse_share < 1)) {
    return "lod_coarse_share must be in [0, 1)";
  }
  const std::string surface_problem = surface.Validate();
  if (!surface_problem.empty()) return surface_problem;
  return perturbation.Validate();
}

ModelFitter::ModelFitter(const HandModel& model,
                         std::shared_ptr<const ReinitModel> reinit,
                         DepthRenderer* renderer, const FitterOptions& options,
                         const Eigen::VectorXd& shape)
    : model_(model),
      reinit_(std::move(reinit)),
      renderer_(renderer),
      chain_(model_.skeleton, model_.layout()) {
  HT_CHECK(renderer_ != nullptr, "model fitter: no renderer");
  set_options(options);
  const PoseLayout& layout = model_.layout();
  set_shape(shape);
  for (int i = 0; i < 3; ++i) global_params_.push_back(layout.kTranslation + i);
  for (int i = 0; i < 4; ++i) global_params_.push_back(layout.kRotation + i);
  const auto& joints = model_.skeleton.joints;
  digits_.resize(DigitNames().size());
  for (int j = 0; j < int(joints.size()); ++j) {
    const int offset = layout.JointOffset(j);
    if (offset < 0) continue;
    for (int dof = kDofFlexion; dof <= kDofTwist; ++dof) {
      (joints[j].digit < 0 ? global_params_ : finger_params_)
          .push_back(offset + dof);
    }
    if (joints[j].digit >= 0) {
      DigitParams& d = digits_[joints[j].digit];
      if (joints[j].segment == 0) d.abduction = offset + kDofAbduction;
      d.flexions.push_back(offset + kDofFlexion);
    }
  }
  for (const DigitParams& d : digits_) {
    HT_CHECK(d.abduction >= 0 && !d.flexions.empty(),
             "model fitter: a digit without articulated joints");
  }
}

void ModelFitter::set_options(const FitterOptions& options) {
  const std::string problem = options.Validate();
  HT_CHECK(problem.empty(), "fitter options: ", problem);
  options_ = options;
  if (options_.lod_levels != built_lod_levels_ ||
      options_.lod_level_ratio != built_lod_ratio_) {
    levels_ = BuildMeshLevels(model_.mesh, options_.lod_levels,
                              options_.lod_level_ratio);
    built_lod_levels_ = options_.lod_levels;
    built_lod_ratio_ = options_.lod_level_ratio;
    if (renderer_level_ >= 0) {
      renderer_level_ = -1;
      UseMeshLevel(0);
    }
  }
}

void ModelFitter::set_shape(const Eigen::VectorXd& shape) {
  const PoseLayout& layout = model_.layout();
  Eigen::VectorXd theta = shape.size() > 0 ? shape : layout.RestPose();
  const std::string bad_shape = layout.Validate(theta);
  HT_CHECK(bad_shape.empty(), "model fitter shape: ", bad_shape);
  shape_ = std::move(theta);
  UseMeshLevel(0);
}

int ModelFitter::MeshLevel(const RenderView& view, double z,
                           double max_error_pixels) const {
  const int n = levels_.NumLevels();
  if (n <= 1 || !(z > 0.0)) return 0;
  // Metres per tile pixel at depth z; the hand's scale as the geometric
  // mean of its global scales.
  const double pixel =
      view.box.Width() / double(view.width) * z / view.camera.fx;
  const Eigen::Vector3d s =
      shape_.segment<3>(PoseLayout::kGlobalScale).cwiseAbs();
  const double scale = std::cbrt(s.x() * s.y() * s.z());
  return ChooseMeshLevel(levels_, pixel, scale,
                         max_error_pixels >= 0.0
                             ? max_error_pixels
                             : options_.lod_max_error_pixels);
}

void ModelFitter::UseMeshLevel(int level) const {
  level = std::clamp(level, 0, levels_.NumLevels() - 1);
  if (level == renderer_level_) return;
  renderer_->SetMesh(levels_.meshes[level]);
  renderer_level_ = level;
}

void ModelFitter::ApplyShape(Eigen::VectorXd* theta) const {
  const PoseLayout& layout = model_.layout();
  theta->segment<3>(layout.kGlobalScale) =
      shape_.segment<3>(layout.kGlobalScale);
  for (int j = 0; j < model_.skeleton.NumJoints(); ++j) {
    const int offset = layout.JointOffset(j);
    if (offset >= 0) (*theta)[offset + kDofScale] = shape_[offset + kDofScale];
  }
  model_.limits.Clamp(layout, theta);
  Eigen::Quaterniond q = layout.Rotation(*theta);
  if (q.norm() < 1e-12) q = Eigen::Quaterniond::Identity();
  layout.SetRotation(q.normalized(), theta);
}

void ModelFitter::AdjustFinger(Eigen::VectorXd* theta, Rng& rng) const {
  const DigitParams& d = digits_[rng.UniformInt(int(digits_.size()))];
  if (rng.Uniform() < options_.abduction_share) {
    (*theta)[d.abduction] +=
        rng.Uniform(-options_.abduction_deg, options_.abduction_deg) * kDeg;
  } else {
    (*theta)[d.flexions[rng.UniformInt(int(d.flexions.size()))]] +=
        rng.Uniform(-options_.flexion_deg, options_.flexion_deg) * kDeg;
  }
}

void ModelFitter::Splice(const Eigen::VectorXd& donor, Eigen::VectorXd* theta,
                         Rng& rng) const {
  const std::vector<int>& part =
      rng.Uniform() < 0.5 ? global_params_ : finger_params_;
  for (int i : part) (*theta)[i] = donor[i];
}

const PoseBatch& ModelFitter::Batch(
    const std::vector<const Eigen::VectorXd*>& poses) const {
  const int n = int(poses.size());
  const int num_joints = model_.skeleton.NumJoints();
  // Reused across calls: a population's matrices are 100 kB, zeroed and
  // freed 30 times a frame otherwise.
  PoseBatch& batch = batch_;
  batch.num_poses = n;
  batch.num_joints = num_joints;
  batch.matrices.resize(size_t(n) * num_joints);
  ParallelFor(
      0, n, renderer_->options().num_threads,
      [&](long p, int) {
        chain_.Matrices(*poses[p],
                        batch.matrices.data() + size_t(p) * num_joints);
      },
      8);
  return batch;
}

std::vector<double> ModelFitter::Energies(
    const std::vector<const Eigen::VectorXd*>& poses, const RenderView& view,
    const DepthImage& observed) const {
  std::vector<float> energies;
  // Each pose's matrices are made where it is rendered.
  renderer_->EnergiesOf(
      view, int(poses.size()), model_.skeleton.NumJoints(),
      [&](int p, SkinMatrix* out) { chain_.Matrices(*poses[p], out); },
      observed, &energies);
  return std::vector<double>(energies.begin(), energies.end());
}

std::vector<Eigen::VectorXd> ModelFitter::Residuals(
    const std::vector<const Eigen::VectorXd*>& poses, const RenderView& view,
    const DepthImage& observed) const {
  std::vector<DepthImage> depths;
  renderer_->Render(view, Batch(poses), &depths, nullptr);
  const float tau = renderer_->options().truncation;
  std::vector<Eigen::VectorXd> out(depths.size());
  for (size_t p = 0; p < depths.size(); ++p) {
    const std::vector<float>& rendered = depths[p].pixels();
    const std::vector<float>& seen = observed.pixels();
    HT_CHECK(rendered.size() == seen.size(),
             "model fitter: rendered and observed tiles differ in size");
    out[p].resize(Eigen::Index(seen.size()));
    for (size_t i = 0; i < seen.size(); ++i) {
      const float e = std::clamp(rendered[i] - seen[i], -tau, tau);
      // Most of a tile is background in both.
      out[p][Eigen::Index(i)] =
          e == 0 ? 0.0 : std::copysign(std::sqrt(2 * std::abs(e)), e);
    }
  }
  return out;
}

ModelFitter::Coordinates ModelFitter::RefineCoordinates(
    const FitInputs& inputs, const Eigen::VectorXd& start) const {
  const PoseLayout& layout = model_.layout();
  PsoProblem box;
  SetBounds(inputs.roi_centre, &box);
  // The coordinates: the translation, a rotation increment (a rotation
  // vector applied after the start's rotation) and every free angle.
  std::vector<int> angles;
  for (int i = 0; i < layout.Size(); ++i) {
    const bool global = i < layout.kRotation + 4;
    if (!global && box.lower[i] < box.upper[i]) angles.push_back(i);
  }
  Coordinates c;
  c.angles = angles;
  LmProblem& problem = c.problem;
  problem.dim = 6 + int(angles.size());
  problem.residuals = inputs.observed.width() * inputs.observed.height();
  problem.lower.resize(problem.dim);
  problem.upper.resize(problem.dim);
  problem.steps.resize(problem.dim);
  c.x0.resize(problem.dim);
  const double angle_step = options_.refine_angle_step_deg * kDeg;
  for (int i = 0; i < 3; ++i) {
    problem.lower[i] = box.lower[layout.kTranslation + i];
    problem.upper[i] = box.upper[layout.kTranslation + i];
    problem.steps[i] = options_.refine_translation_step;
    c.x0[i] = start[layout.kTranslation + i];
    problem.lower[3 + i] = -M_PI / 2;
    problem.upper[3 + i] = M_PI / 2;
    problem.steps[3 + i] = angle_step;
    c.x0[3 + i] = 0;
  }
  for (size_t k = 0; k < angles.size(); ++k) {
    const int d = 6 + int(k);
    problem.lower[d] = box.lower[angles[k]];
    problem.upper[d] = box.upper[angles[k]];
    problem.steps[d] = angle_step;
    c.x0[d] = start[angles[k]];
  }
  Eigen::Quaterniond q0 = layout.Rotation(start);
  q0 = q0.norm() < 1e-12 ? Eigen::Quaterniond::Identity() : q0.normalized();
  c.pose_of = [&layout, start, q0, angles](const Eigen::VectorXd& x) {
    Eigen::VectorXd theta = start;
    theta.segment<3>(layout.kTranslation) = x.head<3>();
    const Eigen::Vector3d w = x.segment<3>(3);
    const double a = w.norm();
    const Eigen::Quaterniond dq =
        a > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(a, w / a))
              : Eigen::Quaterniond::Identity();
    layout.SetRotation((q0 * dq).normalized(), &theta);
    for (size_t k = 0; k < angles.size(); ++k) {
      theta[angles[k]] = x[6 + Eigen::Index(k)];
    }
    return theta;
  };
  return c;
}

Eigen::VectorXd ModelFitter::Icp(const Coordinates& c, SurfaceTerms* terms,
                                 FitSummary* summary) const {
  // The coupling prior's rows: (x index of the DIP, of the PIP) per finger.
  std::vector<std::pair<int, int>> coupled;
  if (options_.icp_coupling_weight > 0) {
    const PoseLayout& layout = model_.layout();
    auto coordinate = [&](const std::string& joint) {
      const int i = layout.JointOffset(FindJoint(joint)) + kDofFlexion;
      const auto it = std::find(c.angles.begin(), c.angles.end(), i);
      return it == c.angles.end() ? -1 : 6 + int(it - c.angles.begin());
    };
    for (size_t d = 1; d < DigitNames().size(); ++d) {
      const int dip = coordinate(DigitNames()[d] + "_dip");
      const int pip = coordinate(DigitNames()[d] + "_pip");
      if (dip >= 0 && pip >= 0) coupled.emplace_back(dip, pip);
    }
  }
  const double weight = options_.icp_coupling_weight;
  const double ratio = options_.icp_coupling_ratio;
  const int prior_rows = int(coupled.size());
  LmProblem icp = c.problem;
  icp.evaluate = [&](const std::vector<const Eigen::VectorXd*>& x,
                     std::vector<Eigen::VectorXd>* r) {
    r->clear();
    for (const Eigen::VectorXd* xi : x) {
      Eigen::VectorXd surface = terms->Residuals(c.pose_of(*xi));
      if (prior_rows == 0) {
        r->push_back(std::move(surface));
        continue;
      }
      Eigen::VectorXd all(surface.size() + prior_rows);
      all.head(surface.size()) = surface;
      for (int k = 0; k < prior_rows; ++k) {
        const auto [dip, pip] = coupled[size_t(k)];
        all[surface.size() + k] = weight * ((*xi)[dip] - ratio * (*xi)[pip]);
      }
      r->push_back(std::move(all));
    }
  };
  if (options_.icp_analytic_jacobian) {
    icp.jacobian = [&](const Eigen::VectorXd& x, Eigen::MatrixXd* j) {
      Eigen::MatrixXd surface =
          terms->Jacobian(DifferentiateSkinning(model_, c.pose_of, x));
      if (prior_rows == 0) {
        *j = std::move(surface);
        return;
      }
      j->setZero(surface.rows() + prior_rows, surface.cols());
      j->topRows(surface.rows()) = surface;
      for (int k = 0; k < prior_rows; ++k) {
        const auto [dip, pip] = coupled[size_t(k)];
        (*j)(surface.rows() + k, dip) = weight;
        (*j)(surface.rows() + k, pip) = -weight * ratio;
      }
    };
  }
  LmOptions icp_options = options_.lm;
  icp_options.max_iterations = options_.icp_iterations;
  icp_options.central_differences = options_.icp_central_differences;
  icp.steps *= options_.icp_step_scale;
  Eigen::VectorXd x = c.x0;
  for (int round = 0; round < options_.icp_rounds; ++round) {
    terms->Correspond(c.pose_of(x));
    if (terms->NumDataPoints() == 0) break;
    icp.residuals = terms->NumResiduals() + prior_rows;
    const LmSummary s = MinimizeLm(icp, x, icp_options);
    x = s.x;
    summary->icp_iterations += s.iterations;
    summary->refine_iterations += s.iterations;
    summary->refine_accepted_steps += s.accepted;
  }
  return x;
}

void ModelFitter::Refine(const FitInputs& inputs, const Eigen::VectorXd& start,
                         double start_energy, FitSummary* summary,
                         int iterations, bool icp_stage,
                         bool golden_stage) const {
  const auto begin = std::chrono::steady_clock::now();
  const Coordinates c = RefineCoordinates(inputs, start);
  LmProblem problem = c.problem;
  problem.evaluate = [&](const std::vector<const Eigen::VectorXd*>& x,
                         std::vector<Eigen::VectorXd>* r) {
    std::vector<Eigen::VectorXd> poses;
    for (const Eigen::VectorXd* xi : x) poses.push_back(c.pose_of(*xi));
    std::vector<const Eigen::VectorXd*> ptrs;
    for (const Eigen::VectorXd& pose : poses) ptrs.push_back(&pose);
    *r = Residuals(ptrs, inputs.view, inputs.observed);
  };
  LmOptions lm_options = options_.lm;
  if (iterations > 0) lm_options.max_iterations = iterations;
  Eigen::VectorXd from = c.x0;
  double from_energy = start_energy;
  Eigen::VectorXd refined = start;
  double energy = start_energy;
  long renders = 0;
  double render_seconds = 0;
  auto golden = [&](const Eigen::VectorXd& pose) {
    const auto t = std::chrono::steady_clock::now();
    const double e = Energies({&pose}, inputs.view, inputs.observed).front();
    ++renders;
    render_seconds += Seconds(t);
    return e;
  };
  if (options_.refine == Refinement::kIcp && icp_stage) {
    // ICP: correspondences at the current pose, then LM steps on the
    // surface terms; the golden energy judges the result.
    SurfaceTerms terms(model_, inputs.observed, inputs.view.OutputCamera(),
                       renderer_->options().background_depth, options_.surface);
    const Eigen::VectorXd x = Icp(c, &terms, summary);
    const Eigen::VectorXd pose = c.pose_of(x);
    const double e = golden(pose);
    if (e < from_energy) {
      from = x;
      from_energy = e;
      refined = pose;
      energy = e;
    }
  }
  if (golden_stage &&
      (options_.refine != Refinement::kIcp || options_.icp_golden)) {
    const LmSummary lm = MinimizeLm(problem, from, lm_options);
    summary->refine_iterations += lm.iterations;
    summary->refine_accepted_steps += lm.accepted;
    renders += lm.evaluations;
    render_seconds += lm.evaluate_seconds;
    if (lm.accepted > 0) {
      const Eigen::VectorXd pose = c.pose_of(lm.x);
      const double e = golden(pose);
      if (e < energy) {
        refined = pose;
        energy = e;
      }
    }
  }
  summary->refine_evaluations += renders;
  summary->evaluations += renders;
  summary->render_seconds += render_seconds;
  if (energy < start_energy) {
    summary->pose = refined;
    summary->energy = energy;
    summary->refined = true;
  }
  summary->refine_seconds += Seconds(begin);
}

void ModelFitter::SetBounds(const Eigen::Vector3d& roi_centre,
                            PsoProblem* problem) const {
  const PoseLayout& layout = model_.layout();
  const int dim = layout.Size();
  problem->lower = Eigen::VectorXd::Constant(dim, -M_PI);
  problem->upper = Eigen::VectorXd::Constant(dim, M_PI);
  problem->lower.segment<3>(layout.kGlobalScale) =
      problem->upper.segment<3>(layout.kGlobalScale) =
          shape_.segment<3>(layout.kGlobalScale);
  for (int i = 0; i < 3; ++i) {
    problem->lower[layout.kTranslation + i] =
        roi_centre[i] - options_.translation_range;
    problem->upper[layout.kTranslation + i] =
        roi_centre[i] + options_.translation_range;
  }
  problem->lower.segment<4>(layout.kRotation).setConstant(-1.0);
  problem->upper.segment<4>(layout.kRotation).setConstant(1.0);
  for (int j = 0; j < model_.skeleton.NumJoints(); ++j) {
    const int offset = layout.JointOffset(j);
    if (offset < 0) continue;
    problem->lower[offset] = problem->upper[offset] = shape_[offset];
    for (int dof = kDofFlexion; dof <= kDofTwist; ++dof) {
      if (j < int(model_.limits.ranges.size())) {
        problem->lower[offset + dof] =
            std::max(-M_PI, model_.limits.ranges[j][dof].min);
        problem->upper[offset + dof] =
            std::min(M_PI, model_.limits.ranges[j][dof].max);
      }
    }
  }
}

void ModelFitter::Rerandomize(const std::vector<int>& worst,
                              double reinit_share, const Draw& draw,
                              std::vector<Particle>* particles,
                              Rng& rng) const {
  std::vector<bool> is_worst(particles->size(), false);
  for (int i : worst) is_worst[i] = true;
  std::vector<int> good;
  for (int i = 0; i < int(particles->size()); ++i) {
    if (!is_worst[i]) good.push_back(i);
  }
  if (good.empty()) good.push_back(0);
  // Perturbations start from, and splices take the other half from,
  // the personal best of a random particle of the better half.
  int picked_group = 0;
  auto pick = [&](Rng& r) {
    const Particle& source = (*particles)[good[r.UniformInt(int(good.size()))]];
    picked_group = source.group;
    return source.best_x;
  };

  std::vector<Particle*> targets;
  for (int i : worst) targets.push_back(&(*particles)[i]);
  // A splice keeps the particle's own other half.
  std::vector<Eigen::VectorXd> own;
  for (Particle* p : targets) own.push_back(p->x);
  const double total =
      reinit_share + options_.perturb_share + options_.splice_share;
  for (size_t k = 0; k < targets.size(); ++k) {
    const double u = rng.Uniform() * total;
    Eigen::VectorXd theta;
    int group = targets[k]->group;
    if (u < reinit_share) {
      theta = draw(rng, &group);
    } else if (u < reinit_share + options_.perturb_share) {
      theta = PerturbPose(pick(rng), options_.perturbation, model_.limits, rng);
      group = picked_group;
    } else {
      // A splice keeps its own swarm.
      theta = own[k];
      Splice(pick(rng), &theta, rng);
    }
    ApplyShape(&theta);
    targets[k]->x = theta;
    targets[k]->group = group;
  }
}

FitSummary ModelFitter::Fit(const FitInputs& inputs, uint64_t seed) const {
  const auto start = std::chrono::steady_clock::now();
  const PoseLayout& layout = model_.layout();
  const int dim = layout.Size();
  const bool have_reinit = reinit_ != nullptr &&
                           inputs.distribution != nullptr &&
                           !inputs.distribution->bins.empty();
  HT_CHECK(inputs.previous != nullptr || have_reinit,
           "model fitter: needs a previous pose or a reinitializer "
           "distribution");
  HT_CHECK(inputs.observed.width() == inputs.view.width &&
               inputs.observed.height() == inputs.view.height,
           "model fitter: observed tile is ", inputs.observed.width(), "x",
           inputs.observed.height(), ", the view ", inputs.view.width, "x",
           inputs.view.height);
  Eigen::VectorXd previous;
  if (inputs.previous != nullptr) {
    const std::string bad = layout.Validate(*inputs.previous);
    HT_CHECK(bad.empty(), "model fitter: previous pose: ", bad);
    previous = *inputs.previous;
    ApplyShape(&previous);
  }
  const int level = inputs.mesh_level >= 0
                        ? std::min(inputs.mesh_level, levels_.NumLevels() - 1)
                        : MeshLevel(inputs.view, inputs.roi_centre.z());
  // At least the last generation renders the fine level.
  const int coarse_generations = std::min(
      int(std::lround(options_.lod_coarse_share * options_.pso.generations)),
      options_.pso.generations - 1);
  // A pinned level is rendered throughout.
  const int coarse_level =
      coarse_generations > 0 && inputs.mesh_level < 0
          ? std::max(level, MeshLevel(inputs.view, inputs.roi_centre.z(),
                                      options_.lod_coarse_max_error_pixels))
          : level;
  UseMeshLevel(coarse_level);

  PsoProblem problem;
  problem.dim = dim;
  SetBounds(inputs.roi_centre, &problem);
  const Eigen::VectorXd lower = problem.lower, upper = problem.upper;
  auto clamp = [&](Eigen::VectorXd* x) {
    *x = x->cwiseMax(lower).cwiseMin(upper);
  };

  problem.evaluate = [&](const std::vector<const Eigen::VectorXd*>& x,
                         std::vector<double>* f) {
    *f = Energies(x, inputs.view, inputs.observed);
  };
  problem.project = [&](Eigen::VectorXd* x) {
    Eigen::Quaterniond q = layout.Rotation(*x);
    if (q.norm() < 1e-9) q = Eigen::Quaterniond::Identity();
    layout.SetRotation(q.normalized(), x);
  };
  problem.align = [&](const Eigen::VectorXd& x, Eigen::VectorXd* a) {
    if (x.segment<4>(layout.kRotation).dot(a->segment<4>(layout.kRotation)) <
        0) {
      a->segment<4>(layout.kRotation) *= -1.0;
    }
  };
  if (options_.adjust_fingers) {
    problem.mutate = [&](Eigen::VectorXd* x, Rng& rng) {
      AdjustFinger(x, rng);
    };
  }

  // A reinitializer draw; with swarm_per_bin its particle joins the swarm
  // of its layer-1 bin (group 1 + bin; group 0 is the previous pose's).
  int drawn_group = 0;
  auto draw = [&](Rng& rng) {
    int bin = 0;
    Eigen::VectorXd theta = reinit_->Sample(
        *inputs.distribution, model_.skeleton, model_.limits, rng, &bin);
    drawn_group = options_.swarm_per_bin ? 1 + bin : 0;
    ApplyShape(&theta);
    clamp(&theta);
    return theta;
  };
  const double reinit = have_reinit ? options_.reinit_share : 0.0;
  // New positions for `targets`: reinitializer draws, perturbations of a
  // source and splices of a donor, by the options' shares. `source(rng)`
  // and `donor(rng)` pick the poses to start from.
  auto renew = [&](const std::vector<Particle*>& targets,
                   const std::function<Eigen::VectorXd(Rng&)>& source,
                   const std::function<Eigen::VectorXd(Rng&)>& donor,
                   Rng& rng) {
    const double total =
        reinit + options_.perturb_share + options_.splice_share;
    for (Particle* p : targets) {
      const double u = rng.Uniform() * total;
      Eigen::VectorXd theta;
      p->group = 0;
      if (u < reinit) {
        theta = draw(rng);
        p->group = drawn_group;
      } else if (u < reinit + options_.perturb_share || !donor) {
        theta =
            PerturbPose(source(rng), options_.perturbation, model_.limits, rng);
      } else {
        theta = source(rng);
        Splice(donor(rng), &theta, rng);
      }
      ApplyShape(&theta);
      p->x = theta;
    }
  };

  // Refinements during the swarm add their cost to `out`.
  FitSummary out;
  out.mesh_triangles = levels_.meshes[level].NumTriangles();
  out.coarse_mesh_triangles = levels_.meshes[coarse_level].NumTriangles();
  if (coarse_level != level) {
    problem.change_objective = [&](int g) {
      if (g != coarse_generations) return false;
      UseMeshLevel(level);
      return true;
    };
  }
  problem.initialize = [&](std::vector<Particle>* particles, Rng& rng) {
    std::vector<Particle*> targets;
    for (Particle& p : *particles) targets.push_back(&p);
    if (inputs.previous == nullptr) {
      // Lost: everything from the reinitializer.
      for (Particle* p : targets) {
        p->x = draw(rng);
        p->group = drawn_group;
      }
      return;
    }
    // Tracking: the previous pose itself, then the every-third-generation
    // mix with perturbations of the previous pose, and splices of it with
    // reinitializer draws (or, without draws, with perturbations of it).
    targets.front()->x = previous;
    targets.erase(targets.begin());
    auto from_previous = [&](Rng&) { return previous; };
    std::function<Eigen::VectorXd(Rng&)> donor;
    if (have_reinit) donor = draw;
    if (!have_reinit) {
      donor = [&](Rng& r) {
        return PerturbPose(previous, options_.perturbation, model_.limits, r);
      };
    }
    renew(targets, from_previous, donor, rng);
  };

  const Draw grouped = [&](Rng& rng, int* group) {
    Eigen::VectorXd theta = draw(rng);
    *group = drawn_group;
    return theta;
  };
  if (options_.rerandomize) {
    problem.rerandomize = [&](const std::vector<int>& worst,
                              std::vector<Particle>* particles, Rng& rng) {
      Rerandomize(worst, reinit, grouped, particles, rng);
    };
  }

  PsoOptions pso = options_.pso;
  pso.seed = seed * 0x9E3779B97F4A7C15ull + options_.pso.seed;
  if (!options_.rerandomize) pso.rerandomize_every = 0;
  if (!options_.adjust_fingers) pso.mutate_fraction = 0.0;
  if (options_.refine != Refinement::kNone && options_.refine_every > 0) {
    pso.local_every = options_.refine_every;
    problem.local = [&](Eigen::VectorXd* x, double f) {
      out.pose = *x;
      out.energy = f;
      Refine(inputs, *x, f, &out, options_.refine_every_iterations);
      *x = out.pose;
      return out.energy;
    };
  }
  const PsoSummary s = MinimizePso(problem, pso);
  out.pose = s.best_x;
  out.energy = s.best_f;
  out.refined = false;
  out.generation_best = s.generation_best;
  out.generation_best_pose = s.generation_best_x;
  out.evaluations += s.evaluations;
  out.render_seconds += s.evaluate_seconds;
  out.swarm_energy = s.best_f;
  if (options_.refine != Refinement::kNone) {
    // With more starts: the best personal best of each swarm (age,
    // group), best first.
    std::vector<const Particle*> starts;
    if (options_.refine_candidates > 1) {
      std::map<std::pair<int, int>, const Particle*> best_of;
      for (const Particle& p : s.particles) {
        const Particle*& b = best_of[{p.age, p.group}];
        if (b == nullptr || p.best_f < b->best_f) b = &p;
      }
      for (const auto& [swarm, p] : best_of) starts.push_back(p);
      std::sort(starts.begin(), starts.end(),
                [](const Particle* a, const Particle* b) {
                  return a->best_f < b->best_f;
                });
    }
    // With ICP, the golden-energy stage only for the winner.
    const bool split =
        options_.refine == Refinement::kIcp && options_.refine_candidates > 1;
    Refine(inputs, s.best_x, s.best_f, &out, 0, true, !split);
    int refined = 1;
    for (const Particle* p : starts) {
      if (refined >= options_.refine_candidates) break;
      if (p->best_x == s.best_x) continue;
      ++refined;
      // `other` carries the costs so far; Refine adds this start's.
      FitSummary other = out;
      other.pose = p->best_x;
      other.energy = p->best_f;
      Refine(inputs, p->best_x, p->best_f, &other, 0, true, !split);
      // The lower energy wins; `other` carries the costs either way.
      if (!(other.energy < out.energy)) {
        other.pose = out.pose;
        other.energy = out.energy;
        other.refined = out.refined;
      }
      out = std::move(other);
    }
    if (split) {
      const Eigen::VectorXd winner = out.pose;
      Refine(inputs, winner, out.energy, &out, 0, false, true);
    }
  }
  out.total_seconds = Seconds(start);
  return out;
}

}  // namespace handtrack
