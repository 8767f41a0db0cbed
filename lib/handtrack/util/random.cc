#include "handtrack/util/random.h"

#include <cmath>

#include "handtrack/util/error.h"

namespace handtrack {

uint64_t MixSeed(uint64_t seed, uint64_t stream) {
  uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// Distributions are written out rather than taken from <random> because the
// standard library's distributions are not specified bit-for-bit.
double Rng::Normal(double mean, double sigma) {
  // Box-Muller; u1 in (0, 1].
  const double u1 = 1.0 - Uniform();
  const double u2 = Uniform();
  return mean +
         sigma * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

int Rng::UniformInt(int n) {
  HT_CHECK(n > 0, "UniformInt needs n > 0, got ", n);
  return static_cast<int>(Uniform() * n) % n;
}

}  // namespace handtrack
