#pragma once

#include <cstdint>
#include <string>

#include "handtrack/geometry/camera.h"
#include "handtrack/image/image.h"

namespace handtrack {

// A depth-sensor noise model for synthetic frames (see docs/sensor_noise.md).
// Parameters live in the camera's YAML (`noise:`); all lengths in metres.
struct SensorNoise {
  bool enabled = true;
  // Gaussian depth noise with sigma(z) = sigma_0 + sigma_1 z + sigma_2 z^2
  // (time-of-flight: mostly linear; structured light: mostly quadratic).
  double sigma_0 = 0.0005;
  double sigma_1 = 0.0015;
  double sigma_2 = 0.0;
  double quantization = 0.001;  // depth step (1 mm); 0 = none
  // Depth discontinuities larger than this are edges.
  double edge_threshold = 0.03;
  // Probability that a pixel on an edge becomes a "flying" pixel with a
  // depth between the two sides (uniformly); next to background it is
  // dropped instead (no return).
  double flying_pixel_probability = 0.5;
  // Surfaces seen at more than grazing_start_deg from face-on start losing
  // pixels, linearly up to all at 90 degrees.
  double grazing_start_deg = 70.0;
  // Probability that any valid pixel is dropped.
  double dropout_probability = 0.002;

  static SensorNoise None() {
    SensorNoise n;
    n.enabled = false;
    return n;
  }
  std::string Validate() const;
};

// Applies `noise` to a clean depth image in place (background = z_bg stays
// z_bg; dropped pixels become z_bg; results beyond camera.max_depth or
// nearer than camera.min_depth become z_bg). Deterministic in (seed,
// stream). The image must be camera-sized or a view with its own
// intrinsics `camera`.
void ApplySensorNoise(const SensorNoise& noise, const CameraIntrinsics& camera,
                      float z_bg, uint64_t seed, uint64_t stream,
                      DepthImage* depth);

}  // namespace handtrack
