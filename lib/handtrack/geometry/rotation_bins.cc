#include "handtrack/geometry/rotation_bins.h"

#include <cmath>

#include "handtrack/geometry/rotation.h"
#include "handtrack/util/error.h"
#include "handtrack/util/random.h"

namespace handtrack {

std::vector<Eigen::Quaterniond> SuperFibonacci(int n) {
  HT_CHECK(n > 0, "SuperFibonacci needs n > 0, got ", n);
  const double phi = std::sqrt(2.0);
  const double psi = 1.533751168755204288118041;  // root of psi^4 = psi + 4
  std::vector<Eigen::Quaterniond> out;
  out.reserve(n);
  for (int i = 0; i < n; ++i) {
    const double s = i + 0.5;
    const double r = std::sqrt(s / n);
    const double big_r = std::sqrt(1.0 - s / n);
    const double alpha = 2.0 * M_PI * s / phi;
    const double beta = 2.0 * M_PI * s / psi;
    out.emplace_back(big_r * std::cos(beta), r * std::sin(alpha),
                     r * std::cos(alpha), big_r * std::sin(beta));
  }
  return out;
}

const RotationBins& RotationBins::Default() {
  static const RotationBins bins(128);
  return bins;
}

RotationBins::RotationBins(std::vector<Eigen::Quaterniond> bins)
    : bins_(std::move(bins)) {
  HT_CHECK(!bins_.empty(), "rotation bins: need at least one bin");
  for (auto& q : bins_) {
    HT_CHECK(std::abs(q.norm() - 1.0) < 1e-6,
             "rotation bins: quaternions must have unit norm");
    if (q.w() < 0) q.coeffs() = -q.coeffs();
  }
}

RotationBins::RotationBins(int count, int iterations, int samples) {
  HT_CHECK(count > 0 && iterations >= 0 && samples > 0,
           "rotation bins: need count > 0, iterations >= 0, samples > 0");
  bins_ = SuperFibonacci(count);
  std::vector<Eigen::Quaterniond> points;
  points.reserve(samples);
  Rng rng(0x726f7462696e73ULL);  // fixed: the bins are part of the format
  for (int i = 0; i < samples; ++i)
    points.push_back(UniformRandomRotation(rng));
  for (int it = 0; it < iterations; ++it) {
    std::vector<Eigen::Vector4d> sums(count, Eigen::Vector4d::Zero());
    for (const auto& p : points) {
      const int b = Nearest(p);
      const double sign = bins_[b].dot(p) < 0 ? -1.0 : 1.0;
      sums[b] += sign * p.coeffs();
    }
    for (int b = 0; b < count; ++b) {
      if (sums[b].norm() < 1e-12) continue;  // empty cell keeps its centre
      bins_[b].coeffs() = sums[b].normalized();
    }
  }
  for (auto& q : bins_) {
    if (q.w() < 0) q.coeffs() = -q.coeffs();
  }
}

int RotationBins::Nearest(const Eigen::Quaterniond& q) const {
  int best = 0;
  double best_dot = -1.0;
  for (int i = 0; i < size(); ++i) {
    const double d = std::abs(bins_[i].dot(q));
    if (d > best_dot) {
      best_dot = d;
      best = i;
    }
  }
  return best;
}

}  // namespace handtrack
