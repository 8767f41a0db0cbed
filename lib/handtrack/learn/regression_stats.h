#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>

namespace handtrack {

// Mean / variance statistics of D-dimensional regression targets; impurity
// is the total variance (trace of the covariance), so splits minimize the
// variance of the targets at the leaves (e.g. the paper's 3D offsets from a
// pixel to the wrist).
template <int D>
struct VectorStats {
  using Vector = Eigen::Matrix<double, D, 1>;
  Vector sum = Vector::Zero();
  double sum_sq = 0.0;
  double total = 0.0;

  void Add(const Vector& v, double weight = 1.0) {
    sum += weight * v;
    sum_sq += weight * v.squaredNorm();
    total += weight;
  }
  double Count() const { return total; }
  void Merge(const VectorStats& other, double sign = 1.0) {
    sum += sign * other.sum;
    sum_sq += sign * other.sum_sq;
    total += sign * other.total;
  }
  Vector Mean() const {
    return total > 0 ? Vector(sum / total) : Vector::Zero();
  }
  double Impurity() const {
    if (total <= 0) return 0.0;
    return std::max(0.0, sum_sq / total - Mean().squaredNorm());
  }
};

// Statistics of unit quaternions, for the rotation-refinement regressor:
// q and -q are the same rotation, so each is first aligned with a fixed
// reference (given, e.g. a rotation bin's centre, or else the first one
// added) before the 4D mean and variance are taken. The mean, renormalized,
// is the leaf's rotation estimate. Merge() assumes both share a reference.
struct QuaternionStats {
  VectorStats<4> stats;
  Eigen::Vector4d reference = Eigen::Vector4d::Zero();

  QuaternionStats() = default;
  explicit QuaternionStats(const Eigen::Quaterniond& ref)
      : reference(ref.w(), ref.x(), ref.y(), ref.z()) {}

  void Add(const Eigen::Quaterniond& q, double weight = 1.0) {
    Eigen::Vector4d v(q.w(), q.x(), q.y(), q.z());
    if (reference.isZero()) reference = v;
    if (v.dot(reference) < 0) v = -v;
    stats.Add(v, weight);
  }
  double Count() const { return stats.Count(); }
  double Impurity() const { return stats.Impurity(); }
  void Merge(const QuaternionStats& other, double sign = 1.0) {
    if (reference.isZero()) reference = other.reference;
    stats.Merge(other.stats, sign);
  }
  Eigen::Quaterniond Mean() const {
    const Eigen::Vector4d m = stats.Mean();
    if (m.norm() < 1e-12) return Eigen::Quaterniond::Identity();
    const Eigen::Vector4d n = m.normalized();
    return Eigen::Quaterniond(n[0], n[1], n[2], n[3]);
  }
};

}  // namespace handtrack
