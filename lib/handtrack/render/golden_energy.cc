#include <cmath>

#include "handtrack/render/depth_renderer.h"
#include "handtrack/util/error.h"

namespace handtrack {

double GoldenEnergy(const DepthImage& observed, const DepthImage& rendered,
                    float truncation) {
  HT_CHECK(observed.width() == rendered.width() &&
               observed.height() == rendered.height(),
           "golden energy: observed image is ", observed.width(), "x",
           observed.height(), " but rendered is ", rendered.width(), "x",
           rendered.height());
  double energy = 0.0;
  const float* z = observed.data();
  const float* r = rendered.data();
  for (size_t i = 0; i < observed.size(); ++i) {
    energy += std::min(std::abs(z[i] - r[i]), truncation);
  }
  return energy;
}

}  // namespace handtrack
