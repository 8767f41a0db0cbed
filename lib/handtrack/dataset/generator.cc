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
  int hand = -1;  // index into GeneratorInputs::hands, -1 for `model`
  PoseSample pose;
  std::vector<SkinMatrix> matrices;
  double expand[4] = {0, 0, 0, 0};  // left, top, right, bottom, pixels
};

const HandModel& ModelOf(const GeneratorInputs& in, int hand) {
  return hand < 0 ? in.model : in.hands[size_t(hand)];
}

Draw MakeDraw(const GeneratorInputs& in, const GeneratorOptions& options,
              long index, int attempt) {
  Draw d;
  d.index = index;
  d.attempt = attempt;
  if (!in.hands.empty()) {
    d.hand = ShapeOfSample(options.seed, index, int(in.hands.size()),
                           options.base_share);
  }
  const HandModel& model = ModelOf(in, d.hand);
  Rng rng(options.seed,
          uint64_t(index) * uint64_t(options.max_attempts) + uint64_t(attempt));
  d.pose = SamplePosePrior(options.prior, in.camera, model.skeleton, in.limits,
                           in.proto_poses, rng);
  for (double& e : d.expand) e = rng.Uniform(0.0, options.box_expand_px);
  d.matrices = SkinningMatrices(
      model.skeleton,
      ForwardKinematics(model.skeleton, model.layout(), d.pose.theta));
  return d;
}

// Renders `draws` into depths/labels (in draw order). One hand: one batch
// on `main`. Several: one batch per hand, in parallel on per-thread CPU
// renderers (each single-threaded), or in turn on `main` for other
// backends. The images do not depend on the grouping.
class DrawRenderer {
 public:
  explicit DrawRenderer(const GeneratorInputs& in)
      : in_(in), main_(CreateDepthRenderer(in.render)) {
    if (in.hands.empty()) main_->SetMesh(in.model.mesh);
    if (!in.hands.empty() && main_->Name() == "cpu") {
      RendererOptions single = in.render;
      single.backend = RenderBackend::kCpu;
      single.num_threads = 1;
      for (int t = 0; t < NumThreads(in.render.num_threads); ++t) {
        workers_.push_back({CreateDepthRenderer(single), -2});
      }
    }
  }

  void Render(const RenderView& view, const std::vector<Draw>& draws,
              std::vector<DepthImage>* depths,
              std::vector<LabelImage>* labels) {
    if (in_.hands.empty()) {
      PoseBatch batch;
      for (const Draw& d : draws) batch.Append(d.matrices);
      main_->Render(view, batch, depths, labels);
      return;
    }
    // Group h + 1 holds the draws of hand h (group 0: `model`'s).
    std::vector<std::vector<size_t>> groups(in_.hands.size() + 1);
    for (size_t k = 0; k < draws.size(); ++k) {
      groups[size_t(draws[k].hand + 1)].push_back(k);
    }
    std::vector<size_t> used;
    for (size_t h = 0; h < groups.size(); ++h) {
      if (!groups[h].empty()) used.push_back(h);
    }
    depths->assign(draws.size(), DepthImage());
    labels->assign(draws.size(), LabelImage());
    auto render_group = [&](size_t h, Worker& w) {
      if (w.mesh != int(h)) {
        w.renderer->SetMesh(ModelOf(in_, int(h) - 1).mesh);
        w.mesh = int(h);
      }
      PoseBatch batch;
      for (size_t k : groups[h]) batch.Append(draws[k].matrices);
      std::vector<DepthImage> d;
      std::vector<LabelImage> l;
      w.renderer->Render(view, batch, &d, &l);
      for (size_t j = 0; j < groups[h].size(); ++j) {
        (*depths)[groups[h][j]] = std::move(d[j]);
        (*labels)[groups[h][j]] = std::move(l[j]);
      }
    };
    if (workers_.empty()) {
      Worker w{std::move(main_), main_mesh_};
      for (size_t h : used) render_group(h, w);
      main_ = std::move(w.renderer);
      main_mesh_ = w.mesh;
      return;
    }
    ParallelFor(0, long(used.size()), int(workers_.size()), [&](long g, int t) {
      render_group(used[size_t(g)], workers_[t]);
    });
  }

 private:
  struct Worker {
    std::unique_ptr<DepthRenderer> renderer;
    int mesh = -2;  // hand whose mesh is set
  };
  const GeneratorInputs& in_;
  std::unique_ptr<DepthRenderer> main_;
  int main_mesh_ = -2;
  std::vector<Worker> workers_;
};

}  // namespace

int ShapeOfSample(uint64_t seed, long index, int num_hands, double base_share) {
  HT_CHECK(num_hands > 0, "ShapeOfSample: no hands");
  // A stream far from the poses' (index * max_attempts + attempt).
  Rng rng(seed, (uint64_t(1) << 62) + uint64_t(index));
  if (base_share > 0 && rng.Uniform() < base_share) return -1;
  return rng.UniformInt(num_hands);
}

std::string GeneratorOptions::Validate(int num_proto_poses) const {
  if (count < 0) return StrCat("count must be >= 0, got ", count);
  if (roi_size < 4 || roi_size > 512) {
    return StrCat("roi_size must be in [4, 512], got ", roi_size);
  }
  if (!(box_expand_px >= 0)) return "box_expand_px must be >= 0";
  if (min_hand_pixels < 1) return "min_hand_pixels must be >= 1";
  if (max_attempts < 1) return "max_attempts must be >= 1";
  if (batch_size < 1) return "batch_size must be >= 1";
  if (!(base_share >= 0 && base_share <= 1)) {
    return StrCat("base_share must be in [0, 1], got ", base_share);
  }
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
  for (const HandModel& h : in.hands) {
    HT_CHECK(h.skeleton.NumJoints() == in.model.skeleton.NumJoints(),
             "generator: hand '", h.name, "' has ", h.skeleton.NumJoints(),
             " joints, the model ", in.model.skeleton.NumJoints());
  }
  GeneratorSummary summary;
  DrawRenderer renderer(in);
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
      std::vector<DepthImage> depths;
      std::vector<LabelImage> labels;
      renderer.Render(view, draws, &depths, &labels);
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
        const HandModel& model = ModelOf(in, d.hand);
        t.joints =
            KeypointPositions(
                ForwardKinematics(model.skeleton, model.layout(), d.pose.theta))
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
