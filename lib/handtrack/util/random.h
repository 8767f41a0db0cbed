#pragma once

#include <cstdint>
#include <random>

namespace handtrack {

// Mixes a seed and a stream index into a 64-bit seed (SplitMix64), so each
// work item gets an independent generator whatever thread runs it.
uint64_t MixSeed(uint64_t seed, uint64_t stream);

// The project's RNG: a 64-bit Mersenne Twister seeded from (seed, stream).
class Rng {
 public:
  using result_type = std::mt19937_64::result_type;
  explicit Rng(uint64_t seed, uint64_t stream = 0)
      : engine_(MixSeed(seed, stream)) {}

  static constexpr result_type min() { return std::mt19937_64::min(); }
  static constexpr result_type max() { return std::mt19937_64::max(); }
  result_type operator()() { return engine_(); }

  // Uniform in [lo, hi). Inline: the swarm draws two per coordinate.
  double Uniform(double lo = 0.0, double hi = 1.0) {
    const double u = static_cast<double>(engine_() >> 11) * 0x1.0p-53;
    return lo + (hi - lo) * u;
  }
  // Standard normal times sigma plus mean.
  double Normal(double mean = 0.0, double sigma = 1.0);
  // Uniform integer in [0, n).
  int UniformInt(int n);

 private:
  std::mt19937_64 engine_;
};

}  // namespace handtrack
