#include "handtrack/train/train_layer1.h"

#include <chrono>

#include "handtrack/learn/forest_train.h"
#include "handtrack/learn/jungle_train.h"
#include "handtrack/util/error.h"
#include "handtrack/util/memory.h"
#include "handtrack/util/random.h"

namespace handtrack {

Layer1Options::Layer1Options() {
  // The paper's best settings (Table 2): 50 ferns of 13 bits, one tree of
  // depth 22, 3 jungles of width 2048 and depth 45.
  ferns.num_ferns = 50;
  ferns.bits = 13;
  forest.num_trees = 1;
  forest.max_depth = 22;
  jungle.num_dags = 3;
  jungle.max_width = 2048;
  jungle.max_depth = 45;
}

std::string Layer1Options::Validate() const {
  if (num_threads < 0) return "num_threads must be >= 0";
  if (kind == Layer1Kind::kFerns) return ferns.Validate();
  if (kind == Layer1Kind::kConvNet) return cnn.Validate();
  const std::string p = pixels.Validate();
  if (!p.empty()) return p;
  return kind == Layer1Kind::kForest ? forest.Validate() : jungle.Validate();
}

std::string Layer1Summary::BriefReport() const {
  return StrCat("layer 1: ", images, " RoIs", pixels > 0 ? ", " : "",
                pixels > 0 ? StrCat(pixels, " pixels") : std::string(), "; ",
                seconds, " s; model ", FormatBytes(double(model_bytes)));
}

namespace {

Layer1Classifier::Model TrainModel(const ReinitData& data, int num_bins,
                                   const Layer1Options& options,
                                   const ProgressFn& progress, long* pixels) {
  if (options.kind == Layer1Kind::kFerns) {
    FernOptions fo = options.ferns;
    fo.roi_size = data.rois[0].width();
    fo.num_threads = options.num_threads;
    FernEnsemble ferns =
        FernEnsemble::Train(data.rois, data.bins, num_bins, data.z_bg, fo);
    if (progress) progress(1, 1);
    return ferns;
  }
  if (options.kind == Layer1Kind::kConvNet) {
    ConvNetOptions co = options.cnn;
    co.num_threads = options.num_threads;
    HT_CHECK(co.random_turns == 1 || !data.quarter_bins.empty(),
             "layer-1 training with random turns: the RoIs' turned bins "
             "were not filled (ReinitData::FillQuarterTurnBins)");
    return ConvNet::Train(data.rois, data.bins, num_bins, data.z_bg, co,
                          progress, nullptr,
                          co.random_turns > 1 ? &data.quarter_bins : nullptr);
  }
  PixelData samples(&data.rois, data.Focals(), data.z_bg);
  std::vector<int> labels;
  for (long i = 0; i < data.size(); ++i) {
    Rng rng(options.seed, uint64_t(i));
    for (const auto& p :
         SampleForegroundPixels(data.rois[i], int(i),
                                options.pixels.train_pixels, data.z_bg, rng)) {
      samples.Add(p);
      labels.push_back(data.bins[i]);
    }
  }
  HT_CHECK(samples.size() > 0, "layer-1 training: no foreground pixels");
  *pixels = samples.size();
  const float radius = options.pixels.feature_radius;
  auto make = [num_bins] { return ClassHistogram(num_bins); };
  auto add = [&](ClassHistogram& h, long i) { h.Add(labels[i]); };
  auto feature = [radius](Rng& rng) {
    return DepthPairFeature::Random(radius, rng);
  };
  if (options.kind == Layer1Kind::kForest) {
    ForestOptions fo = options.forest;
    fo.num_threads = options.num_threads;
    return TrainForest<DepthPairFeature, ClassHistogram>(samples, fo, make, add,
                                                         feature, progress);
  }
  JungleOptions jo = options.jungle;
  jo.num_threads = options.num_threads;
  return TrainJungle<DepthPairFeature, ClassHistogram>(samples, jo, make, add,
                                                       feature, progress);
}

}  // namespace

Layer1Classifier TrainLayer1(const ReinitData& data, int num_bins,
                             const Layer1Options& options,
                             const ProgressFn& progress,
                             Layer1Summary* summary) {
  const auto start = std::chrono::steady_clock::now();
  const std::string problem = options.Validate();
  HT_CHECK(problem.empty(), "layer-1 options: ", problem);
  HT_CHECK(data.size() > 0, "layer-1 training: no training images");
  for (int b : data.bins) {
    HT_CHECK(b >= 0 && b < num_bins, "layer-1 training: rotation bin ", b,
             " outside [0, ", num_bins, ")");
  }
  long pixels = 0;
  Layer1Classifier c(TrainModel(data, num_bins, options, progress, &pixels),
                     num_bins, options.pixels);
  if (summary != nullptr) {
    summary->images = data.size();
    summary->pixels = pixels;
    summary->seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
            .count();
    summary->model_bytes = c.MemoryBytes();
  }
  return c;
}

}  // namespace handtrack
