#pragma once

#include <Eigen/Geometry>
#include <vector>

namespace handtrack {

// A fixed set of unit quaternions quantizing SO(3) (q and -q are the same
// rotation), used as the reinitializer's global-rotation classes.
//
// Construction (deterministic, no state): a super-Fibonacci spiral on S^3
// (Alexa, "Super-Fibonacci Spirals", CVPR 2022) gives a near-uniform start,
// refined by Lloyd iterations on SO(3) against a fixed, seeded sample of
// uniform rotations; each bin is the normalized, sign-aligned mean of the
// rotations nearest to it, with w >= 0. See docs/protoposes.md.
class RotationBins {
 public:
  // The paper's 128 bins (computed once, then shared).
  static const RotationBins& Default();
  // `count` bins, refined with `iterations` Lloyd steps over `samples`
  // uniform rotations drawn from a fixed seed.
  RotationBins(int count, int iterations = 20, int samples = 20000);
  explicit RotationBins(std::vector<Eigen::Quaterniond> bins);

  int size() const { return static_cast<int>(bins_.size()); }
  const Eigen::Quaterniond& operator[](int i) const { return bins_[i]; }
  const std::vector<Eigen::Quaterniond>& bins() const { return bins_; }

  // Index of the bin nearest to q (largest |<q, b>|; lowest index on ties).
  int Nearest(const Eigen::Quaterniond& q) const;

 private:
  std::vector<Eigen::Quaterniond> bins_;
};

// n points of a super-Fibonacci spiral on the unit 3-sphere, as quaternions.
std::vector<Eigen::Quaterniond> SuperFibonacci(int n);

}  // namespace handtrack
