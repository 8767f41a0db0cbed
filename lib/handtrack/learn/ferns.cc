#include "handtrack/learn/ferns.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "handtrack/util/error.h"
#include "handtrack/util/parallel.h"
#include "handtrack/util/random.h"

namespace handtrack {

std::string FernOptions::Validate() const {
  if (num_ferns < 1) return "num_ferns must be >= 1";
  if (bits < 1 || bits > 20) return "bits must be in [1, 20]";
  if (roi_size < 2) return "roi_size must be >= 2";
  if (!(max_threshold >= 0)) return "max_threshold must be >= 0";
  if (training != "discriminative" && training != "naive_bayes") {
    return "training must be discriminative or naive_bayes, got '" + training +
           "'";
  }
  if (epochs < 0 || !(learning_rate > 0) || !(l2 >= 0)) {
    return "epochs >= 0, learning_rate > 0 and l2 >= 0 required";
  }
  if (num_threads < 0) return "num_threads must be >= 0";
  return "";
}

std::vector<float> FernEnsemble::Normalize(const DepthImage& roi, float z_bg) {
  std::vector<float> valid;
  for (float z : roi.pixels()) {
    if (z < z_bg) valid.push_back(z);
  }
  float median = 0.0f;
  if (!valid.empty()) {
    std::nth_element(valid.begin(), valid.begin() + valid.size() / 2,
                     valid.end());
    median = valid[valid.size() / 2];
  }
  std::vector<float> out(roi.size());
  for (size_t i = 0; i < roi.size(); ++i) {
    const float z = roi.data()[i];
    out[i] = z < z_bg ? z - median : 1.0f;
  }
  return out;
}

std::vector<uint32_t> FernEnsemble::Codes(const std::vector<float>& n) const {
  std::vector<uint32_t> codes(options_.num_ferns, 0);
  for (int m = 0; m < options_.num_ferns; ++m) {
    uint32_t code = 0;
    for (int k = 0; k < options_.bits; ++k) {
      const Test& t = tests_[size_t(m) * options_.bits + k];
      code = (code << 1) | uint32_t(n[t.a] - n[t.b] > t.threshold);
    }
    codes[m] = code;
  }
  return codes;
}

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
  for (int i = 0; i < options.num_ferns * options.bits; ++i) {
    f.tests_.push_back(
        {rng.UniformInt(s * s), rng.UniformInt(s * s),
         float(rng.Uniform(-options.max_threshold, options.max_threshold))});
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
    if (nb) return f;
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
  return f;
}

std::vector<float> FernEnsemble::Scores(const DepthImage& roi,
                                        float z_bg) const {
  HT_CHECK(
      roi.width() == options_.roi_size && roi.height() == options_.roi_size,
      "ferns: RoI is ", roi.width(), "x", roi.height(), ", expected ",
      options_.roi_size, "x", options_.roi_size);
  const std::vector<uint32_t> codes = Codes(Normalize(roi, z_bg));
  const size_t rows = size_t(1) << options_.bits, c = size_t(num_classes_);
  std::vector<float> scores(bias_);
  for (int m = 0; m < options_.num_ferns; ++m) {
    const float* r = table_.data() + (size_t(m) * rows + codes[m]) * c;
    for (size_t k = 0; k < c; ++k) scores[k] += r[k];
  }
  return scores;
}

std::vector<float> FernEnsemble::Probabilities(const DepthImage& roi,
                                               float z_bg) const {
  std::vector<float> p = Scores(roi, z_bg);
  const float top = *std::max_element(p.begin(), p.end());
  float sum = 0.0f;
  for (float& v : p) sum += (v = std::exp(v - top));
  for (float& v : p) v /= sum;
  return p;
}

int FernEnsemble::Classify(const DepthImage& roi, float z_bg) const {
  const std::vector<float> s = Scores(roi, z_bg);
  return int(std::max_element(s.begin(), s.end()) - s.begin());
}

}  // namespace handtrack
