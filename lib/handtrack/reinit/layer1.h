#pragma once

#include <string>
#include <variant>
#include <vector>

#include "handtrack/image/image.h"
#include "handtrack/learn/convnet.h"
#include "handtrack/learn/ferns.h"
#include "handtrack/reinit/predictors.h"

namespace handtrack {

class Rng;

// Layer 1 of the reinitializer: a distribution over the global rotation
// bins from the whole RoI. Three learners of the paper's Table 2 (a
// discriminative ferns ensemble on the whole RoI, or a per-pixel forest or
// jungle averaged over random foreground pixels) and one beyond it, a small
// convolutional network on the whole RoI (learn/convnet.h). Trained by
// TrainLayer1 (handtrack/train/train_layer1.h).
enum class Layer1Kind { kFerns, kForest, kJungle, kConvNet };
// "ferns", "forest", "jungle" or "cnn"; throws naming the accepted names.
Layer1Kind ParseLayer1Kind(const std::string& name);
std::string Layer1KindName(Layer1Kind kind);

class Layer1Classifier {
 public:
  // One alternative per Layer1Kind, in its order.
  using Model =
      std::variant<FernEnsemble, PixelClassForest, PixelClassJungle, ConvNet>;

  Layer1Classifier() = default;
  // `pixels` is how the per-pixel learners sample pixels (ignored by the
  // holistic ferns and network).
  Layer1Classifier(Model model, int num_bins, const PixelSampling& pixels);

  // Distribution over the bins (sums to 1). Per-pixel models average the
  // leaf distributions of test_pixels random foreground pixels drawn with
  // `rng`; an RoI without foreground gives the uniform distribution.
  std::vector<double> Predict(const DepthImage& roi, float focal, float z_bg,
                              Rng& rng) const;

  Layer1Kind kind() const { return Layer1Kind(model_.index()); }
  const Model& model() const { return model_; }
  int num_bins() const { return num_bins_; }
  size_t MemoryBytes() const;
  // Depth of the deepest tree / DAG (ferns: bits; network: layers), count
  // of trees / DAGs / ferns (network: parameters) and the widest DAG level
  // (jungles; else 0), for reports.
  int Depth() const;
  int Count() const;
  int Width() const;
  const PixelSampling& pixels() const { return pixels_; }
  void set_test_pixels(int n) { pixels_.test_pixels = n; }

  // Compact storage (float32 tables; ferns 16-bit), see forest_io.h.
  void Compact();

 private:
  Model model_;
  int num_bins_ = 0;
  PixelSampling pixels_;
};

}  // namespace handtrack
