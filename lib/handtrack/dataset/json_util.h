#pragma once

// JSON pieces shared by the benchmark builders' manifests and ground-truth
// files (internal to the dataset module).

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "handtrack/geometry/camera.h"
#include "handtrack/hand/pose_layout.h"
#include "handtrack/util/version.h"

namespace handtrack {

inline nlohmann::json CameraJson(const CameraIntrinsics& c) {
  return {{"name", c.name},
          {"width", c.width},
          {"height", c.height},
          {"fx", c.fx},
          {"fy", c.fy},
          {"cx", c.cx},
          {"cy", c.cy},
          {"min_depth", c.min_depth},
          {"max_depth", c.max_depth}};
}

// 3 x N points as [[x, y, z], ...].
inline nlohmann::json PointsJson(const Eigen::Matrix3Xd& points) {
  nlohmann::json out = nlohmann::json::array();
  for (int k = 0; k < points.cols(); ++k) {
    out.push_back({points(0, k), points(1, k), points(2, k)});
  }
  return out;
}

inline nlohmann::json VectorJson(const Eigen::VectorXd& v) {
  return nlohmann::json(std::vector<double>(v.data(), v.data() + v.size()));
}

// The fields every benchmark manifest starts with.
inline nlohmann::json BenchmarkManifest(const std::string& kind,
                                        const CameraIntrinsics& camera,
                                        bool noise) {
  return {{"format", "handtrack.benchmark"},
          {"kind", kind},
          {"version", 1},
          {"handtrack_version", Version()},
          {"camera", CameraJson(camera)},
          {"noise", noise},
          {"pose_names", PoseLayout::Hand().Names()}};
}

}  // namespace handtrack
