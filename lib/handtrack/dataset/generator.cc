#include "handtrack/dataset/generator.h"

#include <chrono>
#include <cmath>

#include "handtrack/hand/kinematics.h"
#include "handtrack/image/depth_image.h"
#include "handtrack/util/error.h"
#include "handtrack/util/parallel.h"
#include "handtrack/util/random.h"

namespace handtrack {
namespace {

// What is drawn for one attempt at one sample, before rendering.
struct Draw {
  long index = 0;
  int attempt = 0;
  PoseSample pose;
  std::vector<SkinMatrix> matrices;
  double expand[4] = {0, 0, 0, 0};  // left, top, right, bottom, pixels
};

Draw MakeDraw(const GeneratorInputs& in, const GeneratorOptions& options,
              long index, int attempt) {
  Draw d;
  d.index = index;
  d.attempt = attempt;
  Rng rng(options.seed,
          uint64_t(index) * uint64_t(options.max_attempts) + uint64_t(attempt));
  d.pose = SamplePosePrior(options.prior, in.camera, in.model.skeleton,
                           in.limits, in.proto_poses, rng);
  for (double& e : d.expand) e = rng.Uniform(0.0, options.box_expand_px);
  d.matrices = SkinningMatrices(
      in.model.skeleton,
      ForwardKinematics(in.model.skeleton, in.model.layout(), d.pose.theta));
  return d;
}

}  // namespace

std::string GeneratorOptions::Validate(int num_proto_poses) const {
  if (count < 0) return StrCat("count must be >= 0, got ", count);
  if (roi_size < 4 || roi_size > 512) {
    return StrCat("roi_size must be in [4, 512], got ", roi_size);
  }
  if (!(box_expand_px >= 0)) return "box_expand_px must be >= 0";
  if (min_hand_pixels < 1) return "min_hand_pixels must be >= 1";
  if (max_attempts < 1) return "max_attempts must be >= 1";
  if (batch_size < 1) return "batch_size must be >= 1";
  return prior.Validate(num_proto_poses);
}

std::string GeneratorSummary::BriefReport() const {
  return StrCat(samples, " samples in ", seconds, " s (",
                seconds > 0 ? samples / seconds : 0.0, " samples/s), ", redraws,
                " poses redrawn");
}

GeneratorSummary GenerateSamples(
    const GeneratorInputs& in, const GeneratorOptions& options, long begin,
    long end,
    const std::function<void(long, const std::vector<TrainingSample>&)>& sink,
    const ProgressFn& progress) {
  const std::string problem = options.Validate(int(in.proto_poses.size()));
  HT_CHECK(problem.empty(), "generator options: ", problem);
  HT_CHECK(0 <= begin && begin <= end, "generator: bad sample range [", begin,
           ", ", end, ")");
  const auto start = std::chrono::steady_clock::now();
  GeneratorSummary summary;
  auto renderer = CreateDepthRenderer(in.render);
  renderer->SetMesh(in.model.mesh);
  const RenderView view = RenderView::FullImage(in.camera);
  const float z_bg = in.render.background_depth;
  const RotationBins& bins = RotationBins::Default();
  const int threads = in.render.num_threads;
  const int s = options.roi_size;

  for (long first = begin; first < end; first += options.batch_size) {
    const long n = std::min<long>(options.batch_size, end - first);
    std::vector<TrainingSample> samples(n);
    std::vector<long> pending(n);
    std::vector<int> attempts(n, 0);
    for (long i = 0; i < n; ++i) pending[i] = i;
    while (!pending.empty()) {
      std::vector<Draw> draws(pending.size());
      ParallelFor(0, long(pending.size()), threads, [&](long k, int) {
        const long i = pending[k];
        draws[k] = MakeDraw(in, options, first + i, attempts[i]);
      });
      PoseBatch batch;
      for (const Draw& d : draws) batch.Append(d.matrices);
      std::vector<DepthImage> depths;
      std::vector<LabelImage> labels;
      renderer->Render(view, batch, &depths, &labels);
      std::vector<char> accepted(draws.size(), 0);
      ParallelFor(0, long(draws.size()), threads, [&](long k, int) {
        const Draw& d = draws[k];
        const LabelImage& l = labels[k];
        int x0 = l.width(), y0 = l.height(), x1 = -1, y1 = -1;
        long hand = 0;
        for (int y = 0; y < l.height(); ++y) {
          for (int x = 0; x < l.width(); ++x) {
            if (l(x, y) < kLabelPalm) continue;  // background or forearm
            ++hand;
            x0 = std::min(x0, x);
            y0 = std::min(y0, y);
            x1 = std::max(x1, x);
            y1 = std::max(y1, y);
          }
        }
        if (hand < options.min_hand_pixels) return;
        accepted[k] = 1;
        DepthImage& depth = depths[k];
        ApplySensorNoise(in.noise, in.camera, z_bg, options.seed,
                         uint64_t(d.index), &depth);
        Box2d box{x0 - d.expand[0], y0 - d.expand[1], x1 + 1 + d.expand[2],
                  y1 + 1 + d.expand[3]};
        const double side = std::max(box.Width(), box.Height());
        const double cx = 0.5 * (box.x_min + box.x_max);
        const double cy = 0.5 * (box.y_min + box.y_max);
        box = {cx - 0.5 * side, cy - 0.5 * side, cx + 0.5 * side,
               cy + 0.5 * side};
        TrainingSample& t = samples[d.index - first];
        t.box = box;
        t.roi_depth = CropNearest(depth, box, s, s, z_bg);
        t.roi_labels = CropNearest(l, box, s, s, uint8_t(0));
        t.theta = d.pose.theta;
        t.proto_pose = d.pose.proto_pose;
        t.rotation_bin = bins.Nearest(PoseLayout::Rotation(d.pose.theta));
        if (options.full_frames) {
          t.frame_depth = depth;
          t.frame_labels = l;
        }
        t.joints = KeypointPositions(ForwardKinematics(in.model.skeleton,
                                                       in.model.layout(),
                                                       d.pose.theta))
                       .cast<float>();
      });
      std::vector<long> retry;
      for (size_t k = 0; k < draws.size(); ++k) {
        if (accepted[k]) continue;
        const long i = draws[k].index - first;
        ++summary.redraws;
        if (++attempts[i] >= options.max_attempts) {
          HT_THROW("generator: sample ", draws[k].index, " shows fewer than ",
                   options.min_hand_pixels, " hand pixels in ",
                   options.max_attempts,
                   " draws; is the camera's depth range within near/far?");
        }
        retry.push_back(i);
      }
      pending = retry;
    }
    sink(first, samples);
    summary.samples += n;
    if (progress) progress(first + n - begin, end - begin);
  }
  summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  return summary;
}

std::string Shard::Validate() const {
  if (count < 1 || index < 0 || index >= count) {
    return StrCat("shard must be K/N with 0 <= K < N, got ", index, "/", count);
  }
  return "";
}

GeneratorSummary GenerateTrainingSet(const GeneratorInputs& in,
                                     const GeneratorOptions& options,
                                     const std::string& config_json,
                                     const std::filesystem::path& path,
                                     const ProgressFn& progress,
                                     const Shard& shard, bool resume) {
  const std::string problem = options.Validate(int(in.proto_poses.size()));
  HT_CHECK(problem.empty(), "generator options: ", problem);
  const std::string shard_problem = shard.Validate();
  HT_CHECK(shard_problem.empty(), shard_problem);
  const long begin = shard.Begin(options.count), end = shard.End(options.count);
  TrainingSetInfo info;
  info.roi_size = options.roi_size;
  info.count = end - begin;
  info.first_index = begin;
  info.total_count = options.count;
  info.camera = in.camera;
  info.background_depth = in.render.background_depth;
  info.pose_names = PoseLayout::Hand().Names();
  for (const auto& q : RotationBins::Default().bins()) {
    info.rotation_bins.emplace_back(q.w(), q.x(), q.y(), q.z());
  }
  info.proto_pose_names.resize(in.proto_poses.size());
  for (const auto& p : in.proto_poses) info.proto_pose_names.at(p.id) = p.name;
  info.config_json = config_json;
  info.full_frames = options.full_frames;
  TrainingSetWriter writer(path, info,
                           resume ? WriteMode::kResume : WriteMode::kResumable);
  const long done = writer.completed();
  try {
    const GeneratorSummary summary = GenerateSamples(
        in, options, begin + done, end,
        [&](long first, const std::vector<TrainingSample>& samples) {
          writer.Write(first - begin, samples);
          writer.SetCompleted(first - begin + long(samples.size()));
        },
        progress);
    writer.Close();
    return summary;
  } catch (const std::exception& e) {
    // A failed run keeps what it wrote: hours of samples at 100k. Only a
    // fresh run that finished no sample leaves nothing behind.
    const long kept = writer.completed();
    if (kept == 0 && !resume) {
      std::error_code ec;
      std::filesystem::remove(writer.temporary_path(), ec);
      throw;
    }
    HT_THROW(e.what(), "\n  kept ", writer.temporary_path().string(), " (",
             kept, " of ", info.count,
             " samples); fix the problem and rerun the same command with "
             "--resume to continue");
  }
}

}  // namespace handtrack
