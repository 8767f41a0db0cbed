#include "handtrack/learn/convnet.h"

#include <H5Cpp.h>
#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "handtrack/learn/ferns.h"
#include "handtrack/learn/h5_util.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"
#include "handtrack/util/hdf5_check.h"
#include "handtrack/util/random.h"
#include "handtrack/util/version.h"

namespace handtrack {

namespace {

constexpr int kConvNetVersion = 1;

}  // namespace

std::vector<int> ConvNetOptions::ChannelList() const {
  std::vector<int> out;
  std::stringstream in(channels);
  std::string item;
  while (std::getline(in, item, ',')) {
    size_t used = 0;
    int c = 0;
    try {
      c = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || c < 1 || c > 1024) {
      HT_THROW(
          "convnet channels must be a comma-separated list of counts in "
          "[1, 1024], got '",
          channels, "'");
    }
    out.push_back(c);
  }
  if (out.empty() || out.size() > 8) {
    HT_THROW("convnet channels must list 1 to 8 blocks, got '", channels, "'");
  }
  return out;
}

std::string ConvNetOptions::Validate() const {
  try {
    ChannelList();
  } catch (const Error& e) {
    return e.what();
  }
  if (hidden < 1 || hidden > 65536) return "hidden must be in [1, 65536]";
  if (!(depth_range > 0.0)) return "depth_range must be > 0";
  if (epochs < 0 || batch < 1) return "epochs >= 0 and batch >= 1 required";
  if (!(learning_rate > 0.0) || !(weight_decay >= 0.0)) {
    return "learning_rate > 0 and weight_decay >= 0 required";
  }
  if (!(validation_share >= 0.0 && validation_share < 0.5)) {
    return "validation_share must be in [0, 0.5)";
  }
  if (random_turns != 1 && random_turns != 2 && random_turns != 4) {
    return "random_turns must be 1, 2 or 4";
  }
  if (num_threads < 0) return "num_threads must be >= 0";
  return "";
}

ConvNet::ConvNet(const ConvNetOptions& options, int roi_size, int num_classes)
    : options_(options), roi_size_(roi_size), num_classes_(num_classes) {
  const std::string problem = options.Validate();
  HT_CHECK(problem.empty(), "convnet options: ", problem);
  Build();
  // He initialization (the output layer: variance 1 / fan-in).
  for (size_t l = 0; l < layers_.size(); ++l) {
    const Layer& layer = layers_[l];
    const bool block = l < channels_.size();
    const double fan_in = block ? layer.in * 9.0 : double(layer.in);
    const double gain = l + 1 == layers_.size() ? 1.0 : 2.0;
    const double sigma = std::sqrt(gain / fan_in);
    Rng rng(options.seed, 7000 + l);
    for (long i = layer.weights; i < layer.bias; ++i) {
      params_[i] = float(rng.Normal(0.0, sigma));
    }
  }
}

void ConvNet::Build() {
  channels_ = options_.ChannelList();
  const int blocks = int(channels_.size());
  if (roi_size_ < 1 || roi_size_ > 4096 || roi_size_ % (1 << blocks) != 0) {
    HT_THROW("convnet: RoI size ", roi_size_,
             " must be a positive multiple of 2^", blocks,
             " (one halving "
             "per block)");
  }
  if (num_classes_ < 2 || num_classes_ > 65536) {
    HT_THROW("convnet: ", num_classes_, " classes (need 2 to 65536)");
  }
  layers_.clear();
  long offset = 0;
  int in = 1, size = roi_size_;
  auto add = [&](int lin, int lout, long weights, int lsize) {
    Layer layer;
    layer.in = lin;
    layer.out = lout;
    layer.size = lsize;
    layer.weights = offset;
    layer.bias = offset + weights;
    offset = layer.bias + lout;
    layers_.push_back(layer);
  };
  for (int c : channels_) {
    add(in, c, long(c) * in * 9, size);
    in = c;
    size /= 2;
  }
  const long features = long(in) * size * size;
  HT_CHECK(features <= (1 << 24), "convnet: too many features");
  add(int(features), options_.hidden, features * options_.hidden, 0);
  add(options_.hidden, num_classes_, long(options_.hidden) * num_classes_, 0);
  params_.assign(size_t(offset), 0.0f);
}

std::vector<float> ConvNet::Input(const DepthImage& roi, float z_bg) const {
  HT_CHECK(roi.width() == roi_size_ && roi.height() == roi_size_,
           "convnet: RoI is ", roi.width(), " x ", roi.height(),
           ", the network takes ", roi_size_, " x ", roi_size_);
  std::vector<float> x = FernEnsemble::Normalize(roi, z_bg);
  const float scale = float(1.0 / options_.depth_range);
  for (float& v : x) {
    // NaN (never produced by Normalize for a finite RoI) maps to background.
    v = std::isnan(v) ? 1.0f : std::clamp(v * scale, -1.0f, 1.0f);
  }
  return x;
}

std::vector<float> ConvNet::Scores(const DepthImage& roi, float z_bg) const {
  const std::vector<float> x = Input(roi, z_bg);
  convnet_internal::Workspace ws;
  convnet_internal::Forward(*this, x.data(), 1, &ws);
  return ws.logits;
}

std::vector<float> ConvNet::Probabilities(const DepthImage& roi,
                                          float z_bg) const {
  std::vector<float> s = Scores(roi, z_bg);
  const float top = *std::max_element(s.begin(), s.end());
  double sum = 0.0;
  for (float& v : s) {
    v = std::exp(v - top);
    sum += v;
  }
  for (float& v : s) v = float(v / sum);
  return s;
}

void ConvNet::SaveTo(H5::Group& g) const {
  using H5::PredType;
  h5::WriteString(g, "format", "handtrack.convnet");
  h5::WriteString(g, "handtrack_version", Version());
  h5::WriteInt(g, "version", kConvNetVersion);
  h5::WriteInt(g, "roi_size", roi_size_);
  h5::WriteInt(g, "num_classes", num_classes_);
  h5::WriteString(g, "channels", options_.channels);
  h5::WriteInt(g, "hidden", options_.hidden);
  h5::WriteDouble(g, "depth_range", options_.depth_range);
  h5::WriteVector(g, "parameters", PredType::NATIVE_FLOAT, params_,
                  PredType::IEEE_F32LE);
}

ConvNet ConvNet::LoadFrom(const H5::Group& g) {
  using H5::PredType;
  if (!g.attrExists("format") ||
      h5::ReadString(g, "format") != "handtrack.convnet") {
    HT_THROW("format is not handtrack.convnet");
  }
  const int version = h5::ReadInt(g, "version");
  if (version != kConvNetVersion) {
    HT_THROW("unsupported handtrack.convnet version ", version,
             " (this build reads version ", kConvNetVersion, ")");
  }
  ConvNet net;
  net.roi_size_ = h5::ReadInt(g, "roi_size");
  net.num_classes_ = h5::ReadInt(g, "num_classes");
  net.options_.channels = h5::ReadString(g, "channels");
  net.options_.hidden = h5::ReadInt(g, "hidden");
  net.options_.depth_range = h5::ReadDouble(g, "depth_range");
  const std::string problem = net.options_.Validate();
  if (!problem.empty()) HT_THROW("invalid header: ", problem);
  net.Build();
  const long n = long(net.params_.size());
  net.params_ =
      h5::ReadVector<float>(g, "parameters", PredType::NATIVE_FLOAT, n);
  for (float v : net.params_) {
    if (!std::isfinite(v)) HT_THROW("parameters are not finite");
  }
  return net;
}

void ConvNet::Save(const std::filesystem::path& path) const {
  H5::Exception::dontPrint();
  WriteFileAtomically(path, [&](const std::filesystem::path& tmp) {
    h5::WriteMemoryFile(tmp, "convnet " + path.string(), [&](H5::H5File& f) {
      H5::Group root = f.openGroup("/");
      SaveTo(root);
    });
  });
}

ConvNet ConvNet::Load(const std::filesystem::path& path) {
  H5::Exception::dontPrint();
  CheckFileExists(path, "convnet file");
  try {
    CheckHdf5File(path);
    H5::H5File f(path.string(), H5F_ACC_RDONLY);
    return LoadFrom(f.openGroup("/"));
  } catch (const Error& err) {
    HT_THROW("cannot read convnet ", path.string(), ": ", err.what());
  } catch (const H5::Exception& err) {
    HT_THROW("cannot read convnet ", path.string(), ": ", err.getDetailMsg(),
             " (truncated or damaged file?)");
  }
}

namespace convnet_internal {

namespace {

void GemmGeneric(int m, int n, int k, const float* a, int lda, const float* b,
                 int ldb, float* c, int ldc, bool accumulate) {
  for (int i = 0; i < m; ++i) {
    float* ci = c + long(i) * ldc;
    if (!accumulate) std::fill(ci, ci + n, 0.0f);
    for (int p = 0; p < k; ++p) {
      const float aip = a[long(i) * lda + p];
      const float* bp = b + long(p) * ldb;
      for (int j = 0; j < n; ++j) ci[j] += aip * bp[j];
    }
  }
}

// R rows (1..6) of C times a 16-column panel.
template <int R>
__attribute__((target("avx2,fma"))) void PanelAvx2(int k, const float* a,
                                                   int lda, const float* b,
                                                   int ldb, float* c, int ldc,
                                                   bool accumulate) {
  __m256 acc[R][2];
  for (int r = 0; r < R; ++r) {
    acc[r][0] =
        accumulate ? _mm256_loadu_ps(c + long(r) * ldc) : _mm256_setzero_ps();
    acc[r][1] = accumulate ? _mm256_loadu_ps(c + long(r) * ldc + 8)
                           : _mm256_setzero_ps();
  }
  for (int p = 0; p < k; ++p) {
    const float* bp = b + long(p) * ldb;
    const __m256 b0 = _mm256_loadu_ps(bp);
    const __m256 b1 = _mm256_loadu_ps(bp + 8);
    for (int r = 0; r < R; ++r) {
      const __m256 ar = _mm256_broadcast_ss(a + long(r) * lda + p);
      acc[r][0] = _mm256_fmadd_ps(ar, b0, acc[r][0]);
      acc[r][1] = _mm256_fmadd_ps(ar, b1, acc[r][1]);
    }
  }
  for (int r = 0; r < R; ++r) {
    _mm256_storeu_ps(c + long(r) * ldc, acc[r][0]);
    _mm256_storeu_ps(c + long(r) * ldc + 8, acc[r][1]);
  }
}

__attribute__((target("avx2,fma"))) void GemmAvx2(int m, int n, int k,
                                                  const float* a, int lda,
                                                  const float* b, int ldb,
                                                  float* c, int ldc,
                                                  bool accumulate) {
  const int n16 = n - n % 16;
  for (int j = 0; j < n16; j += 16) {
    int i = 0;
    for (; i + 6 <= m; i += 6) {
      PanelAvx2<6>(k, a + long(i) * lda, lda, b + j, ldb, c + long(i) * ldc + j,
                   ldc, accumulate);
    }
    const float* ai = a + long(i) * lda;
    float* cij = c + long(i) * ldc + j;
    switch (m - i) {
      case 5:
        PanelAvx2<5>(k, ai, lda, b + j, ldb, cij, ldc, accumulate);
        break;
      case 4:
        PanelAvx2<4>(k, ai, lda, b + j, ldb, cij, ldc, accumulate);
        break;
      case 3:
        PanelAvx2<3>(k, ai, lda, b + j, ldb, cij, ldc, accumulate);
        break;
      case 2:
        PanelAvx2<2>(k, ai, lda, b + j, ldb, cij, ldc, accumulate);
        break;
      case 1:
        PanelAvx2<1>(k, ai, lda, b + j, ldb, cij, ldc, accumulate);
        break;
      default:
        break;
    }
  }
  if (n16 < n) {
    GemmGeneric(m, n - n16, k, a, lda, b + n16, ldb, c + n16, ldc, accumulate);
  }
}

bool HasAvx2() {
  static const bool has =
      __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has;
}

// 3 x 3 patches of x ([channels][count][size][size]) as rows of col
// ([channels * 9][count * size * size]), zero outside the image.
void Im2Col(const float* x, int channels, int count, int size, float* col) {
  const long hw = long(size) * size;
  const long n = hw * count;
  for (int c = 0; c < channels; ++c) {
    for (int ky = 0; ky < 3; ++ky) {
      for (int kx = 0; kx < 3; ++kx) {
        float* dst = col + (long(c) * 9 + ky * 3 + kx) * n;
        for (int img = 0; img < count; ++img) {
          const float* src = x + (long(c) * count + img) * hw;
          float* d = dst + img * hw;
          for (int y = 0; y < size; ++y) {
            const int sy = y + ky - 1;
            float* row = d + long(y) * size;
            if (sy < 0 || sy >= size) {
              std::fill(row, row + size, 0.0f);
              continue;
            }
            const float* s = src + long(sy) * size;
            for (int xx = 0; xx < size; ++xx) {
              const int sx = xx + kx - 1;
              row[xx] = sx >= 0 && sx < size ? s[sx] : 0.0f;
            }
          }
        }
      }
    }
  }
}

}  // namespace

void Gemm(int m, int n, int k, const float* a, int lda, const float* b, int ldb,
          float* c, int ldc, bool accumulate) {
  if (HasAvx2()) {
    GemmAvx2(m, n, k, a, lda, b, ldb, c, ldc, accumulate);
  } else {
    GemmGeneric(m, n, k, a, lda, b, ldb, c, ldc, accumulate);
  }
}

void Transpose(int rows, int cols, const float* in, float* out) {
  constexpr int kTile = 32;
  for (int i0 = 0; i0 < rows; i0 += kTile) {
    for (int j0 = 0; j0 < cols; j0 += kTile) {
      const int i1 = std::min(rows, i0 + kTile),
                j1 = std::min(cols, j0 + kTile);
      for (int i = i0; i < i1; ++i) {
        for (int j = j0; j < j1; ++j) {
          out[long(j) * rows + i] = in[long(i) * cols + j];
        }
      }
    }
  }
}

void Forward(const ConvNet& net, const float* inputs, int count,
             Workspace* ws) {
  const auto& layers = net.layers();
  const std::vector<float>& p = net.params();
  const int blocks = net.NumLayers() - 2;
  ws->col.resize(blocks);
  ws->act.resize(blocks);
  ws->argmax.resize(blocks);
  ws->pooled.resize(blocks);
  const float* x = inputs;
  for (int l = 0; l < blocks; ++l) {
    const ConvNet::Layer& layer = layers[l];
    const int size = layer.size, half = size / 2;
    const long hw = long(size) * size, n = hw * count;
    const int k = layer.in * 9;
    ws->col[l].resize(size_t(k * n));
    Im2Col(x, layer.in, count, size, ws->col[l].data());
    std::vector<float>& act = ws->act[l];
    act.resize(size_t(layer.out * n));
    for (int o = 0; o < layer.out; ++o) {
      std::fill(act.begin() + o * n, act.begin() + (o + 1) * n,
                p[layer.bias + o]);
    }
    Gemm(layer.out, int(n), k, &p[layer.weights], k, ws->col[l].data(), int(n),
         act.data(), int(n), true);
    for (float& v : act) v = std::max(v, 0.0f);
    // 2 x 2 max pooling; ties go to the first pixel in row-major order.
    const long out_hw = long(half) * half;
    std::vector<float>& pooled = ws->pooled[l];
    std::vector<int>& arg = ws->argmax[l];
    pooled.resize(size_t(layer.out * count * out_hw));
    arg.resize(pooled.size());
    for (long plane = 0; plane < long(layer.out) * count; ++plane) {
      const float* a = act.data() + plane * hw;
      for (int y = 0; y < half; ++y) {
        for (int xx = 0; xx < half; ++xx) {
          long best = long(2 * y) * size + 2 * xx;
          for (long cand : {best + 1, best + size, best + size + 1}) {
            if (a[cand] > a[best]) best = cand;
          }
          const long o = plane * out_hw + long(y) * half + xx;
          pooled[o] = a[best];
          arg[o] = int(plane * hw + best);
        }
      }
    }
    x = pooled.data();
  }
  // [channel][image][pixel] -> [image][channel * pixels + pixel].
  const ConvNet::Layer& dense1 = layers[blocks];
  const ConvNet::Layer& dense2 = layers[blocks + 1];
  const int last = layers[blocks - 1].out;
  const long per = dense1.in / last;
  ws->flat.resize(size_t(count) * dense1.in);
  for (int c = 0; c < last; ++c) {
    for (int img = 0; img < count; ++img) {
      std::copy(x + (long(c) * count + img) * per,
                x + (long(c) * count + img + 1) * per,
                ws->flat.begin() + long(img) * dense1.in + c * per);
    }
  }
  ws->hidden.resize(size_t(count) * dense1.out);
  for (int img = 0; img < count; ++img) {
    std::copy(p.begin() + dense1.bias, p.begin() + dense1.bias + dense1.out,
              ws->hidden.begin() + long(img) * dense1.out);
  }
  Gemm(count, dense1.out, dense1.in, ws->flat.data(), dense1.in,
       &p[dense1.weights], dense1.out, ws->hidden.data(), dense1.out, true);
  for (float& v : ws->hidden) v = std::max(v, 0.0f);
  ws->logits.resize(size_t(count) * dense2.out);
  for (int img = 0; img < count; ++img) {
    std::copy(p.begin() + dense2.bias, p.begin() + dense2.bias + dense2.out,
              ws->logits.begin() + long(img) * dense2.out);
  }
  Gemm(count, dense2.out, dense2.in, ws->hidden.data(), dense2.in,
       &p[dense2.weights], dense2.out, ws->logits.data(), dense2.out, true);
}

}  // namespace convnet_internal

}  // namespace handtrack
