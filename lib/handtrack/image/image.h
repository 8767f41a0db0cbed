#pragma once

#include <cstdint>
#include <vector>

#include "handtrack/util/error.h"

namespace handtrack {

// A dense row-major image. Pixel (x, y) is column x, row y.
template <typename T>
class Image {
 public:
  Image() = default;
  Image(int width, int height, T fill = T())
      : width_(width),
        height_(height),
        data_(static_cast<size_t>(CheckedSize(width, height)), fill) {}

  int width() const { return width_; }
  int height() const { return height_; }
  bool empty() const { return data_.empty(); }
  size_t size() const { return data_.size(); }

  T& operator()(int x, int y) { return data_[size_t(y) * width_ + x]; }
  const T& operator()(int x, int y) const {
    return data_[size_t(y) * width_ + x];
  }
  T* data() { return data_.data(); }
  const T* data() const { return data_.data(); }
  std::vector<T>& pixels() { return data_; }
  const std::vector<T>& pixels() const { return data_; }
  void Fill(T value) { std::fill(data_.begin(), data_.end(), value); }
  bool operator==(const Image&) const = default;

 private:
  static long CheckedSize(int width, int height) {
    HT_CHECK(width >= 0 && height >= 0, "image size must be >= 0, got ", width,
             "x", height);
    return long(width) * height;
  }
  int width_ = 0;
  int height_ = 0;
  std::vector<T> data_;
};

// Depth in metres; background / invalid pixels hold z_bg.
using DepthImage = Image<float>;
// Part labels (see hand/parts.h); 0 is background.
using LabelImage = Image<uint8_t>;

}  // namespace handtrack
