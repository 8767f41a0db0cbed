#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace handtrack {

// Per-joint Euclidean errors (metres) between two sets of keypoints
// (3 x N each, same order).
Eigen::VectorXd JointErrors(const Eigen::Matrix3Xd& estimate,
                            const Eigen::Matrix3Xd& truth);

// The paper's SYNTHETIC curves: for each threshold eps, the proportion of
// frames whose mean joint error is below eps ("average"), of frames whose
// largest joint error is below eps ("worst case"), and of all joints below
// eps. A frame without an estimate counts as wrong at every eps.
struct ErrorCurves {
  std::vector<double> eps;  // metres
  std::vector<double> average, worst_case, joints;
  // The curves' value at (the first threshold >= ) `at`.
  double AverageAt(double at) const;
  std::string ToCsv() const;  // eps_mm,average,worst_case,joints
};

// `errors[f]` holds frame f's per-joint errors, or is empty when the frame
// has no estimate. Thresholds 0, step, ..., max_eps.
ErrorCurves ComputeErrorCurves(const std::vector<Eigen::VectorXd>& errors,
                               double max_eps = 0.1, double step = 0.001);

}  // namespace handtrack
