#pragma once

// JSON pieces of the benchmark builders' manifests and ground-truth files,
// shared by the dataset module and the public-dataset readers
// (io/datasets).

#include <Eigen/Core>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

#include "handtrack/geometry/camera.h"
#include "handtrack/hand/pose_layout.h"
#include "handtrack/io/depth_io.h"
#include "handtrack/util/error.h"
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

// [[x, y, z], ...] back as 3 x N points; throws naming the problem.
inline Eigen::Matrix3Xd PointsFromJson(const nlohmann::json& j,
                                       const std::string& what) {
  if (!j.is_array()) HT_THROW(what, " is not an array");
  Eigen::Matrix3Xd out(3, j.size());
  for (size_t k = 0; k < j.size(); ++k) {
    const nlohmann::json& point = j[k];
    if (!point.is_array() || point.size() != 3)
      HT_THROW(what, "[", k, "] is not [x, y, z]");
    for (int a = 0; a < 3; ++a) {
      if (!point[a].is_number())
        HT_THROW(what, "[", k, "][", a, "] is not a number");
      out(a, k) = point[a].get<double>();
    }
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

// A JSON file; throws naming the file when it cannot be read or parsed.
inline nlohmann::json ReadJson(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) HT_THROW(path.string(), ": cannot open");
  try {
    return nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    HT_THROW(path.string(), ": invalid JSON: ", e.what());
  }
}

// An integer field: throws naming `what` unless `j` is an integer in
// [lo, hi] (get<int>() of 1e300 would be undefined behaviour).
inline long IntegerFromJson(const nlohmann::json& j, const std::string& what,
                            long lo, long hi) {
  if (!j.is_number_integer()) HT_THROW(what, " is not an integer");
  const bool fits =
      !j.is_number_unsigned() ||
      j.get<uint64_t>() <= uint64_t(std::numeric_limits<long>::max());
  if (!fits || j.get<long>() < lo || j.get<long>() > hi) {
    HT_THROW(what, " must be in [", lo, ", ", hi, "], got ", j.dump());
  }
  return j.get<long>();
}

inline Eigen::VectorXd VectorFromJson(const nlohmann::json& j,
                                      const std::string& what) {
  if (!j.is_array()) HT_THROW(what, " is not an array");
  Eigen::VectorXd v(j.size());
  for (size_t i = 0; i < j.size(); ++i) {
    if (!j[i].is_number()) HT_THROW(what, "[", i, "] is not a number");
    v[i] = j[i].get<double>();
  }
  return v;
}

// The camera CameraJson wrote; throws naming `source` on a missing field or
// an invalid camera.
inline CameraIntrinsics CameraFromJson(const nlohmann::json& j,
                                       const std::filesystem::path& source) {
  CameraIntrinsics c;
  try {
    c.name = j.at("name").get<std::string>();
    c.width = int(IntegerFromJson(j.at("width"), "width", 1, kMaxImageSide));
    c.height = int(IntegerFromJson(j.at("height"), "height", 1, kMaxImageSide));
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

}  // namespace handtrack
