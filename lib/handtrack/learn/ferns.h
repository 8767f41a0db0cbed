#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "handtrack/image/image.h"

namespace H5 {
class Group;
}

namespace handtrack {

// Discriminative ferns ensemble (Krupka et al., "Discriminative ferns
// ensemble for hand pose recognition", CVPR 2014): a holistic classifier
// applied once to a whole RoI. Each of M ferns computes K bits, each
// comparing the normalized depth at two pixels of the S x S RoI against a
// threshold; the K-bit code selects a row of per-class scores, summed over
// the ferns. Scores are trained discriminatively (multiclass logistic
// regression on the sparse one-hot fern codes, by SGD) or, as the baseline,
// as naive-Bayes log-likelihoods of smoothed code counts.
struct FernOptions {
  int num_ferns = 20;
  int bits = 12;
  int roi_size = 64;            // S: RoIs must be S x S
  double max_threshold = 0.05;  // metres: |test threshold| <= this
  // Pixels of one fern's tests lie within +-patch_radius pixels of a random
  // centre (local depth-gradient codes, as in Krupka et al.); 0 = anywhere.
  int patch_radius = 0;
  std::string training = "discriminative";  // or "naive_bayes"
  int epochs = 8;                           // SGD passes
  double learning_rate = 0.05;
  double l2 = 1e-4;
  uint64_t seed = 1;
  int num_threads = 0;  // code computation

  std::string Validate() const;

  // Every field by name, for the options serializer (io/options_json.h):
  // calls v(name, self.field) for each, v(name, self.field, to_name,
  // from_name) for enums.
  template <typename Self, typename Visitor>
  static void Fields(Self& self, Visitor& v) {
    v("num_ferns", self.num_ferns);
    v("bits", self.bits);
    v("roi_size", self.roi_size);
    v("max_threshold", self.max_threshold);
    v("patch_radius", self.patch_radius);
    v("training", self.training);
    v("epochs", self.epochs);
    v("learning_rate", self.learning_rate);
    v("l2", self.l2);
    v("seed", self.seed);
    v("num_threads", self.num_threads);
  }
};

class FernEnsemble {
 public:
  // Normalized depth of a RoI: depth minus the median valid depth, with
  // background (>= z_bg) mapped to +1 m.
  static std::vector<float> Normalize(const DepthImage& roi, float z_bg);

  // Trains on RoIs with class labels in [0, num_classes). Defined in the
  // training library handtrack_learn_train (ferns_train.cc).
  static FernEnsemble Train(const std::vector<DepthImage>& rois,
                            const std::vector<int>& labels, int num_classes,
                            float z_bg, const FernOptions& options);

  // Per-class scores (log-probabilities up to a constant) of one RoI.
  std::vector<float> Scores(const DepthImage& roi, float z_bg) const;
  // Softmax of the scores.
  std::vector<float> Probabilities(const DepthImage& roi, float z_bg) const;
  int Classify(const DepthImage& roi, float z_bg) const;

  // HDF5, format "handtrack.ferns" version 1 (docs/formats.md); Load throws
  // naming the file on a wrong format, newer version or inconsistent sizes.
  void Save(const std::filesystem::path& path) const;
  static FernEnsemble Load(const std::filesystem::path& path);
  // The same into / from a group of an open HDF5 file (model bundles);
  // LoadFrom throws Error without naming the file.
  void SaveTo(H5::Group& group) const;
  static FernEnsemble LoadFrom(const H5::Group& group);

  int num_classes() const { return num_classes_; }
  // In memory (float table); files store the table in 16 bits.
  size_t MemoryBytes() const { return table_.size() * sizeof(float); }
  const FernOptions& options() const { return options_; }

 private:
  struct Test {
    int a, b;  // pixel indices into the S x S RoI
    float threshold;
  };
  std::vector<uint32_t> Codes(const std::vector<float>& normalized) const;
  // Rounds the table to 16-bit integers times a per-fern scale, the
  // precision files store, so that save -> load predicts identically.
  void Quantize();

  FernOptions options_;
  int num_classes_ = 0;
  std::vector<Test> tests_;   // num_ferns * bits
  std::vector<float> table_;  // [fern][code][class]
  std::vector<float> scale_;  // per fern (Quantize())
  std::vector<float> bias_;   // per class
};

}  // namespace handtrack
