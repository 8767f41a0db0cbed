#include "track_run.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <vector>

#include "handtrack/hand/kinematics.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/data_path.h"
#include "handtrack/io/datasets/joint_map.h"
#include "handtrack/io/datasets/public_dataset.h"
#include "handtrack/io/depth_io.h"
#include "handtrack/io/frame_source.h"
#include "handtrack/io/pose_io.h"
#include "handtrack/track/calibration.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"
#include "handtrack/util/logging.h"
#include "handtrack/util/output.h"
#include "handtrack/util/version.h"
#include "overlay.h"
#include "track_output.h"
#include "video.h"

namespace handtrack {

namespace fs = std::filesystem;

namespace {

constexpr char kDefaultModel[] = "models/reinit/default.h5";

// The model file: as given, else (a relative path) under DataDir().
fs::path ResolveModel(const std::string& name) {
  const fs::path given =
      name.empty() ? fs::path(kDefaultModel) : fs::path(name);
  if (fs::is_regular_file(given)) return given;
  if (given.is_relative() && fs::is_regular_file(DataDir() / given)) {
    return DataDir() / given;
  }
  HT_THROW("reinitializer model not found: ", given.string());
}

std::string Describe(const CameraIntrinsics& c) {
  return StrCat("'", c.name, "' ", c.width, "x", c.height, ", fx ", c.fx,
                ", fy ", c.fy, ", cx ", c.cx, ", cy ", c.cy);
}

// Frame counts and per-stage times of a run.
struct RunStats {
  long frames = 0, lost = 0, no_hand = 0;
  TrackTimings sum;
  void Add(const TrackResult& r) {
    ++frames;
    lost += r.lost;
    no_hand += !r.hand_found;
    sum.roi_ms += r.timings.roi_ms;
    sum.reinit_ms += r.timings.reinit_ms;
    sum.fit_ms += r.timings.fit_ms;
    sum.total_ms += r.timings.total_ms;
  }
};

// The frames: a frame source or a public dataset's layout.
struct Frames {
  std::optional<FrameSource> source;
  std::optional<DatasetReader> dataset;
  long size() const { return source ? source->size() : dataset->size(); }
  DepthImage Read(long i) const {
    return source ? source->Read(i) : dataset->Read(i);
  }
  std::string Name(long i) const {
    return source ? source->Name(i) : dataset->Name(i);
  }
  std::string Kind() const {
    return source ? FrameSourceKindName(source->kind())
                  : DatasetLayoutName(dataset->layout());
  }
};

// Everything a run reads, checked before anything is written.
struct Inputs {
  fs::path model_path, hand_path;
  std::shared_ptr<const ReinitModel> model;
  HandModel hand;
  Frames source;
  CameraIntrinsics camera;
  std::optional<JointMap> joints;
  TrackerOptions options;
  long end = 0;
  std::optional<Eigen::VectorXd> start_pose;
};

Inputs ReadInputs(const TrackJob& job) {
  Inputs in;
  in.model_path = ResolveModel(job.model);
  in.model =
      std::make_shared<const ReinitModel>(ReinitModel::Load(in.model_path));
  const ReinitModel& model = *in.model;
  in.options = job.tracker;
  in.options.roi.size = job.roi_size > 0 ? job.roi_size : model.roi_size();
  if (in.options.roi.size != model.roi_size()) {
    HT_THROW("--roi-size ", in.options.roi.size, " does not match ",
             in.model_path.string(), ", trained on ", model.roi_size(), "x",
             model.roi_size(), " RoIs");
  }
  const std::string problem = in.options.Validate();
  if (!problem.empty()) HT_THROW(problem);
  in.hand_path = ResolveHandMesh(job.hand);
  in.hand = LoadHandModel(in.hand_path);
  if (!job.joints.empty()) in.joints = ResolveJointMap(job.joints);
  if (!job.dataset.empty()) {
    const DatasetLayout layout = ParseDatasetLayout(job.dataset);
    in.camera = DatasetInputCamera(layout, job.input, job.camera);
    DatasetReadOptions options;
    options.annotations = job.annotations;
    options.nyu_kinect = job.kinect;
    options.z_bg = model.background_depth();
    in.source.dataset =
        DatasetReader::Open(layout, job.input, in.camera, options);
  } else {
    in.source.source = FrameSource::Open(job.input, model.background_depth());
    const FrameSource& source = *in.source.source;
    if (!job.camera.empty()) {
      in.camera = ResolveCamera(job.camera);
      if (source.camera() && !SameIntrinsics(in.camera, *source.camera())) {
        HT_THROW("--camera ", Describe(in.camera), " differs from the camera ",
                 Describe(*source.camera()), " stored in ", job.input.string());
      }
    } else {
      in.camera =
          source.camera() ? *source.camera() : ResolveCamera("kinect_v2");
    }
  }
  const Frames& source = in.source;
  if (job.first >= source.size()) {
    HT_THROW("--first ", job.first,
             " is beyond the last frame: ", job.input.string(), " has ",
             source.size(), " frame(s)");
  }
  in.end = job.count > 0 ? std::min(source.size(), job.first + job.count)
                         : source.size();
  if (!job.start_pose.empty()) {
    const std::vector<Eigen::VectorXd> poses = LoadPoses(job.start_pose);
    if (poses.empty()) HT_THROW(job.start_pose, ": holds no pose");
    in.start_pose = poses[0];
  }
  return in;
}

// --out, its configuration beside it, and optionally overlays and a video,
// each checked (util/output.h) before anything is read or tracked; no two
// may name the same path.
struct Outputs {
  OutputSet set;
  OutputFile* out = nullptr;
  OutputFile* config = nullptr;
  OutputDirectory* overlay = nullptr;
  OutputFile* video = nullptr;
};

fs::path ConfigPath(const TrackJob& job) {
  fs::path config_path = job.out;
  config_path.replace_extension(".config.json");
  return config_path;
}

void PlanOutputs(const TrackJob& job, Outputs* o) {
  const fs::path config_path = ConfigPath(job);
  std::vector<fs::path> paths = {job.out, config_path};
  if (job.overlay) paths.push_back(*job.overlay);
  if (job.video) paths.push_back(*job.video);
  for (size_t a = 0; a < paths.size(); ++a) {
    for (size_t b = 0; b < a; ++b) {
      if (fs::weakly_canonical(paths[a]) == fs::weakly_canonical(paths[b])) {
        HT_THROW("output ", paths[a].string(),
                 " is given twice (--out, its configuration ",
                 config_path.string(), ", --overlay and --video must differ)");
      }
    }
  }
  CheckOutputFile(job.out);
  CheckOutputFile(config_path);
  if (job.overlay) CheckOutputDirectory(*job.overlay, job.overwrite);
  if (job.video) {
    CheckWritable(*job.video, "--video");
    VideoSink::CheckAvailable(job.video->string());
  }
  o->out = &o->set.AddFile(job.out);
  o->config = &o->set.AddFile(config_path);
  if (job.overlay)
    o->overlay = &o->set.AddDirectory(*job.overlay, job.overwrite);
  if (job.video) o->video = &o->set.AddFile(*job.video);
}

OptionsJson RunConfig(const TrackJob& job, const Inputs& in,
                      const std::string& backend) {
  return {{"tool", "handtrack-track"},
          {"handtrack_version", Version()},
          {"input", job.input.string()},
          {"input_kind", in.source.Kind()},
          {"annotations", in.source.dataset
                              ? in.source.dataset->annotations().string()
                              : std::string()},
          {"kinect", job.kinect},
          {"joints", in.joints ? in.joints->dataset : std::string("handtrack")},
          {"joint_map", job.joints},
          {"first", job.first},
          {"count", in.end - job.first},
          {"model", in.model_path.string()},
          {"hand", in.hand_path.string()},
          {"camera", in.camera.name},
          {"backend", backend},
          {"start_pose", job.start_pose},
          {"background_depth", in.model->background_depth()},
          {"format", job.format},
          {"tracker", ToJson(in.options)}};
}

// The overlay of one frame: the fitted hand's depth drawn over the input.
// It is rendered in the tracker's working frame (mirrored for a left hand)
// with the tracker's own mesh, then mirrored back.
RgbImage Overlay(const DepthImage& frame, const TrackResult& result,
                 const Inputs& in, Tracker* tracker) {
  const bool left = in.options.side == HandSide::kLeft;
  std::vector<DepthImage> rendered;
  const bool render = result.pose.size() == in.hand.layout().Size() &&
                      frame.width() == in.camera.width &&
                      frame.height() == in.camera.height;
  if (render) {
    PoseBatch batch;
    batch.Append(
        SkinningMatrices(in.hand.skeleton,
                         ForwardKinematics(in.hand.skeleton, in.hand.layout(),
                                           tracker->WorkingPose(result.pose))));
    tracker->renderer().Render(RenderView::FullImage(tracker->camera()), batch,
                               &rendered, nullptr);
    if (left) rendered[0] = MirrorImage(rendered[0]);
  }
  if (!left) {
    return DrawOverlay(frame, render ? &rendered[0] : nullptr, result,
                       in.camera, in.model->background_depth());
  }
  TrackResult shown = result;
  const double w = in.camera.width;
  shown.roi.box = {w - result.roi.box.x_max, result.roi.box.y_min,
                   w - result.roi.box.x_min, result.roi.box.y_max};
  return DrawOverlay(frame, render ? &rendered[0] : nullptr, shown, in.camera,
                     in.model->background_depth());
}

void PrintSummary(const TrackJob& job, const RunStats& stats, double wall_s,
                  const std::string& backend) {
  const double n = double(std::max(stats.frames, 1L));
  std::printf("tracked %ld frames of %s: %ld lost, %ld without a hand found\n",
              stats.frames, job.input.string().c_str(), stats.lost,
              stats.no_hand);
  std::printf(
      "mean ms per frame: roi %.1f, reinit %.1f, fit %.1f, total %.1f; "
      "%.1f fps tracking, %.1f fps overall (%s backend)\n",
      stats.sum.roi_ms / n, stats.sum.reinit_ms / n, stats.sum.fit_ms / n,
      stats.sum.total_ms / n,
      stats.sum.total_ms > 0 ? 1000.0 * n / stats.sum.total_ms : 0.0,
      wall_s > 0 ? n / wall_s : 0.0, backend.c_str());
  std::printf("wrote %s (%s)", job.out.string().c_str(), job.format.c_str());
  if (job.overlay) std::printf(", overlays in %s", job.overlay->c_str());
  if (job.video) std::printf(", video %s", job.video->c_str());
  std::printf("\n");
}

}  // namespace

std::string TrackJob::Validate() const {
  if (format != "jsonl" && format != "hdf5") {
    return "--format must be jsonl, hdf5 or auto, got '" + format + "'";
  }
  if (first < 0) return StrCat("--first must be >= 0, got ", first);
  if (count < 0) return StrCat("--count must be >= 0, got ", count);
  if (!(video_fps > 0)) return "--video-fps must be positive";
  if (calibrate != "off" && calibrate != "online") {
    return "--calibrate must be off or online, got '" + calibrate + "'";
  }
  if (!dataset.empty()) {
    try {
      ParseDatasetLayout(dataset);
    } catch (const Error& e) {
      return StrCat("--dataset: ", e.what());
    }
  }
  if (dataset.empty() && !annotations.empty()) return "--gt needs --dataset";
  if (dataset != "nyu" && kinect != 1) return "--kinect needs --dataset nyu";
  if (kinect < 1 || kinect > 3) {
    return StrCat("--kinect must be 1, 2 or 3, got ", kinect);
  }
  if (calibrate_frames < 3) {
    return StrCat("--calibrate-frames must be >= 3, got ", calibrate_frames);
  }
  return "";
}

void RunTrackJob(const TrackJob& job) {
  const std::string problem = job.Validate();
  if (!problem.empty()) HT_THROW(problem);
  // Inputs are registered first, so that no output can replace one.
  RegisterInput(job.input);
  RegisterInput(ResolveModel(job.model));
  RegisterInput(ResolveHandMesh(job.hand));
  if (!job.start_pose.empty()) RegisterInput(job.start_pose);
  if (!job.annotations.empty()) RegisterInput(job.annotations);
  Outputs outputs;
  PlanOutputs(job, &outputs);
  const Inputs in = ReadInputs(job);
  Tracker tracker(in.model, in.hand, in.camera, in.options);
  std::optional<CalibrationResult> calibration;
  if (job.calibrate == "online") {
    const long n = std::min(job.calibrate_frames, in.end - job.first);
    const ProgressFn progress =
        job.quiet ? ProgressFn() : MakeConsoleProgress("calibrate");
    calibration = CalibrateShape(
        &tracker, [&](long i) { return in.source.Read(job.first + i); }, n,
        CalibrationOptions(), progress);
    std::printf(
        "calibrated on %zu of the first %ld frames: size %.3f of adult_medium "
        "(%.3f before), global scale %.3f x %.3f x %.3f\n",
        calibration->frames.size(), n, calibration->size_ratio,
        HandSizeRatio(in.hand), calibration->shape[0], calibration->shape[1],
        calibration->shape[2]);
  }
  if (in.start_pose) tracker.SetPose(*in.start_pose);
  const std::string backend = tracker.renderer().Name();
  OptionsJson config = RunConfig(job, in, backend);
  if (calibration) {
    const Eigen::VectorXd& shape = calibration->shape;
    config["calibration"] = {
        {"mode", "online"},
        {"frames", calibration->frames},
        {"shape",
         std::vector<double>(shape.data(), shape.data() + shape.size())},
        {"size_ratio", calibration->size_ratio},
        {"digit_radii", calibration->digit_radii}};
  }
  const ProgressFn progress =
      job.quiet ? ProgressFn() : MakeConsoleProgress("track");
  RunStats stats;
  const auto start = std::chrono::steady_clock::now();
  const auto writer = TrackWriter::Create(
      job.format, outputs.out->temporary(), job.out.string(), config.dump(),
      in.joints ? long(in.joints->joints.size()) : 21L);
  std::unique_ptr<VideoSink> video;
  if (outputs.video) {
    video =
        std::make_unique<VideoSink>(outputs.video->temporary(), in.camera.width,
                                    in.camera.height, job.video_fps);
  }
  for (long i = job.first; i < in.end; ++i) {
    const DepthImage frame = in.source.Read(i);
    const TrackResult result = tracker.Track(frame);
    stats.Add(result);
    if (in.joints && result.joints.cols() == 21) {
      TrackResult mapped = result;
      mapped.joints = in.joints->Apply(result.joints);
      writer->Add(i, in.source.Name(i), mapped);
    } else {
      writer->Add(i, in.source.Name(i), result);
    }
    if (outputs.overlay || video) {
      const RgbImage image = Overlay(frame, result, in, &tracker);
      if (outputs.overlay) {
        char name[32];
        std::snprintf(name, sizeof(name), "%06ld.png", i);
        WriteRgbPng(outputs.overlay->temporary() / name, image.width,
                    image.height, image.rgb);
      }
      if (video) video->Write(image);
    }
    if (progress) progress(i - job.first + 1, in.end - job.first);
  }
  writer->Close();
  if (video) video->Close();
  WriteWholeFile(outputs.config->temporary(), config.dump(2) + "\n",
                 outputs.config->target().string());
  outputs.set.CommitAll();
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  PrintSummary(job, stats, wall_s, backend);
}

}  // namespace handtrack
