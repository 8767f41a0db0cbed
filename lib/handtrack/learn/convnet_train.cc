// Training of the convolutional layer-1 classifier (convnet.h): minibatch
// Adam with decoupled weight decay on the softmax cross-entropy.
//
// Determinism: a minibatch is split into fixed chunks of kChunk images; each
// chunk's gradient is computed on its own (whatever thread runs it) and the
// chunks are summed in order, so the result does not depend on the thread
// count.

#include <chrono>
#include <cmath>
#include <numeric>

#include "handtrack/image/depth_image.h"
#include "handtrack/learn/convnet.h"
#include "handtrack/util/error.h"
#include "handtrack/util/parallel.h"
#include "handtrack/util/random.h"

namespace handtrack {

namespace {

using convnet_internal::Gemm;
using convnet_internal::Transpose;
using convnet_internal::Workspace;

constexpr int kChunk = 8;

// Weights in the layout the backward pass multiplies with, once per step:
// blocks' [in * 9][out], dense layers' [out][in].
std::vector<std::vector<float>> TransposedWeights(const ConvNet& net) {
  std::vector<std::vector<float>> t(net.layers().size());
  const int blocks = net.NumLayers() - 2;
  for (size_t l = 0; l < t.size(); ++l) {
    const ConvNet::Layer& layer = net.layers()[l];
    const bool block = int(l) < blocks;
    const int rows = block ? layer.out : layer.in;
    const int cols = block ? layer.in * 9 : layer.out;
    t[l].resize(size_t(rows) * cols);
    Transpose(rows, cols, &net.params()[layer.weights], t[l].data());
  }
  return t;
}

struct ChunkResult {
  double loss = 0.0;
  int correct = 0;
};

// Softmax cross-entropy of ws's logits against labels: adds to *result and,
// if dlogits is given, writes (softmax - one-hot) * scale.
void Loss(const Workspace& ws, const int* labels, int count, int classes,
          float scale, ChunkResult* result, std::vector<float>* dlogits) {
  if (dlogits) dlogits->resize(size_t(count) * classes);
  for (int img = 0; img < count; ++img) {
    const float* s = ws.logits.data() + long(img) * classes;
    const float top = *std::max_element(s, s + classes);
    double sum = 0.0;
    for (int c = 0; c < classes; ++c) sum += std::exp(double(s[c] - top));
    const int label = labels[img];
    result->loss += std::log(sum) - double(s[label] - top);
    if (std::max_element(s, s + classes) - s == label) ++result->correct;
    if (dlogits) {
      float* d = dlogits->data() + long(img) * classes;
      for (int c = 0; c < classes; ++c) {
        const double prob = std::exp(double(s[c] - top)) / sum;
        d[c] = float((prob - (c == label ? 1.0 : 0.0)) * scale);
      }
    }
  }
}

// Adds the gradient of the chunk's loss (times the scale in dlogits) to
// `grad` (the parameters' layout), from the forward pass in ws.
void Backward(const ConvNet& net, const std::vector<std::vector<float>>& wt,
              int count, std::vector<float> dlogits, Workspace* ws,
              std::vector<float>* grad) {
  const auto& layers = net.layers();
  const int blocks = net.NumLayers() - 2;
  const ConvNet::Layer& d1 = layers[blocks];
  const ConvNet::Layer& d2 = layers[blocks + 1];
  float* g = grad->data();
  std::vector<float>& tmp = ws->scratch;
  // Output layer: dW2 [hidden][classes] += hidden^T dlogits.
  tmp.resize(size_t(d2.in) * count);
  Transpose(count, d2.in, ws->hidden.data(), tmp.data());
  Gemm(d2.in, d2.out, count, tmp.data(), count, dlogits.data(), d2.out,
       g + d2.weights, d2.out, true);
  for (int img = 0; img < count; ++img) {
    for (int c = 0; c < d2.out; ++c)
      g[d2.bias + c] += dlogits[img * d2.out + c];
  }
  std::vector<float> dhidden(size_t(count) * d2.in);
  Gemm(count, d2.in, d2.out, dlogits.data(), d2.out, wt[blocks + 1].data(),
       d2.in, dhidden.data(), d2.in, false);
  for (size_t i = 0; i < dhidden.size(); ++i) {
    if (ws->hidden[i] <= 0.0f) dhidden[i] = 0.0f;
  }
  // Hidden layer.
  tmp.resize(size_t(d1.in) * count);
  Transpose(count, d1.in, ws->flat.data(), tmp.data());
  Gemm(d1.in, d1.out, count, tmp.data(), count, dhidden.data(), d1.out,
       g + d1.weights, d1.out, true);
  for (int img = 0; img < count; ++img) {
    for (int c = 0; c < d1.out; ++c)
      g[d1.bias + c] += dhidden[img * d1.out + c];
  }
  std::vector<float> dflat(size_t(count) * d1.in);
  Gemm(count, d1.in, d1.out, dhidden.data(), d1.out, wt[blocks].data(), d1.in,
       dflat.data(), d1.in, false);
  // Back to [channel][image][pixel].
  const int last = layers[blocks - 1].out;
  const long per = d1.in / last;
  std::vector<float> dpooled(dflat.size());
  for (int c = 0; c < last; ++c) {
    for (int img = 0; img < count; ++img) {
      std::copy(dflat.begin() + long(img) * d1.in + c * per,
                dflat.begin() + long(img) * d1.in + (c + 1) * per,
                dpooled.begin() + (long(c) * count + img) * per);
    }
  }
  std::vector<float> dact, dcol;
  for (int l = blocks - 1; l >= 0; --l) {
    const ConvNet::Layer& layer = layers[l];
    const int size = layer.size;
    const long hw = long(size) * size, n = hw * count;
    const int k = layer.in * 9;
    const std::vector<float>& act = ws->act[l];
    dact.assign(size_t(layer.out * n), 0.0f);
    const std::vector<int>& arg = ws->argmax[l];
    for (size_t i = 0; i < arg.size(); ++i) {
      if (act[arg[i]] > 0.0f) dact[arg[i]] += dpooled[i];
    }
    for (int o = 0; o < layer.out; ++o) {
      double sum = 0.0;
      for (long i = 0; i < n; ++i) sum += dact[o * n + i];
      g[layer.bias + o] += float(sum);
    }
    // dW^T [k][out] = col [k][n] * dact^T [n][out], added transposed.
    tmp.resize(size_t(n) * layer.out);
    Transpose(layer.out, int(n), dact.data(), tmp.data());
    std::vector<float>& dwt = ws->scratch2;
    dwt.resize(size_t(k) * layer.out);
    Gemm(k, layer.out, int(n), ws->col[l].data(), int(n), tmp.data(), layer.out,
         dwt.data(), layer.out, false);
    for (int o = 0; o < layer.out; ++o) {
      for (int q = 0; q < k; ++q) {
        g[layer.weights + long(o) * k + q] += dwt[long(q) * layer.out + o];
      }
    }
    if (l == 0) break;
    // dcol [k][n] = W^T [k][out] * dact [out][n]; scattered back to the
    // previous block's pooled output.
    dcol.resize(size_t(k) * n);
    Gemm(k, int(n), layer.out, wt[l].data(), layer.out, dact.data(), int(n),
         dcol.data(), int(n), false);
    dpooled.assign(size_t(layer.in) * n, 0.0f);
    for (int c = 0; c < layer.in; ++c) {
      for (int ky = 0; ky < 3; ++ky) {
        for (int kx = 0; kx < 3; ++kx) {
          const float* src = dcol.data() + (long(c) * 9 + ky * 3 + kx) * n;
          for (int img = 0; img < count; ++img) {
            float* dst = dpooled.data() + (long(c) * count + img) * hw;
            const float* s = src + img * hw;
            for (int y = 0; y < size; ++y) {
              const int sy = y + ky - 1;
              if (sy < 0 || sy >= size) continue;
              for (int x = 0; x < size; ++x) {
                const int sx = x + kx - 1;
                if (sx >= 0 && sx < size) {
                  dst[long(sy) * size + sx] += s[long(y) * size + x];
                }
              }
            }
          }
        }
      }
    }
  }
}

}  // namespace

double convnet_internal::LossAndGradient(const ConvNet& net,
                                         const float* inputs, const int* labels,
                                         int count, std::vector<float>* grad) {
  Workspace ws;
  convnet_internal::Forward(net, inputs, count, &ws);
  ChunkResult r;
  std::vector<float> dlogits;
  Loss(ws, labels, count, net.num_classes(), 1.0f, &r, &dlogits);
  Backward(net, TransposedWeights(net), count, std::move(dlogits), &ws, grad);
  return r.loss;
}

ConvNet ConvNet::Train(const std::vector<DepthImage>& rois,
                       const std::vector<int>& labels, int num_classes,
                       float z_bg, const ConvNetOptions& options,
                       const ProgressFn& progress,
                       std::vector<ConvNetEpoch>* epochs,
                       const std::vector<std::vector<int>>* quarter_labels) {
  const auto start = std::chrono::steady_clock::now();
  const std::string problem = options.Validate();
  HT_CHECK(problem.empty(), "convnet options: ", problem);
  HT_CHECK(!rois.empty() && rois.size() == labels.size(),
           "convnet training: ", rois.size(), " RoIs and ", labels.size(),
           " labels");
  for (int label : labels) {
    HT_CHECK(label >= 0 && label < num_classes, "convnet training: label ",
             label, " outside [0, ", num_classes, ")");
  }
  const int turns = options.random_turns;
  if (turns > 1) {
    HT_CHECK(quarter_labels != nullptr && quarter_labels->size() == 4,
             "convnet training with random turns needs the labels of the "
             "four quarter turns");
    for (const std::vector<int>& q : *quarter_labels) {
      HT_CHECK(q.size() == labels.size(), "convnet training: ", q.size(),
               " turned labels for ", labels.size(), " RoIs");
      for (int label : q) {
        HT_CHECK(label >= 0 && label < num_classes, "convnet training: label ",
                 label, " outside [0, ", num_classes, ")");
      }
    }
  }
  const int s = rois[0].width();
  for (const DepthImage& roi : rois) {
    HT_CHECK(roi.width() == s && roi.height() == s,
             "convnet training: RoIs must all be ", s, " x ", s);
  }
  ConvNet net(options, s, num_classes);
  const long total = long(rois.size());
  const long validation = std::min(
      total - 1, long(std::llround(options.validation_share * double(total))));
  const long train = total - validation;
  const long input_size = long(s) * s;
  const int threads = NumThreads(options.num_threads);

  std::vector<float>& params = net.params_;
  const size_t np = params.size();
  std::vector<float> m(np, 0.0f), v(np, 0.0f), best = params;
  double best_loss = INFINITY;
  std::vector<Workspace> workspaces(threads);
  std::vector<std::vector<float>> inputs(threads);
  const long steps_per_epoch = (train + options.batch - 1) / options.batch;
  const long total_steps = steps_per_epoch * options.epochs;
  const int max_chunks = (options.batch + kChunk - 1) / kChunk;
  std::vector<std::vector<float>> grads(max_chunks, std::vector<float>(np));
  std::vector<ChunkResult> results(max_chunks);
  std::vector<long> order(train);
  std::vector<int> quarters(train, 0);  // this epoch's turn of each image
  const double beta1 = 0.9, beta2 = 0.999, eps = 1e-8;
  long step = 0;

  // Loads images index[0 .. count) into *in, turned by quarter[i] quarter
  // turns when `quarter` is given.
  auto load = [&](const long* index, const int* quarter, int count,
                  std::vector<float>* in) {
    in->resize(size_t(count * input_size));
    for (int i = 0; i < count; ++i) {
      const int q = quarter ? quarter[i] : 0;
      const std::vector<float> x = net.Input(
          q == 0 ? rois[index[i]] : TurnQuarters(rois[index[i]], q), z_bg);
      std::copy(x.begin(), x.end(), in->begin() + i * input_size);
    }
  };
  // Validation loss and top-1 of the current parameters.
  auto evaluate = [&](double* loss, double* top1) {
    const long chunks = (validation + kChunk - 1) / kChunk;
    std::vector<ChunkResult> r(chunks);
    ParallelFor(0, chunks, options.num_threads, [&](long c, int t) {
      const long first = train + c * kChunk;
      const int count = int(std::min<long>(kChunk, total - first));
      std::vector<long> index(count);
      std::iota(index.begin(), index.end(), first);
      load(index.data(), nullptr, count, &inputs[t]);
      convnet_internal::Forward(net, inputs[t].data(), count, &workspaces[t]);
      Loss(workspaces[t], labels.data() + first, count, num_classes, 1.0f,
           &r[c], nullptr);
    });
    double l = 0.0;
    long correct = 0;
    for (const ChunkResult& x : r) {
      l += x.loss;
      correct += x.correct;
    }
    *loss = l / double(validation);
    *top1 = double(correct) / double(validation);
  };

  for (int epoch = 0; epoch < options.epochs; ++epoch) {
    std::iota(order.begin(), order.end(), 0L);
    Rng shuffle(options.seed, 9000 + uint64_t(epoch));
    for (long i = train - 1; i > 0; --i) {
      std::swap(order[i], order[long(shuffle.Uniform() * double(i + 1))]);
    }
    if (turns > 1) {
      // A multiple of 4 / turns quarters for each position of the order.
      Rng turn(options.seed, 9500 + uint64_t(epoch));
      for (long i = 0; i < train; ++i) {
        quarters[i] =
            std::min(turns - 1, int(turn.Uniform() * turns)) * (4 / turns);
      }
    }
    double epoch_loss = 0.0;
    long epoch_correct = 0;
    for (long b = 0; b < steps_per_epoch; ++b, ++step) {
      const long first = b * options.batch;
      const int count = int(std::min<long>(options.batch, train - first));
      const int chunks = (count + kChunk - 1) / kChunk;
      const auto wt = TransposedWeights(net);
      ParallelFor(0, chunks, options.num_threads, [&](long c, int t) {
        const int begin = int(c) * kChunk;
        const int n = std::min(kChunk, count - begin);
        const long at = first + begin;
        std::vector<int> chunk_labels(n);
        for (int i = 0; i < n; ++i) {
          const int q = quarters[at + i];
          chunk_labels[i] = q == 0 ? labels[order[at + i]]
                                   : (*quarter_labels)[q][order[at + i]];
        }
        load(&order[at], turns > 1 ? &quarters[at] : nullptr, n, &inputs[t]);
        Workspace& ws = workspaces[t];
        convnet_internal::Forward(net, inputs[t].data(), n, &ws);
        results[c] = ChunkResult();
        std::vector<float> dlogits;
        Loss(ws, chunk_labels.data(), n, num_classes, 1.0f / float(count),
             &results[c], &dlogits);
        std::fill(grads[c].begin(), grads[c].end(), 0.0f);
        Backward(net, wt, n, std::move(dlogits), &ws, &grads[c]);
      });
      for (int c = 1; c < chunks; ++c) {
        for (size_t i = 0; i < np; ++i) grads[0][i] += grads[c][i];
      }
      for (int c = 0; c < chunks; ++c) {
        epoch_loss += results[c].loss;
        epoch_correct += results[c].correct;
      }
      // Cosine schedule after a warm-up of 2 % of the steps (at least 1).
      const long warm = std::max(1L, total_steps / 50);
      const double t = double(step) / double(total_steps);
      const double lr = options.learning_rate * 0.5 *
                        (1.0 + std::cos(M_PI * t)) *
                        std::min(1.0, double(step + 1) / double(warm));
      const double c1 = 1.0 - std::pow(beta1, double(step + 1));
      const double c2 = 1.0 - std::pow(beta2, double(step + 1));
      const float decay = float(1.0 - lr * options.weight_decay);
      for (size_t i = 0; i < np; ++i) {
        const float gi = grads[0][i];
        m[i] = float(beta1 * m[i] + (1.0 - beta1) * gi);
        v[i] = float(beta2 * v[i] + (1.0 - beta2) * double(gi) * gi);
        const double mhat = m[i] / c1, vhat = v[i] / c2;
        params[i] =
            float(params[i] * decay - lr * mhat / (std::sqrt(vhat) + eps));
      }
      if (progress) progress(step + 1, total_steps);
    }
    ConvNetEpoch e;
    e.epoch = epoch + 1;
    e.train_loss = epoch_loss / double(train);
    e.train_top1 = double(epoch_correct) / double(train);
    if (validation > 0) {
      evaluate(&e.validation_loss, &e.validation_top1);
      if (e.validation_loss < best_loss) {
        best_loss = e.validation_loss;
        best = params;
      }
    }
    e.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
            .count();
    if (epochs) epochs->push_back(e);
    Log(LogLevel::kInfo,
        StrCat("convnet epoch ", e.epoch, "/", options.epochs, ": train loss ",
               e.train_loss, ", top-1 ", 100.0 * e.train_top1, " %",
               validation > 0
                   ? StrCat("; validation loss ", e.validation_loss, ", top-1 ",
                            100.0 * e.validation_top1, " %")
                   : std::string(),
               " (", e.seconds, " s)"));
  }
  if (validation > 0 && options.epochs > 0) params = best;
  return net;
}

}  // namespace handtrack
