#include "handtrack/eval/reinit_eval.h"

#include <gtest/gtest.h>

#include "handtrack/dataset/test_data.h"
#include "handtrack/io/config_io.h"
#include "handtrack/train/train_layer1.h"
#include "handtrack/train/train_layer2.h"

namespace handtrack {
namespace {

// A tiny set and a model trained on it: layer 1 (ferns) and layer 2.
struct Tiny {
  ReinitData data;
  ReinitModel model;
};

const Tiny& TinyModel() {
  static const Tiny tiny = [] {
    const GeneratorInputs in = TestGeneratorInputs();
    const GeneratorOptions o = SmallTestOptions(true);
    TrainingSetInfo info;
    info.roi_size = o.roi_size;
    info.camera = in.camera;
    info.background_depth = in.render.background_depth;
    ReinitData data;
    data.frame = RotationFrame::kView;
    GenerateSamples(in, o, 0, 64,
                    [&](long, const std::vector<TrainingSample>& samples) {
                      for (const auto& s : samples) {
                        data.Add(info, RotationBins::Default(), s);
                      }
                    });
    ReinitModel m(RotationBins::Default(), DefaultProtoPoses(), 32, 10.0f,
                  "{}");
    Layer1Options l1;
    l1.kind = ParseLayer1Kind("ferns");
    l1.ferns.num_ferns = 8;
    l1.ferns.bits = 6;
    m.layer1 = TrainLayer1(data, 128, l1);
    Layer2Options l2;
    l2.jungle.max_width = 8;
    l2.jungle.max_depth = 6;
    l2.jungle.candidate_features = 8;
    l2.jungle.lsearch_iterations = 1;
    l2.pixels.train_pixels = 16;
    l2.pixels.test_pixels = 16;
    TrainLayer2(data, 0, 127, l2, &m);
    return Tiny{std::move(data), std::move(m)};
  }();
  return tiny;
}

TEST(EvaluateReinit, SharesAndBandsAreConsistentAndThreadIndependent) {
  const Tiny& t = TinyModel();
  ReinitEvalOptions o;
  o.samples = 10;
  o.timing_frames = 2;
  o.threads = 1;
  const ReinitEvalResult a = EvaluateReinit(t.model, t.data, o);
  o.threads = 2;
  const ReinitEvalResult b = EvaluateReinit(t.model, t.data, o);
  EXPECT_EQ(a.model, "ferns");
  EXPECT_EQ(a.count, 8);
  EXPECT_TRUE(a.has_layer2);
  EXPECT_GE(a.top5, a.top1);
  EXPECT_LE(a.top5, 1.0);
  // On its own training set the layer-1 bin is mostly right.
  EXPECT_GT(a.top1, 0.3);
  long frames = 0;
  double weighted = 0;
  for (int band = 0; band < kNumWristDepthBands; ++band) {
    frames += a.frames_by_depth[band];
    weighted += a.top1_by_depth[band] * a.frames_by_depth[band];
  }
  EXPECT_EQ(frames, t.data.size());
  EXPECT_NEAR(weighted / frames, a.top1, 1e-12);
  EXPECT_GE(a.best_of_k, 0.0);
  EXPECT_LE(a.best_of_k, 1.0);
  EXPECT_EQ(a.train_s, -1);  // the model's config records no timings
  // Seeds come from the frame index: the thread count changes nothing.
  EXPECT_EQ(a.top1, b.top1);
  EXPECT_EQ(a.top5, b.top5);
  EXPECT_EQ(a.rot_err_deg, b.rot_err_deg);
  EXPECT_EQ(a.oracle_trans_err_cm, b.oracle_trans_err_cm);
  EXPECT_EQ(a.best_of_k, b.best_of_k);
}

TEST(ApplyReinitEvalOverrides, SetsOnlyWhatIsGiven) {
  ReinitModel m(RotationBins::Default(), DefaultProtoPoses(), 32, 10.0f, "{}");
  const SamplingOptions before = m.sampling;
  ReinitEvalOptions o;
  ApplyReinitEvalOverrides(o, &m);
  EXPECT_EQ(m.sampling.rotation_noise_deg, before.rotation_noise_deg);
  EXPECT_EQ(m.sampling.top_bins, before.top_bins);
  o.rotation_noise_deg = 3;
  o.top_bins = 2;
  ApplyReinitEvalOverrides(o, &m);
  EXPECT_EQ(m.sampling.rotation_noise_deg, 3);
  EXPECT_EQ(m.sampling.top_bins, 2);
  EXPECT_EQ(m.sampling.translation_noise, before.translation_noise);
}

}  // namespace
}  // namespace handtrack
