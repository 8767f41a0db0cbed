#include "handtrack/io/pose_io.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"

namespace handtrack {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

bool IsAngle(const std::string& name) {
  return name.ends_with("_flexion") || name.ends_with("_abduction") ||
         name.ends_with("_twist");
}

Eigen::VectorXd ParsePose(const json& j, const std::string& where,
                          double angle_unit) {
  const PoseLayout& layout = PoseLayout::Hand();
  Eigen::VectorXd theta = layout.RestPose();
  if (!j.is_object()) HT_THROW(where, " must be a JSON object");
  if (j.contains("theta")) {
    const json& t = j["theta"];
    if (!t.is_array() || int(t.size()) != layout.Size()) {
      HT_THROW(where, ".theta must be an array of ", layout.Size(), " numbers");
    }
    for (int i = 0; i < layout.Size(); ++i) {
      if (!t[i].is_number()) HT_THROW(where, ".theta[", i, "] is not a number");
      theta[i] = t[i].get<double>();
      if (IsAngle(layout.Name(i))) theta[i] *= angle_unit;
    }
  } else {
    for (const auto& [key, value] : j.items()) {
      int index = -1;
      try {
        index = layout.Find(key);
      } catch (const Error&) {
        HT_THROW(where, ": unknown pose parameter '", key, "'");
      }
      if (!value.is_number()) HT_THROW(where, ".", key, " is not a number");
      theta[index] = value.get<double>() * (IsAngle(key) ? angle_unit : 1.0);
    }
  }
  const std::string problem = layout.Validate(theta);
  if (!problem.empty()) HT_THROW(where, ": ", problem);
  PoseLayout::SetRotation(PoseLayout::Rotation(theta).normalized(), &theta);
  return theta;
}

}  // namespace

std::vector<Eigen::VectorXd> LoadPoses(const fs::path& path) {
  CheckFileExists(path, "pose file");
  const std::string text = ReadTextFile(path);
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::exception& e) {
    HT_THROW(path.string(), ": invalid JSON: ", e.what());
  }
  const std::string file = path.string();
  if (!doc.is_object()) HT_THROW(file, ": expected a JSON object");
  if (doc.value("format", json()) != "handtrack.pose") {
    HT_THROW(file, ": format must be \"handtrack.pose\"");
  }
  // Compared as JSON: get<int>() of a version of 1e300 is undefined.
  const json version = doc.value("version", json());
  if (version != 1) {
    HT_THROW(file, ": unsupported handtrack.pose version ", version.dump(),
             " (this build reads version 1)");
  }
  const json angles_json = doc.value("angles", json("radians"));
  const std::string angles =
      angles_json.is_string() ? angles_json.get<std::string>() : "";
  if (angles != "radians" && angles != "degrees") {
    HT_THROW(file, ": angles must be \"radians\" or \"degrees\"");
  }
  const double unit = angles == "degrees" ? M_PI / 180.0 : 1.0;
  for (const auto& [key, value] : doc.items()) {
    if (key != "format" && key != "version" && key != "angles" &&
        key != "pose" && key != "poses" && key != "description") {
      HT_THROW(file, ": unknown field '", key, "'");
    }
  }
  std::vector<Eigen::VectorXd> poses;
  if (doc.contains("pose"))
    poses.push_back(ParsePose(doc["pose"], file + ": pose", unit));
  if (doc.contains("poses")) {
    if (!doc["poses"].is_array()) HT_THROW(file, ": poses must be an array");
    for (size_t i = 0; i < doc["poses"].size(); ++i) {
      poses.push_back(
          ParsePose(doc["poses"][i], StrCat(file, ": poses[", i, "]"), unit));
    }
  }
  if (poses.empty())
    HT_THROW(file, ": no pose given (expected 'pose' or 'poses')");
  return poses;
}

void WritePoses(const fs::path& path,
                const std::vector<Eigen::VectorXd>& poses) {
  const PoseLayout& layout = PoseLayout::Hand();
  json doc = {
      {"format", "handtrack.pose"}, {"version", 1}, {"angles", "radians"}};
  json list = json::array();
  for (const auto& theta : poses) {
    HT_CHECK(theta.size() == layout.Size(), "WritePoses: pose has ",
             theta.size(), " parameters, expected ", layout.Size());
    json p = json::object();
    for (int i = 0; i < layout.Size(); ++i) p[layout.Name(i)] = theta[i];
    list.push_back(p);
  }
  doc["poses"] = list;
  WriteTextFile(path, doc.dump(2) + "\n");
}

PoseFileWriter::PoseFileWriter(const fs::path& path)
    : output_(std::make_unique<OutputFile>(path)),
      out_(output_->temporary(), std::ios::binary) {
  if (!out_) HT_THROW("cannot write ", path.string());
  out_ << "{\n  \"angles\": \"radians\",\n  \"format\": \"handtrack.pose\",\n"
       << "  \"version\": 1,\n  \"poses\": [";
}

PoseFileWriter::~PoseFileWriter() = default;

void PoseFileWriter::Add(const Eigen::VectorXd& theta) {
  const PoseLayout& layout = PoseLayout::Hand();
  HT_CHECK(theta.size() == layout.Size(), "PoseFileWriter: pose has ",
           theta.size(), " parameters, expected ", layout.Size());
  json p = json::object();
  for (int i = 0; i < layout.Size(); ++i) p[layout.Name(i)] = theta[i];
  out_ << (count_++ ? ",\n    " : "\n    ") << p.dump();
  if (!out_) HT_THROW("cannot write ", output_->target().string());
}

void PoseFileWriter::Close() {
  out_ << (count_ ? "\n  ]\n}\n" : "]\n}\n");
  out_.close();
  if (!out_) HT_THROW("cannot write ", output_->target().string());
  output_->Commit();
}

}  // namespace handtrack
