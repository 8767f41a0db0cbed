#pragma once

#include <cstdint>

namespace handtrack {

// Mixes a seed and a stream index into a 64-bit seed (SplitMix64), so each
// work item gets an independent generator whatever thread runs it.
uint64_t MixSeed(uint64_t seed, uint64_t stream);

// The 64-bit Mersenne Twister: the numbers of std::mt19937_64 for the same
// seed (a test compares them), with the state refilled and tempered 312
// numbers at a time in two-lane vector code; the standard library refills
// and tempers one number at a time, and the particle swarm draws about
// half a million numbers a frame.
class MersenneTwister64 {
 public:
  using result_type = uint64_t;
  static constexpr int kStateSize = 312;
  explicit MersenneTwister64(uint64_t seed);

  static constexpr result_type min() { return 0; }
  static constexpr result_type max() { return ~result_type(0); }
  result_type operator()() {
    if (next_ == kStateSize) Refill();
    return out_[next_++];
  }

 private:
  // The next kStateSize numbers: twists the state and tempers it into out_.
  void Refill();

  uint64_t state_[kStateSize];
  uint64_t out_[kStateSize];  // tempered state_
  int next_ = kStateSize;
};

// The project's RNG: a 64-bit Mersenne Twister seeded from (seed, stream).
class Rng {
 public:
  using result_type = MersenneTwister64::result_type;
  explicit Rng(uint64_t seed, uint64_t stream = 0)
      : engine_(MixSeed(seed, stream)) {}

  static constexpr result_type min() { return MersenneTwister64::min(); }
  static constexpr result_type max() { return MersenneTwister64::max(); }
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
  MersenneTwister64 engine_;
};

}  // namespace handtrack
