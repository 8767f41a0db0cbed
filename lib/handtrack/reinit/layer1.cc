#include "handtrack/reinit/layer1.h"

#include "handtrack/learn/forest_io.h"
#include "handtrack/util/error.h"

namespace handtrack {

namespace {

template <typename... F>
struct Overloaded : F... {
  using F::operator()...;
};
template <typename... F>
Overloaded(F...) -> Overloaded<F...>;

}  // namespace

Layer1Kind ParseLayer1Kind(const std::string& name) {
  if (name == "ferns") return Layer1Kind::kFerns;
  if (name == "forest") return Layer1Kind::kForest;
  if (name == "jungle") return Layer1Kind::kJungle;
  if (name == "cnn") return Layer1Kind::kConvNet;
  HT_THROW("layer-1 model must be ferns, forest, jungle or cnn, got '", name,
           "'");
}

std::string Layer1KindName(Layer1Kind kind) {
  switch (kind) {
    case Layer1Kind::kFerns:
      return "ferns";
    case Layer1Kind::kForest:
      return "forest";
    case Layer1Kind::kJungle:
      return "jungle";
    case Layer1Kind::kConvNet:
      return "cnn";
  }
  HT_THROW("invalid layer-1 kind ", int(kind));
}

Layer1Classifier::Layer1Classifier(Model model, int num_bins,
                                   const PixelSampling& pixels)
    : model_(std::move(model)), num_bins_(num_bins), pixels_(pixels) {}

std::vector<double> Layer1Classifier::Predict(const DepthImage& roi,
                                              float focal, float z_bg,
                                              Rng& rng) const {
  std::vector<double> p(num_bins_, 0.0);
  if (const auto* ferns = std::get_if<FernEnsemble>(&model_)) {
    const std::vector<float> f = ferns->Probabilities(roi, z_bg);
    for (int b = 0; b < num_bins_; ++b) p[b] = f[b];
    return p;
  }
  if (const auto* net = std::get_if<ConvNet>(&model_)) {
    const std::vector<float> f = net->Probabilities(roi, z_bg);
    for (int b = 0; b < num_bins_; ++b) p[b] = f[b];
    return p;
  }
  const std::vector<DepthImage> one = {roi};
  PixelData data(&one, {focal}, z_bg);
  for (const auto& px :
       SampleForegroundPixels(roi, 0, pixels_.test_pixels, z_bg, rng)) {
    data.Add(px);
  }
  std::visit(Overloaded{[](const FernEnsemble&) {}, [](const ConvNet&) {},
                        [&](const auto& per_pixel) {
                          for (long i = 0; i < data.size(); ++i) {
                            AccumulateLeaves(per_pixel, data, i, &p);
                          }
                        }},
             model_);
  NormalizeDistribution(&p);
  return p;
}

size_t Layer1Classifier::MemoryBytes() const {
  return std::visit(
      Overloaded{
          // 16-bit tables.
          [](const FernEnsemble& f) { return f.MemoryBytes() / 2; },
          [&](const PixelClassForest& forest) {
            size_t bytes = 0;
            for (const auto& tree : forest) {
              bytes += CompactNodeBytes(tree.nodes, num_bins_);
            }
            return bytes;
          },
          [&](const PixelClassJungle& j) { return JungleBytes(j, num_bins_); },
          [](const ConvNet& net) { return net.MemoryBytes(); }},
      model_);
}

int Layer1Classifier::Depth() const {
  return std::visit(
      Overloaded{[](const FernEnsemble& f) { return f.options().bits; },
                 [](const PixelClassForest& forest) {
                   int d = 0;
                   for (const auto& tree : forest) {
                     d = std::max(d, tree.Depth());
                   }
                   return d;
                 },
                 [](const PixelClassJungle& j) { return MaxDagDepth(j); },
                 [](const ConvNet& net) { return net.NumLayers(); }},
      model_);
}

int Layer1Classifier::Count() const {
  return std::visit(
      Overloaded{[](const FernEnsemble& f) { return f.options().num_ferns; },
                 [](const ConvNet& net) { return int(net.NumParameters()); },
                 [](const auto& m) { return int(m.size()); }},
      model_);
}

int Layer1Classifier::Width() const {
  const auto* jungle = std::get_if<PixelClassJungle>(&model_);
  return jungle ? MaxDagWidth(*jungle) : 0;
}

void Layer1Classifier::Compact() {
  std::visit(Overloaded{[](FernEnsemble&) {}, [](ConvNet&) {},
                        [](auto& m) { handtrack::Compact(&m); }},
             model_);
}

}  // namespace handtrack
