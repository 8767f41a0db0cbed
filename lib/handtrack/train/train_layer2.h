#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>

#include "handtrack/learn/jungle.h"
#include "handtrack/reinit/layer2.h"
#include "handtrack/reinit/predictors.h"
#include "handtrack/reinit/reinit_model.h"
#include "handtrack/train/reinit_data.h"
#include "handtrack/util/logging.h"

namespace handtrack {

// Training of the reinitializer's layer 2 (docs/reinitializer.md).
struct Layer2Options {
  JungleOptions jungle;  // shared by the three predictors of a bin
  PixelSampling pixels;
  uint64_t seed = 1;    // pixel sampling
  int num_threads = 0;  // bins train in parallel; 0 = all cores
  Layer2Options();
  std::string Validate() const;

  // Every field by name, for the options serializer (io/options_json.h):
  // calls v(name, self.field) for each, v(name, self.field, to_name,
  // from_name) for enums.
  template <typename Self, typename Visitor>
  static void Fields(Self& self, Visitor& v) {
    v("jungle", self.jungle);
    v("pixels", self.pixels);
    v("seed", self.seed);
    v("num_threads", self.num_threads);
  }
};

struct Layer2Summary {
  int bins = 0;          // bins covered
  int empty_bins = 0;    // of those, bins without training images
  double seconds = 0.0;  // wall time
  std::string BriefReport() const;
};

// Trains the predictors of `bin` on the examples whose bin it is; nullopt if
// it has none. Deterministic for the options' seeds.
std::optional<BinPredictors> TrainBin(const ReinitData& data, int bin,
                                      const Eigen::Quaterniond& bin_centre,
                                      int num_proto_poses,
                                      const Layer2Options& options);

// Trains bins [first_bin, last_bin] of `model` (its rotation bins and
// proto-poses) in parallel, one bin per task, and stores them with their
// pixel sampling in the model; the bins count as covered. The result does
// not depend on the thread count.
void TrainLayer2(const ReinitData& data, int first_bin, int last_bin,
                 const Layer2Options& options, ReinitModel* model,
                 const ProgressFn& progress = nullptr,
                 Layer2Summary* summary = nullptr);

}  // namespace handtrack
