#include "handtrack/track/tracker.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "handtrack/hand/hand_shape.h"
#include "handtrack/hand/kinematics.h"
#include "handtrack/image/depth_image.h"
#include "handtrack/util/error.h"
#include "handtrack/util/random.h"

namespace handtrack {
namespace {

double Ms(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now() - since)
      .count();
}

}  // namespace

std::string TrackerOptions::Validate() const {
  std::string p = roi.Validate();
  if (!p.empty()) return "roi: " + p;
  p = fitter.Validate();
  if (!p.empty()) return "fitter: " + p;
  p = render.Validate();
  if (!p.empty()) return "render: " + p;
  if (!(min_confidence >= 0 && min_confidence <= 1)) {
    return "min_confidence must be in [0, 1]";
  }
  return "";
}

Tracker::Tracker(std::shared_ptr<const ReinitModel> model,
                 const HandModel& hand, const CameraIntrinsics& camera,
                 const TrackerOptions& options)
    : model_(std::move(model)),
      hand_(hand),
      output_hand_(options.side == HandSide::kLeft ? MirrorHandModel(hand)
                                                   : hand),
      camera_(options.side == HandSide::kLeft ? MirrorCamera(camera) : camera),
      options_(options) {
  const std::string problem = options.Validate();
  HT_CHECK(problem.empty(), "tracker options: ", problem);
  HT_CHECK(model_ != nullptr, "tracker: no reinitializer model");
  HT_CHECK(model_->segmenter.has_value(),
           "tracker: the reinitializer model has no segmenter");
  HT_CHECK(model_->Complete() || !options.fitter.rerandomize ||
               options.fitter.reinit_share == 0,
           "tracker: the reinitializer model is incomplete (",
           model_->Missing(), ")");
  HT_CHECK(model_->roi_size() == options.roi.size,
           "tracker: the reinitializer was trained on ", model_->roi_size(),
           "x", model_->roi_size(), " RoIs, the tracker extracts ",
           options.roi.size, "x", options.roi.size);
  options_.render.background_depth = model_->background_depth();
  renderer_ = CreateDepthRenderer(options_.render);
  SetShape(hand_.layout().RestPose());
}

double HandSizeRatio(const HandModel& hand, const Eigen::VectorXd& shape) {
  static const double reference = [] {
    const Skeleton s = BuildSkeleton(DefaultHandShape());
    return (s.RestPosition(FindJoint("middle_tip")) -
            s.RestPosition(FindJoint("wrist")))
        .norm();
  }();
  const PoseLayout& layout = hand.layout();
  Eigen::VectorXd rest = layout.RestPose();
  if (shape.size() > 0) {
    const std::string bad = layout.Validate(shape);
    HT_CHECK(bad.empty(), "hand shape: ", bad);
    for (int i = 0; i < 3; ++i) rest[PoseLayout::kGlobalScale + i] = shape[i];
    for (int j = 0; j < hand.skeleton.NumJoints(); ++j) {
      const int offset = layout.JointOffset(j);
      if (offset >= 0) rest[offset + kDofScale] = shape[offset + kDofScale];
    }
  }
  const auto frames = ForwardKinematics(hand.skeleton, layout, rest);
  return (frames[FindJoint("middle_tip")].translation() -
          frames[FindJoint("wrist")].translation())
             .norm() /
         reference;
}

void Tracker::SetHand(const HandModel& hand) {
  HT_CHECK(hand.skeleton.NumJoints() == hand_.skeleton.NumJoints(),
           "tracker: a hand with ", hand.skeleton.NumJoints(),
           " joints cannot replace one with ", hand_.skeleton.NumJoints());
  hand_ = hand;
  output_hand_ =
      options_.side == HandSide::kLeft ? MirrorHandModel(hand) : hand;
  fitter_.reset();  // a new mesh: SetShape builds a fitter for it
  SetShape(Eigen::VectorXd(shape_));
}

void Tracker::SetShape(const Eigen::VectorXd& shape) {
  const std::string bad = hand_.layout().Validate(shape);
  HT_CHECK(bad.empty(), "tracker shape: ", bad);
  shape_ = shape;
  // The fitter's levels of detail depend on the mesh alone (building them
  // takes about 20 ms, and calibration sets a shape per candidate).
  if (fitter_) {
    fitter_->set_shape(shape_);
  } else {
    fitter_ = std::make_unique<ModelFitter>(hand_, model_, renderer_.get(),
                                            options_.fitter, shape_);
  }
  roi_options_ = options_.roi;
  if (roi_options_.scale_with_hand) {
    // The threshold suits the shipped models (the child's included); a
    // calibrated shape rescales it by its size against the model's.
    const double r = HandSizeRatio(hand_, shape_) / HandSizeRatio(hand_);
    roi_options_.min_hand_mass *= r * r;
    // A shape larger than the model grows the box and the radii with it,
    // or its fingertips fall outside the box (and calibration, fitting to
    // clipped tiles, finds it too small). Smaller shapes keep them.
    const double grow = std::max(1.0, r);
    roi_options_.box_half_size *= grow;
    roi_options_.keep_radius *= grow;
    roi_options_.search_radius *= grow;
  }
  if (previous_) fitter_->ApplyShape(&*previous_);
}

void Tracker::SetPose(const Eigen::VectorXd& pose) {
  const std::string bad = hand_.layout().Validate(pose);
  HT_CHECK(bad.empty(), "start pose: ", bad);
  const Eigen::VectorXd theta = WorkingPose(pose);
  previous_ = theta;
  centre_ = KeypointPositions(
                ForwardKinematics(hand_.skeleton, hand_.layout(), theta))
                .rowwise()
                .mean();
  previous_centre_.reset();
}

void Tracker::Reset() {
  previous_.reset();
  centre_.reset();
  previous_centre_.reset();
}

double Tracker::Confidence(const Eigen::VectorXd& pose, const RenderView& view,
                           const DepthImage& observed, double energy) {
  PoseBatch batch;
  batch.Append(SkinningMatrices(
      hand_.skeleton, ForwardKinematics(hand_.skeleton, hand_.layout(), pose)));
  std::vector<DepthImage> rendered;
  renderer_->Render(view, batch, &rendered, nullptr);
  const float z_bg = model_->background_depth();
  long pixels = 0;
  for (int y = 0; y < observed.height(); ++y) {
    for (int x = 0; x < observed.width(); ++x) {
      pixels += observed(x, y) < z_bg || rendered[0](x, y) < z_bg;
    }
  }
  if (pixels == 0) return 0.0;
  const double error =
      energy / (double(renderer_->options().truncation) * double(pixels));
  return std::clamp(1.0 - error, 0.0, 1.0);
}

Eigen::VectorXd Tracker::WorkingPose(const Eigen::VectorXd& pose) const {
  return options_.side == HandSide::kLeft && pose.size() > 0 ? MirrorPose(pose)
                                                             : pose;
}

TrackResult Tracker::Track(const DepthImage& frame) {
  if (options_.side == HandSide::kRight) return TrackWorking(frame);
  TrackResult r = TrackWorking(MirrorImage(frame));
  if (r.pose.size() > 0) r.pose = MirrorPose(r.pose);
  if (r.joints.cols() > 0) r.joints.row(0) *= -1.0;
  for (Eigen::Matrix3Xd& joints : r.generation_joints) joints.row(0) *= -1.0;
  return r;
}

TrackResult Tracker::TrackWorking(const DepthImage& input) {
  const auto start = std::chrono::steady_clock::now();
  TrackResult result;
  result.frame = frame_++;
  auto lose = [&](const std::string& reason) {
    result.lost = true;
    result.reason = reason;
    Reset();
    result.timings.total_ms = Ms(start);
    return result;
  };
  if (input.width() != camera_.width || input.height() != camera_.height) {
    return lose(StrCat("frame is ", input.width(), "x", input.height(),
                       ", the camera's images are ", camera_.width, "x",
                       camera_.height));
  }
  if (input.width() == 0 || input.height() == 0) return lose("empty frame");

  // RoI around the extrapolated previous hand, or detected.
  std::optional<Eigen::Vector3d> x_hat = centre_;
  if (x_hat && previous_centre_ && options_.extrapolate_motion) {
    *x_hat += *centre_ - *previous_centre_;
  }
  const auto roi_start = std::chrono::steady_clock::now();
  const float z_bg = model_->background_depth();
  const int threads = options_.render.num_threads;
  Roi roi = ExtractRoi(input, camera_, *model_->segmenter, z_bg, x_hat,
                       roi_options_, threads);
  if (!roi.found && x_hat) {
    // Lost near the old location: look over the whole frame.
    roi = ExtractRoi(input, camera_, *model_->segmenter, z_bg, std::nullopt,
                     roi_options_, threads);
    if (options_.use_reinitializer) previous_.reset();
  }
  result.timings.roi_ms = Ms(roi_start);
  if (!roi.found) {
    result.roi = roi;
    return lose(roi.reason.empty() ? "no hand found" : roi.reason);
  }
  result.hand_found = true;
  const RenderView view = roi.View(camera_);

  // Reinitializer distribution for this RoI.
  const uint64_t frame_seed = Rng(options_.seed, uint64_t(result.frame))();
  const auto reinit_start = std::chrono::steady_clock::now();
  std::optional<PoseDistribution> distribution;
  if (model_->Complete() && options_.use_reinitializer) {
    distribution = model_->Infer(roi.unfilled_tile, view.OutputCamera(),
                                 frame_seed, options_.reinit_ablation, threads);
  }
  result.timings.reinit_ms = Ms(reinit_start);

  const auto fit_start = std::chrono::steady_clock::now();
  FitInputs in;
  in.observed = roi.tile;
  in.view = view;
  in.roi_centre = roi.center;
  in.previous = previous_ ? &*previous_ : nullptr;
  in.distribution = distribution ? &*distribution : nullptr;
  if (in.previous == nullptr && in.distribution == nullptr) {
    result.roi = roi;
    return lose("no previous pose and no reinitializer to start from");
  }
  const FitSummary fit = fitter_->Fit(in, frame_seed);
  result.timings.fit_ms = Ms(fit_start);
  result.timings.refine_ms = fit.refine_seconds * 1e3;
  result.timings.refine_iterations = fit.refine_iterations;

  result.pose = fit.pose;
  result.energy = fit.energy;
  result.generation_best = fit.generation_best;
  for (const Eigen::VectorXd& pose : fit.generation_best_pose) {
    result.generation_joints.push_back(KeypointPositions(
        ForwardKinematics(hand_.skeleton, hand_.layout(), pose)));
  }
  result.joints = KeypointPositions(
      ForwardKinematics(hand_.skeleton, hand_.layout(), fit.pose));
  result.confidence = Confidence(fit.pose, view, roi.tile, fit.energy);
  result.roi = std::move(roi);
  if (result.confidence < options_.min_confidence) {
    const double confidence = result.confidence;
    lose(StrCat("fit explains only ", int(std::lround(confidence * 100)),
                "% of the hand's pixels"));
    return result;
  }
  result.lost = false;
  previous_ = fit.pose;
  previous_centre_ = centre_;
  centre_ = result.joints.rowwise().mean();
  result.timings.total_ms = Ms(start);
  return result;
}

}  // namespace handtrack
