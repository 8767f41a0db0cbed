#include "handtrack/eval/metrics.h"

#include <cmath>
#include <sstream>

#include "handtrack/util/error.h"

namespace handtrack {

Eigen::VectorXd JointErrors(const Eigen::Matrix3Xd& estimate,
                            const Eigen::Matrix3Xd& truth) {
  HT_CHECK(estimate.cols() == truth.cols(), "joint errors: ", estimate.cols(),
           " estimated joints against ", truth.cols());
  return (estimate - truth).colwise().norm().transpose();
}

double ErrorCurves::AverageAt(double at) const {
  for (size_t i = 0; i < eps.size(); ++i) {
    if (eps[i] >= at - 1e-12) return average[i];
  }
  return average.empty() ? 0.0 : average.back();
}

std::string ErrorCurves::ToCsv() const {
  std::ostringstream out;
  out << "eps_mm,average,worst_case,joints\n";
  for (size_t i = 0; i < eps.size(); ++i) {
    out << eps[i] * 1e3 << "," << average[i] << "," << worst_case[i] << ","
        << joints[i] << "\n";
  }
  return out.str();
}

ErrorCurves ComputeErrorCurves(const std::vector<Eigen::VectorXd>& errors,
                               double max_eps, double step) {
  HT_CHECK(step > 0 && max_eps >= 0, "error curves: bad thresholds");
  ErrorCurves c;
  const int n = int(std::floor(max_eps / step + 1e-9)) + 1;
  long total_joints = 0;
  for (const auto& e : errors) total_joints += e.size();
  // Joints of frames without an estimate count as wrong: use the largest
  // joint count of any frame for them.
  long joints_per_frame = 0;
  for (const auto& e : errors)
    joints_per_frame = std::max<long>(joints_per_frame, e.size());
  for (const auto& e : errors) {
    if (e.size() == 0) total_joints += joints_per_frame;
  }
  for (int i = 0; i < n; ++i) {
    const double eps = i * step;
    long avg = 0, worst = 0, joints = 0;
    for (const auto& e : errors) {
      if (e.size() == 0) continue;
      avg += e.mean() < eps;
      worst += e.maxCoeff() < eps;
      joints += (e.array() < eps).count();
    }
    const double frames = errors.empty() ? 1.0 : double(errors.size());
    c.eps.push_back(eps);
    c.average.push_back(avg / frames);
    c.worst_case.push_back(worst / frames);
    c.joints.push_back(total_joints > 0 ? double(joints) / total_joints : 0.0);
  }
  return c;
}

}  // namespace handtrack
