#include "handtrack/learn/depth_feature.h"

#include "handtrack/util/random.h"

namespace handtrack {

DepthPairFeature DepthPairFeature::Random(float radius, Rng& rng) {
  DepthPairFeature f;
  f.ux = float(rng.Uniform(-radius, radius));
  f.uy = float(rng.Uniform(-radius, radius));
  f.vx = float(rng.Uniform(-radius, radius));
  f.vy = float(rng.Uniform(-radius, radius));
  return f;
}

}  // namespace handtrack
