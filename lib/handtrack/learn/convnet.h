#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "handtrack/image/image.h"
#include "handtrack/util/logging.h"

namespace H5 {
class Group;
}

namespace handtrack {

// A small convolutional network that classifies a whole S x S depth RoI
// (not in the paper: issue 18's "learner beyond the paper", a layer-1 kind
// next to the paper's ferns, forest and jungle; docs/reinitializer.md).
//
// Input: the RoI's depth minus its median valid depth, clamped to
// +-depth_range metres and divided by it (background maps to +1). Then one
// block per entry of `channels`: a 3 x 3 convolution (zero padding), ReLU
// and 2 x 2 max pooling; then a fully connected hidden layer with ReLU and a
// linear layer to the class scores, whose softmax is the prediction.
// Trained by ConvNet::Train (convnet_train.cc, library handtrack_learn_train)
// with minibatch Adam, decoupled weight decay and a cosine learning-rate
// schedule. Everything runs in float32 on the CPU; matrix products use
// AVX2/FMA where the CPU has them (chosen at run time), so models trained
// on machines with and without AVX2 differ in the last bits.
struct ConvNetOptions {
  std::string channels = "16,32,64,128";  // per block, comma-separated
  int hidden = 256;                       // fully connected layer's width
  double depth_range = 0.25;              // metres, the input's +-1
  int epochs = 10;
  int batch = 64;  // images per step (split into fixed chunks of 8)
  double learning_rate = 1e-3;  // Adam's peak step, cosine decay to 0
  double weight_decay = 1e-4;   // decoupled (AdamW), times learning_rate
  // Share of the training RoIs held back (the last ones) to pick the epoch
  // with the lowest validation loss; 0 = keep the last epoch.
  double validation_share = 0.02;
  // Augmentation: 1 = off; 2 or 4 = each epoch turns every training image
  // by a random multiple of 180 or 90 degrees, drawn anew (no copies are
  // stored; the labels of the turned images are given to Train).
  int random_turns = 1;
  uint64_t seed = 1;    // initialization and the order of the images
  int num_threads = 0;  // 0 = all cores; the result does not depend on it

  std::string Validate() const;
  // The parsed channel list; throws Error on a malformed list.
  std::vector<int> ChannelList() const;

  // Every field by name, for the options serializer (io/options_json.h).
  template <typename Self, typename Visitor>
  static void Fields(Self& self, Visitor& v) {
    v("channels", self.channels);
    v("hidden", self.hidden);
    v("depth_range", self.depth_range);
    v("epochs", self.epochs);
    v("batch", self.batch);
    v("learning_rate", self.learning_rate);
    v("weight_decay", self.weight_decay);
    v("validation_share", self.validation_share);
    v("random_turns", self.random_turns);
    v("seed", self.seed);
    v("num_threads", self.num_threads);
  }
};

// Per epoch of training, for progress reports and docs.
struct ConvNetEpoch {
  int epoch = 0;
  double train_loss = 0.0;  // mean cross-entropy over the epoch's steps
  double train_top1 = 0.0;
  double validation_loss = 0.0;  // 0 without a validation share
  double validation_top1 = 0.0;
  double seconds = 0.0;  // since training started
};

class ConvNet {
 public:
  ConvNet() = default;
  // A network of the options' shape for S x S RoIs with random (He)
  // initial weights from options.seed. Throws on invalid options, or if S
  // is not divisible by 2^(number of blocks).
  ConvNet(const ConvNetOptions& options, int roi_size, int num_classes);

  // Trains on RoIs with labels in [0, num_classes). Deterministic for
  // options.seed whatever the thread count. `epochs` (optional) receives
  // one entry per epoch; `log` gets one line per epoch. With
  // options.random_turns > 1, `quarter_labels` must hold four label lists:
  // [q][i] is the label of RoI i turned by q quarter turns (TurnQuarters,
  // image/depth_image.h); the validation RoIs are never turned.
  static ConvNet Train(
      const std::vector<DepthImage>& rois, const std::vector<int>& labels,
      int num_classes, float z_bg, const ConvNetOptions& options,
      const ProgressFn& progress = nullptr,
      std::vector<ConvNetEpoch>* epochs = nullptr,
      const std::vector<std::vector<int>>* quarter_labels = nullptr);

  // The network's input for one RoI (S x S values, row-major).
  std::vector<float> Input(const DepthImage& roi, float z_bg) const;
  // Class scores (logits) and their softmax for one RoI, on this thread.
  std::vector<float> Scores(const DepthImage& roi, float z_bg) const;
  std::vector<float> Probabilities(const DepthImage& roi, float z_bg) const;

  // HDF5 group, format "handtrack.convnet" version 1 (docs/formats.md);
  // LoadFrom throws Error on a wrong format, newer version or inconsistent
  // sizes.
  void SaveTo(H5::Group& group) const;
  static ConvNet LoadFrom(const H5::Group& group);
  // The same as a file of its own (atomic write); Load throws naming the
  // file.
  void Save(const std::filesystem::path& path) const;
  static ConvNet Load(const std::filesystem::path& path);

  int num_classes() const { return num_classes_; }
  int roi_size() const { return roi_size_; }
  const ConvNetOptions& options() const { return options_; }
  long NumParameters() const { return long(params_.size()); }
  size_t MemoryBytes() const { return params_.size() * sizeof(float); }
  // Blocks plus the two fully connected layers.
  int NumLayers() const { return int(channels_.size()) + 2; }

  // Internal layout, shared with the trainer (convnet_train.cc).
  struct Layer {
    long weights = 0;  // offset into the parameters
    long bias = 0;
    int in = 0, out = 0;  // channels (blocks) or features (dense layers)
    int size = 0;         // blocks: input width = height
  };
  const std::vector<Layer>& layers() const { return layers_; }
  std::vector<float>& params() { return params_; }
  const std::vector<float>& params() const { return params_; }

 private:
  void Build();

  ConvNetOptions options_;
  int roi_size_ = 0;
  int num_classes_ = 0;
  std::vector<int> channels_;
  // Blocks: weights [out][in * 9]; dense layers: weights [in][out].
  std::vector<Layer> layers_;
  std::vector<float> params_;
};

namespace convnet_internal {

// C (M x N) = A (M x K) * B (K x N) (+ C if accumulate), row-major with
// leading dimensions; single-threaded, AVX2/FMA when the CPU has it.
void Gemm(int m, int n, int k, const float* a, int lda, const float* b, int ldb,
          float* c, int ldc, bool accumulate);
// out (cols x rows) = in (rows x cols) transposed.
void Transpose(int rows, int cols, const float* in, float* out);

// Forward pass of a chunk of `count` images, keeping what the backward pass
// needs. Activations of blocks are [channel][image][y][x]; dense layers'
// [image][feature].
struct Workspace {
  std::vector<std::vector<float>> col;     // per block: im2col of its input
  std::vector<std::vector<float>> act;     // per block: after ReLU (pre-pool)
  std::vector<std::vector<int>> argmax;    // per block: pool winners
  std::vector<std::vector<float>> pooled;  // per block output
  std::vector<float> flat;                 // [image][features] into dense 1
  std::vector<float> hidden;               // after ReLU
  std::vector<float> logits;               // [image][class]
  std::vector<float> scratch, scratch2;
};
void Forward(const ConvNet& net, const float* inputs, int count, Workspace* ws);
// Summed softmax cross-entropy of `count` inputs against labels; adds its
// gradient to *grad (the parameters' layout). Defined with the trainer
// (convnet_train.cc).
double LossAndGradient(const ConvNet& net, const float* inputs,
                       const int* labels, int count, std::vector<float>* grad);

}  // namespace convnet_internal

}  // namespace handtrack
