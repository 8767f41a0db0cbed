#include "handtrack/image/sensor_noise.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "handtrack/util/error.h"
#include "handtrack/util/random.h"

namespace handtrack {
namespace {

// SplitMix64 as a small counter-based generator.
class PixelRandom {
 public:
  explicit PixelRandom(uint64_t key) : state_(key) {}
  double Uniform() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return double((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
  }
  double Normal() {
    const double u1 = 1.0 - Uniform(), u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }

 private:
  uint64_t state_;
};

}  // namespace

std::string SensorNoise::Validate() const {
  if (!(sigma_0 >= 0 && sigma_1 >= 0 && sigma_2 >= 0)) {
    return "noise sigmas must be >= 0";
  }
  if (!(quantization >= 0)) return "noise quantization must be >= 0";
  if (!(edge_threshold > 0)) return "noise edge_threshold must be positive";
  for (double p : {flying_pixel_probability, dropout_probability}) {
    if (!(p >= 0 && p <= 1)) return "noise probabilities must be in [0, 1]";
  }
  if (!(grazing_start_deg > 0 && grazing_start_deg <= 90)) {
    return "noise grazing_start_deg must be in (0, 90]";
  }
  return "";
}

void ApplySensorNoise(const SensorNoise& noise, const CameraIntrinsics& camera,
                      float z_bg, uint64_t seed, uint64_t stream,
                      DepthImage* depth_io) {
  if (!noise.enabled) return;
  const std::string problem = noise.Validate();
  HT_CHECK(problem.empty(), "sensor noise: ", problem);
  HT_CHECK(
      depth_io->width() == camera.width && depth_io->height() == camera.height,
      "sensor noise: image is ", depth_io->width(), "x", depth_io->height(),
      " but the camera is ", camera.width, "x", camera.height);
  const DepthImage clean = *depth_io;
  DepthImage& out = *depth_io;
  const int w = clean.width(), h = clean.height();
  const uint64_t image_key = MixSeed(seed, stream);
  const double cos_start = std::cos(noise.grazing_start_deg * M_PI / 180.0);
  auto valid = [&](int x, int y) { return clean(x, y) < z_bg; };
  auto point = [&](int x, int y) {
    return camera.BackProject(x, y, clean(x, y));
  };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (!valid(x, y)) continue;
      // A counter-based stream per pixel: the draws of a pixel depend only
      // on (seed, stream, pixel), never on the other pixels.
      PixelRandom rng(MixSeed(image_key, uint64_t(y) * w + x));
      const double u_fly = rng.Uniform(), u_mix = rng.Uniform();
      const double u_graze = rng.Uniform(), u_drop = rng.Uniform();
      const double gauss = rng.Normal();
      const double z = clean(x, y);
      // Edges: the largest jump to a 4-neighbour.
      double jump = 0.0, other = z;
      bool next_to_background = false;
      const int dx[4] = {1, -1, 0, 0}, dy[4] = {0, 0, 1, -1};
      for (int k = 0; k < 4; ++k) {
        const int nx = x + dx[k], ny = y + dy[k];
        if (nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
        if (!valid(nx, ny)) {
          next_to_background = true;
          continue;
        }
        const double d = std::abs(clean(nx, ny) - z);
        if (d > jump) {
          jump = d;
          other = clean(nx, ny);
        }
      }
      double value = z;
      const bool edge = jump > noise.edge_threshold || next_to_background;
      if (edge && u_fly < noise.flying_pixel_probability) {
        if (next_to_background) {
          out(x, y) = z_bg;
          continue;
        }
        value = z + u_mix * (other - z);
      }
      // Grazing angle from the local surface normal (central differences;
      // undefined across an edge).
      if (!edge && x > 0 && y > 0 && x + 1 < w && y + 1 < h &&
          valid(x - 1, y) && valid(x + 1, y) && valid(x, y - 1) &&
          valid(x, y + 1)) {
        const Eigen::Vector3d tx = point(x + 1, y) - point(x - 1, y);
        const Eigen::Vector3d ty = point(x, y + 1) - point(x, y - 1);
        const Eigen::Vector3d n = tx.cross(ty);
        if (n.norm() > 0) {
          const Eigen::Vector3d ray = point(x, y).normalized();
          const double c = std::abs(n.normalized().dot(ray));
          if (c < cos_start && u_graze < (cos_start - c) / cos_start) {
            out(x, y) = z_bg;
            continue;
          }
        }
      }
      if (u_drop < noise.dropout_probability) {
        out(x, y) = z_bg;
        continue;
      }
      const double sigma =
          noise.sigma_0 + noise.sigma_1 * value + noise.sigma_2 * value * value;
      value += sigma * gauss;
      if (noise.quantization > 0) {
        value = std::round(value / noise.quantization) * noise.quantization;
      }
      out(x, y) = (value < camera.min_depth || value > camera.max_depth)
                      ? z_bg
                      : static_cast<float>(value);
    }
  }
}

}  // namespace handtrack
