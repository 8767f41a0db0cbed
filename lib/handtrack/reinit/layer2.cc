#include "handtrack/reinit/layer2.h"

#include <algorithm>
#include <cmath>

namespace handtrack {

size_t BinPredictors::MemoryBytes() const {
  return JungleBytes(rotation, 10) + JungleBytes(offset, 5) +
         JungleBytes(proto,
                     proto.empty() || proto[0].levels.empty()
                         ? 0
                         : int(proto[0].levels[0][0].stats.counts.size()));
}

template <int D>
std::vector<Mode<D>> MeanShiftModes(
    const std::vector<Eigen::Matrix<double, D, 1>>& votes, double bandwidth,
    int max_modes) {
  using Vec = Eigen::Matrix<double, D, 1>;
  std::vector<Mode<D>> modes;
  if (votes.empty()) return modes;
  const double inv = 1.0 / (2.0 * bandwidth * bandwidth);
  // Seeds: up to 16 votes spread over the list (votes come in pixel order,
  // which is random), so that a query stays cheap.
  const size_t stride = std::max<size_t>(1, votes.size() / 16);
  for (size_t s = 0; s < votes.size(); s += stride) {
    Vec x = votes[s];
    for (int it = 0; it < 15; ++it) {
      Vec sum = Vec::Zero();
      double w = 0.0;
      for (const Vec& v : votes) {
        const double k = std::exp(-(v - x).squaredNorm() * inv);
        sum += k * v;
        w += k;
      }
      const Vec next = sum / w;
      const double step = (next - x).norm();
      x = next;
      if (step < 1e-4 * bandwidth) break;
    }
    bool merged = false;
    for (auto& m : modes) {
      if ((m.value - x).norm() < 0.5 * bandwidth) {
        m.weight += 1.0;
        merged = true;
        break;
      }
    }
    if (!merged) modes.push_back({x, 1.0});
  }
  std::stable_sort(
      modes.begin(), modes.end(),
      [](const Mode<D>& a, const Mode<D>& b) { return a.weight > b.weight; });
  if (int(modes.size()) > max_modes) modes.resize(max_modes);
  double total = 0.0;
  for (const auto& m : modes) total += m.weight;
  for (auto& m : modes) m.weight /= total;
  return modes;
}

template std::vector<Mode<3>> MeanShiftModes<3>(
    const std::vector<Eigen::Vector3d>&, double, int);
template std::vector<Mode<4>> MeanShiftModes<4>(
    const std::vector<Eigen::Vector4d>&, double, int);

Eigen::Quaterniond BinEstimate::BestRotation() const {
  if (rotations.empty()) return Eigen::Quaterniond::Identity();
  const Eigen::Vector4d v = rotations[0].value.normalized();
  return Eigen::Quaterniond(v[0], v[1], v[2], v[3]);
}

Eigen::Vector3d BinEstimate::BestTranslation() const {
  return translations.empty() ? Eigen::Vector3d::Zero() : translations[0].value;
}

int BinEstimate::BestProtoPose() const {
  return int(std::max_element(proto_pose.begin(), proto_pose.end()) -
             proto_pose.begin());
}

}  // namespace handtrack
