// FernEnsemble::Train, in the training library (handtrack_learn_train) so
// that the runtime, which only evaluates ferns, links no training code.
#include <algorithm>
#include <cmath>
#include <numeric>

#include "handtrack/learn/ferns.h"
#include "handtrack/util/error.h"
#include "handtrack/util/parallel.h"
#include "handtrack/util/random.h"

namespace handtrack {

FernEnsemble FernEnsemble::Train(const std::vector<DepthImage>& rois,
                                 const std::vector<int>& labels,
                                 int num_classes, float z_bg,
                                 const FernOptions& options) {
  const std::string problem = options.Validate();
  HT_CHECK(problem.empty(), "fern options: ", problem);
  HT_CHECK(!rois.empty() && rois.size() == labels.size(),
           "fern training: need one label per RoI");
  HT_CHECK(num_classes >= 2, "fern training: need at least 2 classes");
  const int s = options.roi_size;
  FernEnsemble f;
  f.options_ = options;
  f.num_classes_ = num_classes;
  Rng rng(options.seed);
  const int r = options.patch_radius;
  for (int m = 0; m < options.num_ferns; ++m) {
    // A fern's pixels lie in a patch around its centre (the whole RoI when
    // patch_radius is 0).
    const int cx = rng.UniformInt(s), cy = rng.UniformInt(s);
    auto pixel = [&] {
      if (r <= 0) return rng.UniformInt(s * s);
      const int x = std::clamp(cx + rng.UniformInt(2 * r + 1) - r, 0, s - 1);
      const int y = std::clamp(cy + rng.UniformInt(2 * r + 1) - r, 0, s - 1);
      return y * s + x;
    };
    for (int k = 0; k < options.bits; ++k) {
      const int a = pixel(), b = pixel();
      f.tests_.push_back(
          {a, b,
           float(rng.Uniform(-options.max_threshold, options.max_threshold))});
    }
  }
  const long n = long(rois.size());
  std::vector<std::vector<uint32_t>> codes(n);
  ParallelFor(0, n, options.num_threads, [&](long i, int) {
    HT_CHECK(rois[i].width() == s && rois[i].height() == s,
             "fern training: RoI ", i, " is not ", s, "x", s);
    HT_CHECK(labels[i] >= 0 && labels[i] < num_classes, "fern training: label ",
             labels[i], " out of range");
    codes[i] = f.Codes(Normalize(rois[i], z_bg));
  });
  const size_t rows = size_t(1) << options.bits;
  const size_t c = size_t(num_classes);
  f.table_.assign(size_t(options.num_ferns) * rows * c, 0.0f);
  f.bias_.assign(c, 0.0f);
  auto row = [&](int m, uint32_t code) {
    return f.table_.data() + (size_t(m) * rows + code) * c;
  };
  // Naive Bayes: log P(code | class) with add-one smoothing; also the
  // starting point of the discriminative training.
  std::vector<double> class_count(c, 0.0);
  for (long i = 0; i < n; ++i) class_count[labels[i]] += 1.0;
  {
    std::vector<double> counts(f.table_.size(), 0.0);
    for (long i = 0; i < n; ++i) {
      for (int m = 0; m < options.num_ferns; ++m) {
        counts[(size_t(m) * rows + codes[i][m]) * c + labels[i]] += 1.0;
      }
    }
    const bool nb = options.training == "naive_bayes";
    for (size_t k = 0; k < f.table_.size(); ++k) {
      const size_t cls = k % c;
      f.table_[k] = nb ? float(std::log((counts[k] + 1.0) /
                                        (class_count[cls] + double(rows))))
                       : 0.0f;
    }
    for (size_t k = 0; k < c; ++k) {
      f.bias_[k] = float(std::log((class_count[k] + 1.0) / (n + double(c))));
    }
    if (nb) {
      f.Quantize();
      return f;
    }
  }
  // Discriminative: SGD on the softmax cross-entropy; each sample touches
  // only its M active rows. Fixed shuffles keep it deterministic.
  std::vector<long> order(n);
  std::iota(order.begin(), order.end(), 0L);
  std::vector<float> p(c);
  for (int epoch = 0; epoch < options.epochs; ++epoch) {
    for (long i = n - 1; i > 0; --i) {
      std::swap(order[i], order[rng.UniformInt(int(i + 1))]);
    }
    const float rate = float(options.learning_rate / (1.0 + epoch));
    for (long i : order) {
      for (size_t k = 0; k < c; ++k) p[k] = f.bias_[k];
      for (int m = 0; m < options.num_ferns; ++m) {
        const float* r = row(m, codes[i][m]);
        for (size_t k = 0; k < c; ++k) p[k] += r[k];
      }
      const float top = *std::max_element(p.begin(), p.end());
      float sum = 0.0f;
      for (float& v : p) sum += (v = std::exp(v - top));
      for (float& v : p) v /= sum;
      p[labels[i]] -= 1.0f;  // gradient of the loss w.r.t. the scores
      for (int m = 0; m < options.num_ferns; ++m) {
        float* r = row(m, codes[i][m]);
        for (size_t k = 0; k < c; ++k) {
          r[k] -= rate * (p[k] + float(options.l2) * r[k]);
        }
      }
      for (size_t k = 0; k < c; ++k) f.bias_[k] -= rate * p[k];
    }
  }
  f.Quantize();
  return f;
}

}  // namespace handtrack
