// The options serializer on the runtime's and the trainers' options.
#include "handtrack/io/options_json.h"

#include <gtest/gtest.h>

#include "handtrack/track/tracker.h"
#include "handtrack/train/train_layer1.h"
#include "handtrack/train/train_layer2.h"

namespace handtrack {
namespace {

template <typename T>
T RoundTrip(const T& options) {
  T out;
  FromJson(OptionsJson::parse(ToJson(options).dump(2)), &out, "test");
  return out;
}

TEST(OptionsJson, TrackerOptionsRoundTrip) {
  TrackerOptions o;
  o.roi.size = 128;
  o.roi.fill_passes = 0;
  o.fitter.pso.particles = 64;
  o.fitter.pso.social = 0.25;
  o.fitter.swarm_per_bin = false;
  o.fitter.perturbation.wrist_deg = 3.5;
  o.render.truncation = 0.05f;
  o.reinit_ablation.random_bins = true;
  o.min_confidence = 0.25;
  o.seed = 12345678901234ull;
  const TrackerOptions back = RoundTrip(o);
  EXPECT_EQ(ToJson(back), ToJson(o));
  EXPECT_EQ(back.roi.size, 128);
  EXPECT_EQ(back.fitter.pso.social, 0.25);
  EXPECT_FALSE(back.fitter.swarm_per_bin);
  EXPECT_EQ(back.render.truncation, 0.05f);
  EXPECT_TRUE(back.reinit_ablation.random_bins);
  EXPECT_EQ(back.seed, o.seed);
  // The defaults differ from the changed options, so the test can fail.
  EXPECT_NE(ToJson(TrackerOptions()), ToJson(o));
}

TEST(OptionsJson, TrackerOptionsNameEveryStage) {
  const OptionsJson j = ToJson(TrackerOptions());
  for (const char* key : {"roi", "fitter", "render", "min_confidence",
                          "use_reinitializer", "reinit_ablation", "seed"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["fitter"]["pso"]["inertia"].get<double>(),
            FitterOptions::DefaultPso().inertia);
  EXPECT_EQ(j["roi"]["size"].get<int>(), 64);
}

TEST(OptionsJson, LearnerOptionsRoundTrip) {
  Layer1Options l1;
  l1.kind = Layer1Kind::kJungle;
  l1.jungle.max_width = 77;
  l1.ferns.training = "naive_bayes";
  l1.pixels.feature_radius = 0.2f;
  l1.cnn.channels = "8,16";
  l1.cnn.learning_rate = 3e-4;
  const Layer1Options l1_back = RoundTrip(l1);
  EXPECT_EQ(l1_back.kind, Layer1Kind::kJungle);
  EXPECT_EQ(l1_back.jungle.max_width, 77);
  EXPECT_EQ(l1_back.ferns.training, "naive_bayes");
  EXPECT_EQ(l1_back.cnn.channels, "8,16");
  EXPECT_EQ(l1_back.cnn.learning_rate, 3e-4);
  EXPECT_EQ(ToJson(l1_back), ToJson(l1));
  EXPECT_EQ(ToJson(l1)["kind"], "jungle");

  Layer2Options l2;
  l2.jungle.max_depth = 7;
  EXPECT_EQ(RoundTrip(l2).jungle.max_depth, 7);
  SegmenterOptions seg;
  seg.forest.num_trees = 5;
  EXPECT_EQ(RoundTrip(seg).forest.num_trees, 5);
}

TEST(OptionsJson, ABadLayer1KindIsNamed) {
  Layer1Options l1;
  try {
    FromJson(OptionsJson::parse(R"({"kind": "svm"})"), &l1, "cfg.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "cfg.json: kind: layer-1 model must be ferns, forest, jungle "
              "or cnn, got 'svm'");
  }
}

}  // namespace
}  // namespace handtrack
