#include "handtrack/train/train_layer2.h"

#include <atomic>
#include <chrono>
#include <vector>

#include "handtrack/learn/forest_io.h"
#include "handtrack/learn/jungle_train.h"
#include "handtrack/util/error.h"
#include "handtrack/util/parallel.h"
#include "handtrack/util/random.h"

namespace handtrack {

Layer2Options::Layer2Options() {
  // Smaller than the paper's width 256 / depth 30 so that 128 x 3 jungles
  // fit the ~30 MB budget (docs/reinitializer.md).
  jungle.num_dags = 1;
  jungle.max_width = 128;
  jungle.max_depth = 20;
}

std::string Layer2Options::Validate() const {
  if (num_threads < 0) return "num_threads must be >= 0";
  const std::string p = pixels.Validate();
  return p.empty() ? jungle.Validate() : p;
}

std::string Layer2Summary::BriefReport() const {
  return StrCat("layer 2: ", bins, " bins (", empty_bins,
                " without training images); ", seconds, " s");
}

std::optional<BinPredictors> TrainBin(const ReinitData& data, int bin,
                                      const Eigen::Quaterniond& bin_centre,
                                      int num_proto_poses,
                                      const Layer2Options& options) {
  const std::string problem = options.Validate();
  HT_CHECK(problem.empty(), "layer-2 options: ", problem);
  PixelData pixels(&data.rois, data.Focals(), data.z_bg);
  std::vector<long> image_of;  // per pixel item
  long images = 0;
  for (long i = 0; i < data.size(); ++i) {
    if (data.bins[i] != bin) continue;
    ++images;
    Rng rng(MixSeed(options.seed, uint64_t(bin)), uint64_t(i));
    for (const auto& p :
         SampleForegroundPixels(data.rois[i], int(i),
                                options.pixels.train_pixels, data.z_bg, rng)) {
      pixels.Add(p);
      image_of.push_back(i);
    }
  }
  if (pixels.size() == 0) return std::nullopt;
  // Targets per pixel item.
  std::vector<Eigen::Vector3d> offsets(pixels.size());
  for (long k = 0; k < pixels.size(); ++k) {
    const auto& p = pixels.pixel(k);
    const long i = image_of[k];
    const Eigen::Vector3d point =
        data.cameras[i].BackProject(p.x, p.y, data.rois[i](p.x, p.y));
    offsets[k] = data.wrists[i] - point;
  }
  const float radius = options.pixels.feature_radius;
  auto feature = [radius](Rng& rng) {
    return DepthPairFeature::Random(radius, rng);
  };
  BinPredictors out;
  out.num_examples = images;
  JungleOptions jo = options.jungle;
  jo.num_threads = 1;  // bins train in parallel
  jo.seed = MixSeed(MixSeed(options.jungle.seed, uint64_t(bin)), 1);
  out.rotation = TrainJungle<DepthPairFeature, QuaternionStats>(
      pixels, jo, [&] { return QuaternionStats(bin_centre); },
      [&](QuaternionStats& s, long k) { s.Add(data.rotations[image_of[k]]); },
      feature);
  jo.seed = MixSeed(MixSeed(options.jungle.seed, uint64_t(bin)), 2);
  out.offset = TrainJungle<DepthPairFeature, VectorStats<3>>(
      pixels, jo, [] { return VectorStats<3>(); },
      [&](VectorStats<3>& s, long k) { s.Add(offsets[k]); }, feature);
  jo.seed = MixSeed(MixSeed(options.jungle.seed, uint64_t(bin)), 3);
  out.proto = TrainJungle<DepthPairFeature, ClassHistogram>(
      pixels, jo, [num_proto_poses] { return ClassHistogram(num_proto_poses); },
      [&](ClassHistogram& h, long k) { h.Add(data.proto_poses[image_of[k]]); },
      feature);
  Compact(&out.rotation);
  Compact(&out.offset);
  Compact(&out.proto);
  return out;
}

void TrainLayer2(const ReinitData& data, int first_bin, int last_bin,
                 const Layer2Options& options, ReinitModel* model,
                 const ProgressFn& progress, Layer2Summary* summary) {
  const auto start = std::chrono::steady_clock::now();
  const int num_bins = model->bins().size();
  HT_CHECK(first_bin >= 0 && first_bin <= last_bin && last_bin < num_bins,
           "layer-2 training: bins ", first_bin, "-", last_bin, " outside [0, ",
           num_bins, ")");
  std::atomic<long> done{0};
  const long count = last_bin - first_bin + 1;
  std::vector<std::optional<BinPredictors>> trained(count);
  ParallelFor(first_bin, last_bin + 1, options.num_threads, [&](long b, int) {
    trained[b - first_bin] =
        TrainBin(data, int(b), model->bins()[int(b)],
                 int(model->proto_poses().size()), options);
    if (progress) progress(++done, count);
  });
  int empty = 0;
  for (int b = first_bin; b <= last_bin; ++b) {
    empty += trained[b - first_bin] ? 0 : 1;
    model->layer2[b] = std::move(trained[b - first_bin]);
    model->layer2_done[b] = true;
  }
  model->layer2_pixels = options.pixels;
  if (summary != nullptr) {
    summary->bins = int(count);
    summary->empty_bins = empty;
    summary->seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
            .count();
  }
}

}  // namespace handtrack
