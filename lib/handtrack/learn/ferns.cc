#include "handtrack/learn/ferns.h"

#include <H5Cpp.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "handtrack/learn/h5_util.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"
#include "handtrack/util/hdf5_check.h"
#include "handtrack/util/parallel.h"
#include "handtrack/util/random.h"
#include "handtrack/util/version.h"

namespace handtrack {

std::string FernOptions::Validate() const {
  if (num_ferns < 1) return "num_ferns must be >= 1";
  if (bits < 1 || bits > 20) return "bits must be in [1, 20]";
  if (roi_size < 2) return "roi_size must be >= 2";
  if (!(max_threshold >= 0)) return "max_threshold must be >= 0";
  if (patch_radius < 0) return "patch_radius must be >= 0";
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
}  // namespace

void FernEnsemble::Quantize() {
  const size_t per_fern = table_.size() / size_t(options_.num_ferns);
  scale_.assign(options_.num_ferns, 0.0f);
  for (int m = 0; m < options_.num_ferns; ++m) {
    float* t = table_.data() + size_t(m) * per_fern;
    float top = 0.0f;
    for (size_t k = 0; k < per_fern; ++k) top = std::max(top, std::abs(t[k]));
    const float scale = top > 0 ? top / 32767.0f : 1.0f;
    scale_[m] = scale;
    for (size_t k = 0; k < per_fern; ++k) {
      t[k] = float(int16_t(std::lround(t[k] / scale))) * scale;
    }
  }
}

void FernEnsemble::SaveTo(H5::Group& g) const {
  h5::WriteString(g, "format", "handtrack.ferns");
  h5::WriteString(g, "handtrack_version", Version());
  h5::WriteInt(g, "version", kFernsVersion);
  h5::WriteInt(g, "num_ferns", options_.num_ferns);
  h5::WriteInt(g, "bits", options_.bits);
  h5::WriteInt(g, "roi_size", options_.roi_size);
  h5::WriteInt(g, "num_classes", num_classes_);
  std::vector<int32_t> a, b;
  std::vector<float> t;
  for (const Test& test : tests_) {
    a.push_back(test.a);
    b.push_back(test.b);
    t.push_back(test.threshold);
  }
  using H5::PredType;
  h5::WriteVector(g, "test_a", PredType::NATIVE_INT32, a, PredType::STD_I32LE);
  h5::WriteVector(g, "test_b", PredType::NATIVE_INT32, b, PredType::STD_I32LE);
  h5::WriteVector(g, "test_threshold", PredType::NATIVE_FLOAT, t,
                  PredType::IEEE_F32LE);
  // The table as 16-bit integers with a scale per fern (Quantize()).
  const size_t per_fern = table_.size() / size_t(options_.num_ferns);
  std::vector<int16_t> q(table_.size());
  for (size_t k = 0; k < table_.size(); ++k) {
    q[k] = int16_t(std::lround(table_[k] / scale_[k / per_fern]));
  }
  h5::WriteVector(g, "table", PredType::NATIVE_INT16, q, PredType::STD_I16LE);
  h5::WriteVector(g, "table_scale", PredType::NATIVE_FLOAT, scale_,
                  PredType::IEEE_F32LE);
  h5::WriteVector(g, "bias", PredType::NATIVE_FLOAT, bias_,
                  PredType::IEEE_F32LE);
}

FernEnsemble FernEnsemble::LoadFrom(const H5::Group& g) {
  using H5::PredType;
  FernEnsemble e;
  if (!g.attrExists("format") ||
      h5::ReadString(g, "format") != "handtrack.ferns") {
    HT_THROW("format is not handtrack.ferns");
  }
  const int version = h5::ReadInt(g, "version");
  if (version != kFernsVersion) {
    HT_THROW("unsupported handtrack.ferns version ", version,
             " (this build reads version ", kFernsVersion, ")");
  }
  e.options_.num_ferns = h5::ReadInt(g, "num_ferns");
  e.options_.bits = h5::ReadInt(g, "bits");
  e.options_.roi_size = h5::ReadInt(g, "roi_size");
  e.num_classes_ = h5::ReadInt(g, "num_classes");
  const std::string problem = e.options_.Validate();
  if (!problem.empty() || e.num_classes_ < 2) {
    HT_THROW("invalid header: ", problem);
  }
  // Bounds that keep the products below from overflowing; real models are
  // far smaller (the tables' sizes are checked against the file's data).
  if (e.options_.roi_size > 4096 || e.options_.num_ferns > (1 << 20) ||
      e.num_classes_ > (1 << 20)) {
    HT_THROW("invalid header: roi_size ", e.options_.roi_size, ", num_ferns ",
             e.options_.num_ferns, " or num_classes ", e.num_classes_,
             " too large");
  }
  const long tests = long(e.options_.num_ferns) * e.options_.bits;
  const auto a =
      h5::ReadVector<int32_t>(g, "test_a", PredType::NATIVE_INT32, tests);
  const auto b =
      h5::ReadVector<int32_t>(g, "test_b", PredType::NATIVE_INT32, tests);
  const auto t =
      h5::ReadVector<float>(g, "test_threshold", PredType::NATIVE_FLOAT, tests);
  const long pixels = long(e.options_.roi_size) * e.options_.roi_size;
  for (long k = 0; k < tests; ++k) {
    if (a[k] < 0 || a[k] >= pixels || b[k] < 0 || b[k] >= pixels) {
      HT_THROW("test ", k, " probes a pixel outside the RoI");
    }
    e.tests_.push_back({a[k], b[k], t[k]});
  }
  const size_t per_fern = (size_t(1) << e.options_.bits) * e.num_classes_;
  const auto q =
      h5::ReadVector<int16_t>(g, "table", PredType::NATIVE_INT16,
                              long(size_t(e.options_.num_ferns) * per_fern));
  e.scale_ = h5::ReadVector<float>(g, "table_scale", PredType::NATIVE_FLOAT,
                                   e.options_.num_ferns);
  e.table_.resize(q.size());
  for (size_t k = 0; k < q.size(); ++k) {
    e.table_[k] = float(q[k]) * e.scale_[k / per_fern];
  }
  e.bias_ =
      h5::ReadVector<float>(g, "bias", PredType::NATIVE_FLOAT, e.num_classes_);
  return e;
}

void FernEnsemble::Save(const std::filesystem::path& path) const {
  H5::Exception::dontPrint();
  WriteFileAtomically(path, [&](const std::filesystem::path& tmp) {
    h5::WriteMemoryFile(tmp, "ferns " + path.string(), [&](H5::H5File& f) {
      H5::Group root = f.openGroup("/");
      SaveTo(root);
    });
  });
}

FernEnsemble FernEnsemble::Load(const std::filesystem::path& path) {
  H5::Exception::dontPrint();
  CheckFileExists(path, "ferns file");
  try {
    CheckHdf5File(path);
    H5::H5File f(path.string(), H5F_ACC_RDONLY);
    return LoadFrom(f.openGroup("/"));
  } catch (const Error& err) {
    HT_THROW("cannot read ferns ", path.string(), ": ", err.what());
  } catch (const H5::Exception& err) {
    HT_THROW("cannot read ferns ", path.string(), ": ", err.getDetailMsg(),
             " (truncated or damaged file?)");
  }
}

}  // namespace handtrack
