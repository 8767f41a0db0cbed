#pragma once

#include <cstdint>
#include <string>

#include "handtrack/learn/convnet.h"
#include "handtrack/learn/ferns.h"
#include "handtrack/learn/forest.h"
#include "handtrack/learn/jungle.h"
#include "handtrack/reinit/layer1.h"
#include "handtrack/reinit/predictors.h"
#include "handtrack/train/reinit_data.h"
#include "handtrack/util/logging.h"

namespace handtrack {

// Training of the reinitializer's layer 1 (docs/reinitializer.md).
struct Layer1Options {
  Layer1Kind kind = Layer1Kind::kFerns;
  FernOptions ferns;     // kind kFerns
  ForestOptions forest;  // kind kForest
  JungleOptions jungle;  // kind kJungle
  ConvNetOptions cnn;    // kind kConvNet
  PixelSampling pixels;  // per-pixel kinds
  uint64_t seed = 1;     // pixel sampling
  int num_threads = 0;   // 0 = all cores
  Layer1Options();       // the paper's best settings per kind
  std::string Validate() const;

  // Every field by name, for the options serializer (io/options_json.h):
  // calls v(name, self.field) for each, v(name, self.field, to_name,
  // from_name) for enums.
  template <typename Self, typename Visitor>
  static void Fields(Self& self, Visitor& v) {
    v("kind", self.kind, Layer1KindName, ParseLayer1Kind);
    v("ferns", self.ferns);
    v("forest", self.forest);
    v("jungle", self.jungle);
    v("cnn", self.cnn);
    v("pixels", self.pixels);
    v("seed", self.seed);
    v("num_threads", self.num_threads);
  }
};

struct Layer1Summary {
  long images = 0;         // training RoIs
  long pixels = 0;         // training pixels (per-pixel kinds; 0 for ferns)
  double seconds = 0.0;    // wall time
  size_t model_bytes = 0;  // Layer1Classifier::MemoryBytes
  std::string BriefReport() const;
};

// Trains layer 1 on `data`'s RoIs and rotation bins (labels in
// [0, num_bins)). Throws on invalid options or labels. Deterministic for the
// options' seeds whatever the thread count.
Layer1Classifier TrainLayer1(const ReinitData& data, int num_bins,
                             const Layer1Options& options,
                             const ProgressFn& progress = nullptr,
                             Layer1Summary* summary = nullptr);

}  // namespace handtrack
