#include "handtrack/util/random.h"

#include <cmath>
#include <cstring>

#include "handtrack/util/error.h"

namespace handtrack {

uint64_t MixSeed(uint64_t seed, uint64_t stream) {
  uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

namespace {

// std::mt19937_64's parameters (w = 64, n = 312, m = 156, r = 31).
constexpr int kTwist = 156;  // m
constexpr uint64_t kMatrix = 0xB5026F5AA96619E9ULL;
constexpr uint64_t kUpper = ~uint64_t(0) << 31, kLower = ~kUpper;

typedef uint64_t U64x2 __attribute__((vector_size(16)));

inline U64x2 Load(const uint64_t* p) {
  U64x2 v;
  std::memcpy(&v, p, sizeof(v));
  return v;
}

inline void Store(uint64_t* p, U64x2 v) { std::memcpy(p, &v, sizeof(v)); }

// One twisted word from x_k, x_{k+1} and x_{k+m} (indices mod n), in any
// number of lanes.
template <typename T>
inline T Twist(T x, T next, T far) {
  const T y = (x & kUpper) | (next & kLower);
  return far ^ (y >> 1) ^ (-(y & 1) & kMatrix);
}

template <typename T>
inline T Temper(T z) {
  z ^= (z >> 29) & 0x5555555555555555ULL;
  z ^= (z << 17) & 0x71D67FFFEDA60000ULL;
  z ^= (z << 37) & 0xFFF7EEE000000000ULL;
  return z ^ (z >> 43);
}

}  // namespace

MersenneTwister64::MersenneTwister64(uint64_t seed) {
  state_[0] = seed;
  for (int i = 1; i < kStateSize; ++i) {
    const uint64_t prev = state_[i - 1];
    state_[i] = 6364136223846793005ULL * (prev ^ (prev >> 62)) + uint64_t(i);
  }
}

void MersenneTwister64::Refill() {
  constexpr int n = kStateSize, m = kTwist;
  uint64_t* x = state_;
  // x_k for k < n - m reads x_{k+1} and x_{k+m} before they are twisted;
  // two lanes read both before either is written.
  for (int k = 0; k < n - m; k += 2) {
    Store(x + k, Twist(Load(x + k), Load(x + k + 1), Load(x + k + m)));
  }
  // The rest reads x_{k+m-n}, twisted above.
  int k = n - m;
  for (; k + 2 <= n - 1; k += 2) {
    Store(x + k, Twist(Load(x + k), Load(x + k + 1), Load(x + k + m - n)));
  }
  for (; k < n - 1; ++k) x[k] = Twist(x[k], x[k + 1], x[k + m - n]);
  x[n - 1] = Twist(x[n - 1], x[0], x[m - 1]);
  for (int i = 0; i < n; i += 2) Store(out_ + i, Temper(Load(x + i)));
  next_ = 0;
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
