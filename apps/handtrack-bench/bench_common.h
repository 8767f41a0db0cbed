#pragma once
// Helpers shared by handtrack-bench's benchmark evaluations.

#include <Eigen/Core>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "handtrack/geometry/camera.h"
#include "handtrack/util/error.h"

namespace handtrack {
namespace bench {

namespace fs = std::filesystem;
using nlohmann::json;

inline json ReadJson(const fs::path& path) {
  std::ifstream in(path);
  if (!in) HT_THROW(path.string(), ": cannot open");
  try {
    return json::parse(in);
  } catch (const std::exception& e) {
    HT_THROW(path.string(), ": invalid JSON: ", e.what());
  }
}

inline Eigen::VectorXd Vector(const json& j, const std::string& what) {
  if (!j.is_array()) HT_THROW(what, " is not an array");
  Eigen::VectorXd v(j.size());
  for (size_t i = 0; i < j.size(); ++i) v[i] = j[i].get<double>();
  return v;
}

inline CameraIntrinsics CameraFromJson(const json& j, const fs::path& source) {
  CameraIntrinsics c;
  try {
    c.name = j.at("name").get<std::string>();
    c.width = j.at("width").get<int>();
    c.height = j.at("height").get<int>();
    c.fx = j.at("fx").get<double>();
    c.fy = j.at("fy").get<double>();
    c.cx = j.at("cx").get<double>();
    c.cy = j.at("cy").get<double>();
    c.min_depth = j.at("min_depth").get<double>();
    c.max_depth = j.at("max_depth").get<double>();
  } catch (const std::exception& e) {
    HT_THROW(source.string(), ": camera: ", e.what());
  }
  const std::string bad = c.Validate();
  if (!bad.empty()) HT_THROW(source.string(), ": camera: ", bad);
  return c;
}

}  // namespace bench
}  // namespace handtrack
