#pragma once

#include <cmath>
#include <vector>

#include "handtrack/image/image.h"

namespace handtrack {

class Rng;

// Depth-invariant pixel-pair feature of per-pixel predictors (Shotton et
// al.): f(x) = d(x + u / d(x)) - d(x + v / d(x)), with the offsets u, v in
// metres at unit focal length, so that a feature spans the same metric
// extent whatever the hand's distance. Probes outside the image or on the
// background read z_bg.
struct DepthPairFeature {
  float ux = 0, uy = 0, vx = 0, vy = 0;  // metres

  // Uniform offsets within +-radius metres.
  static DepthPairFeature Random(float radius, Rng& rng);
};

// Per-pixel training or test data: depth images, each with its focal length
// in pixels (for a RoI tile, the focal length scaled to the tile), and
// sample pixels on them.
class PixelData {
 public:
  struct Pixel {
    int image = 0;
    int x = 0, y = 0;
  };
  PixelData(const std::vector<DepthImage>* images, std::vector<float> focal,
            float z_bg)
      : images_(images), focal_(std::move(focal)), z_bg_(z_bg) {}

  void Add(const Pixel& p) { pixels_.push_back(p); }
  long size() const { return long(pixels_.size()); }
  const Pixel& pixel(long i) const { return pixels_[i]; }

  float Response(const DepthPairFeature& f, long i) const {
    const Pixel& p = pixels_[i];
    const DepthImage& d = (*images_)[p.image];
    const float z = d(p.x, p.y);
    const float scale = focal_[p.image] / z;
    return Probe(d, p.x + f.ux * scale, p.y + f.uy * scale) -
           Probe(d, p.x + f.vx * scale, p.y + f.vy * scale);
  }

 private:
  float Probe(const DepthImage& d, float x, float y) const {
    // Compared as floats first: a probe far outside (a near-zero depth
    // scales offsets without bound) or NaN must not be converted to int.
    const float xr = std::floor(x + 0.5f), yr = std::floor(y + 0.5f);
    if (!(xr >= 0 && yr >= 0 && xr < float(d.width()) &&
          yr < float(d.height()))) {
      return z_bg_;
    }
    return d(int(xr), int(yr));
  }
  const std::vector<DepthImage>* images_;
  std::vector<float> focal_;
  float z_bg_;
  std::vector<Pixel> pixels_;
};

}  // namespace handtrack
