#include "handtrack/io/config_io.h"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "handtrack/io/data_path.h"
#include "handtrack/io/yaml_reader.h"
#include "handtrack/util/file_util.h"

namespace handtrack {
namespace fs = std::filesystem;

YAML::Node LoadYamlDocument(const std::string& path, const std::string& format,
                            int max_version) {
  CheckFileExists(path, format + " file");
  YAML::Node doc;
  try {
    doc = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    HT_THROW(path, ": invalid YAML: ", e.what());
  }
  if (!doc.IsMap()) HT_THROW(path, ": expected a YAML mapping");
  if (!doc["format"])
    HT_THROW(path, ": missing field 'format' (expected ", format, ")");
  const std::string got = doc["format"].as<std::string>();
  if (got != format) {
    HT_THROW(path, ": format is '", got, "', expected '", format, "'");
  }
  const int version = doc["version"] ? doc["version"].as<int>() : -1;
  if (version < 1 || version > max_version) {
    HT_THROW(path, ": unsupported ", format, " version ", version,
             " (this build reads versions 1 to ", max_version, ")");
  }
  return doc;
}

namespace {

template <typename Vec>
Vec GetVector(YamlMap& map, const std::string& key, const Vec& fallback) {
  if (!map.Has(key)) {
    map.Raw(key);
    return fallback;
  }
  const auto values = map.Get<std::vector<double>>(key);
  if (values.size() != size_t(fallback.size())) {
    HT_THROW(map.file(), ": field '", map.Field(key), "' must have ",
             fallback.size(), " values, got ", values.size());
  }
  Vec out = fallback;
  for (size_t i = 0; i < values.size(); ++i) out[i] = values[i];
  return out;
}

double GetPositive(YamlMap& map, const std::string& key, double fallback) {
  const double v = map.Get<double>(key, fallback);
  if (!(v > 0) || !std::isfinite(v)) {
    HT_THROW(map.file(), ": field '", map.Field(key),
             "' must be positive, got ", v);
  }
  return v;
}

}  // namespace

CameraIntrinsics LoadCamera(const fs::path& path) {
  YamlMap map(LoadYamlDocument(path, "handtrack.camera", 1), path.string(), "");
  map.Get<std::string>("format");
  map.Get<int>("version");
  CameraIntrinsics c;
  c.name = map.Get<std::string>("name", path.stem().string());
  c.width = map.Get<int>("width");
  c.height = map.Get<int>("height");
  c.fx = map.Get<double>("fx");
  c.fy = map.Get<double>("fy");
  c.cx = map.Get<double>("cx");
  c.cy = map.Get<double>("cy");
  c.min_depth = map.Get<double>("min_depth", c.min_depth);
  c.max_depth = map.Get<double>("max_depth", c.max_depth);
  map.Get<std::string>("description", "");
  map.Raw("noise");  // read by LoadSensorNoise
  map.Finish();
  const std::string problem = c.Validate();
  if (!problem.empty()) HT_THROW(path.string(), ": ", problem);
  return c;
}

SensorNoise LoadSensorNoise(const fs::path& path) {
  YamlMap doc(LoadYamlDocument(path, "handtrack.camera", 1), path.string(), "");
  if (!doc.Has("noise")) return SensorNoise::None();
  YamlMap m = doc.Sub("noise");
  SensorNoise n;
  n.sigma_0 = m.Get<double>("sigma_0", n.sigma_0);
  n.sigma_1 = m.Get<double>("sigma_1", n.sigma_1);
  n.sigma_2 = m.Get<double>("sigma_2", n.sigma_2);
  n.quantization = m.Get<double>("quantization", n.quantization);
  n.edge_threshold = m.Get<double>("edge_threshold", n.edge_threshold);
  n.flying_pixel_probability =
      m.Get<double>("flying_pixel_probability", n.flying_pixel_probability);
  n.grazing_start_deg = m.Get<double>("grazing_start_deg", n.grazing_start_deg);
  n.dropout_probability =
      m.Get<double>("dropout_probability", n.dropout_probability);
  m.Get<std::string>("model", "");
  m.Finish();
  const std::string problem = n.Validate();
  if (!problem.empty()) HT_THROW(path.string(), ": ", problem);
  return n;
}

SensorNoise ResolveSensorNoise(const fs::path& camera_file,
                               const std::string& mode) {
  if (mode == "none") return SensorNoise::None();
  if (mode == "camera") return LoadSensorNoise(camera_file);
  HT_THROW("--noise must be none or camera, got '", mode, "'");
}

CameraIntrinsics ResolveCamera(const std::string& name_or_path) {
  return LoadCamera(ResolveConfig(name_or_path, "configs/cameras", "camera"));
}

HandShape LoadHandShape(const fs::path& path) {
  YamlMap map(LoadYamlDocument(path, "handtrack.hand_shape", 1), path.string(),
              "");
  map.Get<std::string>("format");
  map.Get<int>("version");
  HandShape s = DefaultHandShape();
  s.name = map.Get<std::string>("name", path.stem().string());
  s.scale = GetPositive(map, "scale", s.scale);
  map.Get<std::string>("description", "");
  if (map.Has("palm")) {
    YamlMap palm = map.Sub("palm");
    s.palm_thickness_wrist =
        GetPositive(palm, "thickness_wrist", s.palm_thickness_wrist);
    s.palm_thickness_knuckles =
        GetPositive(palm, "thickness_knuckles", s.palm_thickness_knuckles);
    s.wrist_width = GetPositive(palm, "wrist_width", s.wrist_width);
    palm.Finish();
  }
  if (map.Has("forearm")) {
    YamlMap f = map.Sub("forearm");
    s.forearm_length = GetPositive(f, "length", s.forearm_length);
    s.forearm_width_wrist =
        GetPositive(f, "width_wrist", s.forearm_width_wrist);
    s.forearm_thickness_wrist =
        GetPositive(f, "thickness_wrist", s.forearm_thickness_wrist);
    s.forearm_width_far = GetPositive(f, "width_far", s.forearm_width_far);
    s.forearm_thickness_far =
        GetPositive(f, "thickness_far", s.forearm_thickness_far);
    f.Finish();
  }
  if (map.Has("blend")) {
    YamlMap b = map.Sub("blend");
    s.blend_palm = b.Get<double>("palm", s.blend_palm);
    s.blend_digit = b.Get<double>("digit", s.blend_digit);
    s.blend_forearm = b.Get<double>("forearm", s.blend_forearm);
    b.Finish();
  }
  if (map.Has("digits")) {
    YamlMap digits = map.Sub("digits");
    const auto& names = DigitNames();
    for (size_t d = 0; d < names.size(); ++d) {
      if (!digits.Has(names[d])) continue;
      YamlMap m = digits.Sub(names[d]);
      DigitShape& digit = s.digits[d];
      digit.base = GetVector(m, "base", digit.base);
      digit.rest_rotation_deg =
          GetVector(m, "rest_rotation_deg", digit.rest_rotation_deg);
      digit.lengths = GetVector(m, "lengths", digit.lengths);
      digit.radii = GetVector(m, "radii", digit.radii);
      m.Finish();
    }
    digits.Finish();
  }
  map.Finish();
  const std::string problem = s.Validate();
  if (!problem.empty()) HT_THROW(path.string(), ": ", problem);
  return s;
}

namespace {

// The shortest decimal that reads back as `x` (std::to_chars).
std::string Decimal(double x) {
  char buffer[64];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, x);
  return std::string(buffer, r.ptr);
}

template <typename Values>
std::string List(const Values& v) {
  std::string s = "[";
  for (size_t i = 0; i < size_t(v.size()); ++i) {
    s += (i ? ", " : "") + Decimal(v[i]);
  }
  return s + "]";
}

// A YAML double-quoted scalar.
std::string Quoted(const std::string& text) {
  std::string s = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') s += '\\';
    if (c == '\n') {
      s += "\\n";
      continue;
    }
    s += c;
  }
  return s + "\"";
}

}  // namespace

void SaveHandShape(const HandShape& shape, const fs::path& path,
                   const std::string& description) {
  const std::string problem = shape.Validate();
  HT_CHECK(problem.empty(), "hand shape ", shape.name, ": ", problem);
  std::string y =
      "# Procedural hand shape. Lengths in metres (multiplied by scale); "
      "model frame:\n# origin at the wrist centre, +y toward the middle "
      "finger, +z out of the palm,\n# +x toward the thumb (right hand). See "
      "docs/hand_model.md.\nformat: handtrack.hand_shape\nversion: 1\n";
  if (!description.empty()) y += "description: " + Quoted(description) + "\n";
  y += "name: " + Quoted(shape.name) + "\n";
  y += "scale: " + Decimal(shape.scale) + "\n";
  y += "palm: {thickness_wrist: " + Decimal(shape.palm_thickness_wrist) +
       ", thickness_knuckles: " + Decimal(shape.palm_thickness_knuckles) +
       ", wrist_width: " + Decimal(shape.wrist_width) + "}\n";
  y += "forearm: {length: " + Decimal(shape.forearm_length) +
       ", width_wrist: " + Decimal(shape.forearm_width_wrist) +
       ", thickness_wrist: " + Decimal(shape.forearm_thickness_wrist) +
       ", width_far: " + Decimal(shape.forearm_width_far) +
       ", thickness_far: " + Decimal(shape.forearm_thickness_far) + "}\n";
  y += "blend: {palm: " + Decimal(shape.blend_palm) +
       ", digit: " + Decimal(shape.blend_digit) +
       ", forearm: " + Decimal(shape.blend_forearm) + "}\n";
  y += "digits:\n";
  for (size_t d = 0; d < shape.digits.size(); ++d) {
    const DigitShape& digit = shape.digits[d];
    y += "  " + DigitNames()[d] + ":\n";
    y += "    base: " + List(digit.base) + "\n";
    y += "    rest_rotation_deg: " + List(digit.rest_rotation_deg) + "\n";
    y += "    lengths: " + List(digit.lengths) + "\n";
    y += "    radii: " + List(digit.radii) + "\n";
  }
  WriteTextFile(path, y);
}

bool JointKeyMatches(const std::string& key, const std::string& joint) {
  if (key.size() > 1 && key.front() == '*')
    return joint.ends_with(key.substr(1));
  if (key.size() > 1 && key.back() == '*') {
    return joint.starts_with(key.substr(0, key.size() - 1));
  }
  return joint == key;
}

JointLimits LoadJointLimits(const fs::path& path) {
  YamlMap map(LoadYamlDocument(path, "handtrack.joint_limits", 1),
              path.string(), "");
  map.Get<std::string>("format");
  map.Get<int>("version");
  JointLimits limits = JointLimits::Unbounded();
  const auto& defs = HandJointDefs();
  const YAML::Node joints = map.Raw("joints");
  if (!joints || !joints.IsMap()) {
    HT_THROW(path.string(), ": missing mapping 'joints'");
  }
  static const char* dof_names[kNumJointDofs] = {"scale", "flexion",
                                                 "abduction", "twist"};
  for (const auto& kv : joints) {
    const std::string key = kv.first.as<std::string>();
    std::vector<int> targets;
    for (size_t j = 0; j < defs.size(); ++j) {
      if (!defs[j].articulated) continue;
      const bool match = key.starts_with("*")
                             ? defs[j].name.ends_with(key.substr(1))
                             : defs[j].name == key;
      if (match) targets.push_back(int(j));
    }
    if (targets.empty()) {
      HT_THROW(path.string(), ": joints.", key,
               " names no articulated joint of the hand skeleton");
    }
    YamlMap m(kv.second, path.string(), "joints." + key);
    for (int d = 0; d < kNumJointDofs; ++d) {
      if (!m.Has(dof_names[d])) continue;
      const auto range = m.Get<std::vector<double>>(dof_names[d]);
      if (range.size() != 2 || !(range[0] <= range[1])) {
        HT_THROW(path.string(), ": joints.", key, ".", dof_names[d],
                 " must be [min, max] with min <= max");
      }
      const double unit = d == kDofScale ? 1.0 : M_PI / 180.0;
      for (int j : targets)
        limits.ranges[j][d] = {range[0] * unit, range[1] * unit};
    }
    m.Finish();
  }
  map.Get<std::string>("description", "");
  map.Finish();
  limits.Validate(path.string());
  return limits;
}

JointLimits DefaultJointLimits() {
  return LoadJointLimits(DataDir() / "configs" / "joint_limits.yaml");
}

HandModel LoadHandModel(const fs::path& glb_path) {
  const std::string ext = glb_path.extension().string();
  if (ext == ".yaml" || ext == ".yml") {
    // A calibrated hand (handtrack-calibrate): its baked mesh, beside it.
    YamlMap map(LoadYamlDocument(glb_path, "handtrack.calibrated_hand", 1),
                glb_path.string(), "");
    map.Get<std::string>("format");
    map.Get<int>("version");
    map.Get<std::string>("description", "");
    const std::string name = map.Get<std::string>("name");
    const fs::path mesh = map.Get<std::string>("mesh");
    for (const char* key : {"base_hand", "global_scale", "joint_scales",
                            "size_ratio", "frames", "calibration"}) {
      map.Raw(key);
    }
    if (map.Has("digit_radii")) map.Raw("digit_radii");  // since 2026-12-22
    map.Finish();
    const fs::path mesh_path =
        mesh.is_absolute() ? mesh : glb_path.parent_path() / mesh;
    if (!fs::is_regular_file(mesh_path)) {
      HT_THROW(glb_path.string(), ": its mesh ", mesh_path.string(),
               " is missing");
    }
    HandModel model = LoadHandMesh(mesh_path);
    model.name = name;
    model.limits = DefaultJointLimits();
    return model;
  }
  HandModel model = LoadHandMesh(glb_path);
  model.limits = DefaultJointLimits();
  return model;
}

RigMap LoadRigMap(const fs::path& path) {
  YamlMap map(LoadYamlDocument(path, "handtrack.rig_map", 1), path.string(),
              "");
  map.Get<std::string>("format");
  map.Get<int>("version");
  RigMap rig;
  rig.unit_scale = GetPositive(map, "unit_scale", rig.unit_scale);
  rig.joint_frames = map.Get<std::string>("joint_frames", rig.joint_frames);
  rig.thumb_roll_deg = map.Get<double>("thumb_roll_deg", rig.thumb_roll_deg);
  map.Get<std::string>("description", "");
  const YAML::Node joints = map.Raw("joints");
  if (!joints || !joints.IsMap()) {
    HT_THROW(path.string(),
             ": missing mapping 'joints' (skeleton joint: node name)");
  }
  for (const auto& kv : joints) {
    const std::string joint = kv.first.as<std::string>();
    try {
      FindJoint(joint);
    } catch (const Error&) {
      HT_THROW(path.string(), ": joints.", joint,
               " is not a joint of the hand skeleton");
    }
    rig.joint_to_node[joint] = kv.second.as<std::string>();
  }
  map.Finish();
  const std::string problem = rig.Validate();
  if (!problem.empty()) HT_THROW(path.string(), ": ", problem);
  return rig;
}

}  // namespace handtrack

namespace handtrack {

ProtoPose LoadProtoPose(const fs::path& path) {
  YamlMap map(LoadYamlDocument(path, "handtrack.protopose", 1), path.string(),
              "");
  map.Get<std::string>("format");
  map.Get<int>("version");
  ProtoPose proto;
  proto.name = map.Get<std::string>("name", path.stem().string());
  proto.id = map.Get<int>("id");
  proto.pinch = map.Get<bool>("pinch", false);
  map.Get<std::string>("description", "");
  const auto& defs = HandJointDefs();
  constexpr double kDeg = M_PI / 180.0;
  static const char* angles[3] = {"flexion", "abduction", "twist"};
  const YAML::Node joints = map.Raw("joints");
  if (joints) {
    if (!joints.IsMap())
      HT_THROW(path.string(), ": 'joints' must be a mapping");
    for (const auto& kv : joints) {
      const std::string key = kv.first.as<std::string>();
      std::vector<int> targets;
      for (size_t j = 0; j < defs.size(); ++j) {
        if (defs[j].digit >= 0 && defs[j].articulated &&
            JointKeyMatches(key, defs[j].name)) {
          targets.push_back(int(j));
        }
      }
      if (targets.empty()) {
        HT_THROW(path.string(), ": joints.", key,
                 " names no articulated digit joint");
      }
      YamlMap m(kv.second, path.string(), "joints." + key);
      for (int k = 0; k < 3; ++k) {
        if (!m.Has(angles[k])) continue;
        const auto rule = m.Get<std::vector<double>>(angles[k]);
        if (rule.size() != 2 || !(rule[1] >= 0)) {
          HT_THROW(path.string(), ": joints.", key, ".", angles[k],
                   " must be [mean, jitter] in degrees with jitter >= 0");
        }
        for (int j : targets)
          proto.joints[j][k] = {rule[0] * kDeg, rule[1] * kDeg};
      }
      m.Finish();
    }
  }
  const YAML::Node curl = map.Raw("curl");
  if (curl) {
    if (!curl.IsMap()) HT_THROW(path.string(), ": 'curl' must be a mapping");
    const auto& digits = DigitNames();
    for (const auto& kv : curl) {
      const std::string key = kv.first.as<std::string>();
      std::vector<int> targets;
      for (int d = 0; d < int(digits.size()); ++d) {
        if (key == digits[d] || (key == "fingers" && d > 0) || key == "all") {
          targets.push_back(d);
        }
      }
      if (targets.empty()) {
        HT_THROW(path.string(), ": curl.", key,
                 " is not a digit (thumb, index, middle, ring, little, "
                 "fingers, all)");
      }
      YamlMap m(kv.second, path.string(), "curl." + key);
      const auto range = m.Get<std::vector<double>>("range");
      const auto flexion = m.Get<std::vector<double>>("flexion");
      if (range.size() != 2 || !(range[0] <= range[1])) {
        HT_THROW(path.string(), ": curl.", key, ".range must be [min, max]");
      }
      if (flexion.size() != 3) {
        HT_THROW(path.string(), ": curl.", key,
                 ".flexion must give 3 angles (degrees, per segment)");
      }
      for (int d : targets) {
        proto.curl[d] = {
            range[0],
            range[1],
            {flexion[0] * kDeg, flexion[1] * kDeg, flexion[2] * kDeg}};
      }
      m.Finish();
    }
  }
  map.Finish();
  const std::string problem = proto.Validate();
  if (!problem.empty()) HT_THROW(path.string(), ": ", problem);
  return proto;
}

std::vector<ProtoPose> LoadProtoPoses(const fs::path& dir) {
  if (!fs::is_directory(dir))
    HT_THROW("proto-pose directory not found: ", dir.string());
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() == ".yaml") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  std::vector<ProtoPose> protos;
  for (const auto& f : files) protos.push_back(LoadProtoPose(f));
  std::sort(protos.begin(), protos.end(),
            [](const ProtoPose& a, const ProtoPose& b) { return a.id < b.id; });
  if (protos.empty()) HT_THROW(dir.string(), ": no proto-pose files (*.yaml)");
  for (int i = 0; i < int(protos.size()); ++i) {
    if (protos[i].id != i) {
      HT_THROW(dir.string(), ": proto-pose ids must be 0..", protos.size() - 1,
               " without gaps or repeats; '", protos[i].name, "' has id ",
               protos[i].id);
    }
  }
  return protos;
}

std::vector<ProtoPose> DefaultProtoPoses() {
  return LoadProtoPoses(DataDir() / "protoposes");
}

}  // namespace handtrack
