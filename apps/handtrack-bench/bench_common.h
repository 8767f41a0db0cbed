#pragma once
// Helpers shared by handtrack-bench's benchmark evaluations.

#include <Eigen/Core>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "handtrack/geometry/camera.h"
#include "handtrack/optim/pso.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"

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

// The work folder <out>.partial of a results folder `out`, after checking
// that `out` does not exist and that a work folder left by an interrupted
// run is only reused with --resume.
inline fs::path StartResults(const fs::path& out, bool resume) {
  const fs::path partial = out.string() + ".partial";
  if (fs::exists(out)) {
    HT_THROW(out.string(),
             ": results folder exists; choose another --out or remove it");
  }
  if (fs::exists(partial) && !resume) {
    HT_THROW(partial.string(),
             ": an interrupted run is there; add --resume to continue it or "
             "remove it");
  }
  return partial;
}

// The swarm's coefficients, for a run's config.json.
inline json PsoJson(const PsoOptions& o) {
  return {{"inertia", o.inertia},
          {"cognitive", o.cognitive},
          {"social", o.social},
          {"max_age", o.use_ages ? o.max_age : 0},
          {"rerandomize_every", o.rerandomize_every},
          {"rerandomize_fraction", o.rerandomize_fraction},
          {"mutate_fraction", o.mutate_fraction}};
}

// Writes `config` to <partial>/config.json; a resumed run must have the
// interrupted run's settings.
inline void WriteRunConfig(const fs::path& partial, const json& config,
                           bool resume) {
  const fs::path path = partial / "config.json";
  if (resume && fs::exists(path) && ReadJson(path) != config) {
    HT_THROW(path.string(), ": the interrupted run had other settings; remove ",
             partial.string(), " to start afresh");
  }
  WriteTextFile(path, config.dump(2) + "\n");
}

// Runs `body`, which fills `partial`, then renames `partial` to `out`. If
// `body` throws and `partial` did not exist before (a fresh run), nothing
// is left behind; a killed run leaves `partial` for --resume.
inline void WriteResultsFolder(const fs::path& partial, const fs::path& out,
                               const std::function<void()>& body) {
  const bool existed = fs::exists(partial);
  try {
    body();
  } catch (...) {
    if (!existed) {
      std::error_code ignored;
      fs::remove_all(partial, ignored);
    }
    throw;
  }
  fs::rename(partial, out);
}

}  // namespace bench
}  // namespace handtrack
