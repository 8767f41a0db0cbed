#include "handtrack/reinit/predictors.h"

#include "handtrack/util/random.h"

namespace handtrack {

std::string PixelSampling::Validate() const {
  if (train_pixels < 1 || test_pixels < 1) {
    return "pixels per image must be >= 1";
  }
  if (!(feature_radius > 0)) return "feature_radius must be positive";
  return "";
}

std::vector<PixelData::Pixel> SampleForegroundPixels(const DepthImage& roi,
                                                     int image, int count,
                                                     float z_bg, Rng& rng) {
  std::vector<PixelData::Pixel> foreground;
  for (int y = 0; y < roi.height(); ++y) {
    for (int x = 0; x < roi.width(); ++x) {
      if (roi(x, y) < z_bg) foreground.push_back({image, x, y});
    }
  }
  std::vector<PixelData::Pixel> out;
  if (foreground.empty()) return out;
  out.reserve(count);
  for (int k = 0; k < count; ++k) {
    out.push_back(foreground[rng.UniformInt(int(foreground.size()))]);
  }
  return out;
}

}  // namespace handtrack
