#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>

#include "handtrack/geometry/camera.h"
#include "handtrack/hand/hand_model.h"
#include "handtrack/hand/mirror.h"
#include "handtrack/image/image.h"
#include "handtrack/reinit/reinit_model.h"
#include "handtrack/render/depth_renderer.h"
#include "handtrack/track/model_fitter.h"
#include "handtrack/track/roi.h"

namespace handtrack {

// The runtime: per frame, RoI extraction, reinitialization and model
// fitting (docs/tracker.md).
struct TrackerOptions {
  RoiOptions roi;
  FitterOptions fitter;
  RendererOptions render;  // backend "auto": EGL on a GPU, else CPU
  // Frames whose fit explains less than this share of the RoI's hand
  // pixels (1 - normalized error, see TrackResult::confidence) are
  // reported lost; the next frame then starts from detection and the
  // reinitializer alone.
  double min_confidence = 0.5;
  // false: no reinitializer at all (the paper's 'no reinitializer'
  // ablation): no inference, the fitter starts from the previous (or
  // start) pose only, which is kept even when the RoI had to be detected.
  bool use_reinitializer = true;
  // Parts of the reinitializer replaced by random sampling (Fig. 9 a).
  ReinitAblation reinit_ablation;
  // Extrapolate the rough location x_hat from the last two frames.
  bool extrapolate_motion = true;
  uint64_t seed = 1;  // frame f is fitted with a seed drawn from (seed, f)
  // kLeft: the hand is a left hand. The tracker mirrors each frame left to
  // right, tracks the right hand it then sees with the (right) hand model
  // and the reinitializer as they are, and mirrors the result back
  // (hand/mirror.h): TrackResult::pose is then a pose of
  // MirrorHandModel(hand), joints are where the left hand's are.
  HandSide side = HandSide::kRight;

  std::string Validate() const;

  // Every field by name, for the options serializer (io/options_json.h):
  // calls v(name, self.field) for each, v(name, self.field, to_name,
  // from_name) for enums.
  template <typename Self, typename Visitor>
  static void Fields(Self& self, Visitor& v) {
    v("roi", self.roi);
    v("fitter", self.fitter);
    v("render", self.render);
    v("min_confidence", self.min_confidence);
    v("use_reinitializer", self.use_reinitializer);
    v("reinit_ablation", self.reinit_ablation);
    v("extrapolate_motion", self.extrapolate_motion);
    v("seed", self.seed);
    v("side", self.side, HandSideName, ParseHandSide);
  }
};

struct TrackTimings {
  double roi_ms = 0, reinit_ms = 0, fit_ms = 0, total_ms = 0;
  // The part of fit_ms spent refining (FitterOptions::refine), and its
  // steps tried.
  double refine_ms = 0;
  int refine_iterations = 0;
};

struct TrackResult {
  long frame = 0;           // index of the frame within this tracker's run
  bool hand_found = false;  // a RoI was found
  bool lost = true;         // no reliable pose for this frame
  std::string reason;       // why lost ("" when tracked)
  Eigen::VectorXd pose;     // PoseLayout::Hand(); empty when no hand found
  Eigen::Matrix3Xd joints;  // 21 keypoints, camera frame, metres
  double energy = 0.0;      // golden energy of the pose on the RoI
  // 1 - E / (tau * |pixels where the observed or rendered hand is|): the
  // share of the hand's pixels the pose explains to within tau.
  double confidence = 0.0;
  // In the tracker's working frame: for a left hand (TrackerOptions::side)
  // the mirrored frame seen by camera(), the mirrored input camera.
  Roi roi;
  std::vector<double> generation_best;  // best energy after each generation
  // The 21 keypoints of the best pose after each generation, when
  // options.fitter.pso.record_positions (convergence plots).
  std::vector<Eigen::Matrix3Xd> generation_joints;
  TrackTimings timings;
};

// The size of `hand` posed with `shape`'s scales (empty: unit scales)
// relative to adult_medium: the ratio of their rest wrist-to-middle-tip
// distances (0.7 for a child-sized hand).
double HandSizeRatio(const HandModel& hand,
                     const Eigen::VectorXd& shape = Eigen::VectorXd());

// Thread-safe to construct several; one Tracker is used from one thread at
// a time.
class Tracker {
 public:
  Tracker(std::shared_ptr<const ReinitModel> model, const HandModel& hand,
          const CameraIntrinsics& camera,
          const TrackerOptions& options = TrackerOptions());

  // Never throws on bad frames: wrong sizes, empty or invalid frames come
  // back lost with the reason.
  TrackResult Track(const DepthImage& frame);

  // Starts tracking from a known pose (e.g. --start-pose; for a left hand
  // a pose of MirrorHandModel(hand), as results are).
  void SetPose(const Eigen::VectorXd& theta);
  // Forgets the previous pose: the next frame initializes automatically.
  void Reset();
  // Tracks from now on with the hand's global and joint scales taken from
  // `shape` (a PoseLayout::Hand() vector; only its scale entries are read):
  // a calibrated shape (track/calibration.h). The RoI's hand-size
  // threshold follows its size against the model's (RoiOptions::
  // scale_with_hand). The previous pose keeps its
  // angles and takes the new scales.
  void SetShape(const Eigen::VectorXd& shape);
  // Tracks from now on with `hand` (the same skeleton topology; e.g. the
  // given hand with calibrated digit radii, ScaleDigitRadii), keeping the
  // shape and the previous pose.
  void SetHand(const HandModel& hand);
  // The shape tracked with: the rest pose's unit scales unless SetShape.
  const Eigen::VectorXd& shape() const { return shape_; }
  // The index the next frame gets (its seed is drawn from (seed, index)),
  // e.g. to evaluate independent frames in any order.
  void set_frame_index(long index) { frame_ = index; }

  // The camera the tracker works in: the input's, mirrored for a left hand
  // (MirrorCamera). TrackResult::roi is seen by it.
  const CameraIntrinsics& camera() const { return camera_; }
  // A result's pose in the working frame (MirrorPose for a left hand): the
  // pose of the hand model that fits result.roi.
  Eigen::VectorXd WorkingPose(const Eigen::VectorXd& pose) const;
  const TrackerOptions& options() const { return options_; }
  const HandModel& hand() const { return hand_; }
  // The model TrackResult poses are poses of: hand(), or for a left hand
  // MirrorHandModel(hand()) (to render or draw results with).
  const HandModel& output_hand() const { return output_hand_; }
  const std::shared_ptr<const ReinitModel>& model() const { return model_; }
  DepthRenderer& renderer() { return *renderer_; }
  // The model fitter, fitting with shape().
  const ModelFitter& fitter() const { return *fitter_; }

 private:
  // Track in the working frame.
  TrackResult TrackWorking(const DepthImage& frame);
  double Confidence(const Eigen::VectorXd& pose, const RenderView& view,
                    const DepthImage& observed, double energy);

  std::shared_ptr<const ReinitModel> model_;
  HandModel hand_, output_hand_;
  CameraIntrinsics camera_;
  TrackerOptions options_;
  std::unique_ptr<DepthRenderer> renderer_;
  std::unique_ptr<ModelFitter> fitter_;
  Eigen::VectorXd shape_;
  RoiOptions roi_options_;  // options_.roi with the hand-size thresholds
  long frame_ = 0;
  std::optional<Eigen::VectorXd> previous_;
  std::optional<Eigen::Vector3d> centre_, previous_centre_;
};

}  // namespace handtrack
