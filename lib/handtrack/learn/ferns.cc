#include "handtrack/learn/ferns.h"

#include <H5Cpp.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"
#include "handtrack/util/parallel.h"
#include "handtrack/util/random.h"
#include "handtrack/util/version.h"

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

namespace {

constexpr int kFernsVersion = 1;

template <typename T>
void WriteVector(H5::H5File& f, const std::string& name,
                 const H5::PredType& type, const std::vector<T>& v) {
  const hsize_t n = v.size();
  H5::DSetCreatPropList props;
  if (n > 0) {
    const hsize_t chunk = std::min<hsize_t>(n, 1 << 16);
    props.setChunk(1, &chunk);
    props.setDeflate(4);
  }
  f.createDataSet(name, type, H5::DataSpace(1, &n), props)
      .write(v.data(), type);
}

template <typename T>
std::vector<T> ReadVector(const H5::H5File& f, const std::string& name,
                          const H5::PredType& type, size_t expected) {
  if (!f.nameExists(name)) HT_THROW("missing dataset '", name, "'");
  H5::DataSet d = f.openDataSet(name);
  hsize_t n = 0;
  if (d.getSpace().getSimpleExtentNdims() != 1) HT_THROW(name, " is not 1-D");
  d.getSpace().getSimpleExtentDims(&n);
  if (n != expected)
    HT_THROW(name, " has ", n, " entries, expected ", expected);
  std::vector<T> v(n);
  if (n > 0) d.read(v.data(), type);
  return v;
}

int ReadIntAttribute(const H5::H5Object& o, const std::string& name) {
  if (!o.attrExists(name)) HT_THROW("missing attribute '", name, "'");
  int v = 0;
  o.openAttribute(name).read(H5::PredType::NATIVE_INT32, &v);
  return v;
}

}  // namespace

void FernEnsemble::Save(const std::filesystem::path& path) const {
  H5::Exception::dontPrint();
  WriteFileAtomically(path, [&](const std::filesystem::path& tmp) {
    try {
      H5::H5File f(tmp.string(), H5F_ACC_TRUNC);
      H5::Group root = f.openGroup("/");
      H5::StrType str(H5::PredType::C_S1, H5T_VARIABLE);
      root.createAttribute("format", str, H5::DataSpace(H5S_SCALAR))
          .write(str, std::string("handtrack.ferns"));
      root.createAttribute("handtrack_version", str, H5::DataSpace(H5S_SCALAR))
          .write(str, std::string(Version()));
      for (const auto& [name, value] : std::vector<std::pair<const char*, int>>{
               {"version", kFernsVersion},
               {"num_ferns", options_.num_ferns},
               {"bits", options_.bits},
               {"roi_size", options_.roi_size},
               {"num_classes", num_classes_}}) {
        root.createAttribute(name, H5::PredType::NATIVE_INT32,
                             H5::DataSpace(H5S_SCALAR))
            .write(H5::PredType::NATIVE_INT32, &value);
      }
      std::vector<int32_t> a, b;
      std::vector<float> t;
      for (const Test& test : tests_) {
        a.push_back(test.a);
        b.push_back(test.b);
        t.push_back(test.threshold);
      }
      WriteVector(f, "test_a", H5::PredType::NATIVE_INT32, a);
      WriteVector(f, "test_b", H5::PredType::NATIVE_INT32, b);
      WriteVector(f, "test_threshold", H5::PredType::NATIVE_FLOAT, t);
      WriteVector(f, "table", H5::PredType::NATIVE_FLOAT, table_);
      WriteVector(f, "bias", H5::PredType::NATIVE_FLOAT, bias_);
    } catch (const H5::Exception& e) {
      HT_THROW("cannot write ferns ", path.string(), ": ", e.getDetailMsg());
    }
  });
}

FernEnsemble FernEnsemble::Load(const std::filesystem::path& path) {
  H5::Exception::dontPrint();
  CheckFileExists(path, "ferns file");
  FernEnsemble e;
  try {
    if (!H5::H5File::isHdf5(path.string())) HT_THROW("not an HDF5 file");
    H5::H5File f(path.string(), H5F_ACC_RDONLY);
    H5::Group root = f.openGroup("/");
    std::string format;
    if (root.attrExists("format")) {
      H5::Attribute a = root.openAttribute("format");
      a.read(a.getStrType(), format);
    }
    if (format != "handtrack.ferns") HT_THROW("format is not handtrack.ferns");
    const int version = ReadIntAttribute(root, "version");
    if (version != kFernsVersion) {
      HT_THROW("unsupported handtrack.ferns version ", version,
               " (this build reads version ", kFernsVersion, ")");
    }
    e.options_.num_ferns = ReadIntAttribute(root, "num_ferns");
    e.options_.bits = ReadIntAttribute(root, "bits");
    e.options_.roi_size = ReadIntAttribute(root, "roi_size");
    e.num_classes_ = ReadIntAttribute(root, "num_classes");
    const std::string problem = e.options_.Validate();
    if (!problem.empty() || e.num_classes_ < 2)
      HT_THROW("invalid header: ", problem);
    const size_t tests = size_t(e.options_.num_ferns) * e.options_.bits;
    const auto a =
        ReadVector<int32_t>(f, "test_a", H5::PredType::NATIVE_INT32, tests);
    const auto b =
        ReadVector<int32_t>(f, "test_b", H5::PredType::NATIVE_INT32, tests);
    const auto t = ReadVector<float>(f, "test_threshold",
                                     H5::PredType::NATIVE_FLOAT, tests);
    const int pixels = e.options_.roi_size * e.options_.roi_size;
    for (size_t k = 0; k < tests; ++k) {
      if (a[k] < 0 || a[k] >= pixels || b[k] < 0 || b[k] >= pixels) {
        HT_THROW("test ", k, " probes a pixel outside the RoI");
      }
      e.tests_.push_back({a[k], b[k], t[k]});
    }
    e.table_ =
        ReadVector<float>(f, "table", H5::PredType::NATIVE_FLOAT,
                          size_t(e.options_.num_ferns) *
                              (size_t(1) << e.options_.bits) * e.num_classes_);
    e.bias_ = ReadVector<float>(f, "bias", H5::PredType::NATIVE_FLOAT,
                                e.num_classes_);
  } catch (const Error& err) {
    HT_THROW("cannot read ferns ", path.string(), ": ", err.what());
  } catch (const H5::Exception& err) {
    HT_THROW("cannot read ferns ", path.string(), ": ", err.getDetailMsg(),
             " (truncated or damaged file?)");
  }
  return e;
}

}  // namespace handtrack
