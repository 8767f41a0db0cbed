#include "handtrack/io/datasets/joint_map.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "handtrack/hand/skeleton.h"
#include "handtrack/io/data_path.h"
#include "handtrack/io/datasets/public_dataset.h"
#include "handtrack/io/yaml_reader.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"

namespace handtrack {
namespace fs = std::filesystem;

namespace {

// Index of a keypoint name in KeypointJoints() order, or -1.
int KeypointIndex(const std::string& name) {
  const std::vector<std::string>& names =
      DatasetJointNames(DatasetLayout::kHandtrack);
  for (size_t k = 0; k < names.size(); ++k) {
    if (names[k] == name) return int(k);
  }
  return -1;
}

std::string Num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

Eigen::Matrix3d HandFrame(const Eigen::Matrix3Xd& k) {
  HT_CHECK(k.cols() == 21, "HandFrame needs 21 keypoints, got ", k.cols());
  const Eigen::Vector3d y = (k.col(9) - k.col(0)).normalized();
  Eigen::Vector3d x = k.col(5) - k.col(17);
  x = (x - x.dot(y) * y).normalized();
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = y;
  r.col(2) = x.cross(y);
  return r;
}

Eigen::Matrix3Xd JointMap::Apply(const Eigen::Matrix3Xd& keypoints,
                                 bool with_offsets) const {
  HT_CHECK(keypoints.cols() == 21, "joint map ", dataset,
           ": needs 21 keypoints, got ", keypoints.cols());
  Eigen::Matrix3Xd out = Eigen::Matrix3Xd::Zero(3, long(joints.size()));
  const bool offsets = with_offsets && has_offsets;
  const Eigen::Matrix3d frame =
      offsets ? HandFrame(keypoints) : Eigen::Matrix3d::Identity();
  for (size_t j = 0; j < joints.size(); ++j) {
    for (const auto& [k, w] : joints[j].from)
      out.col(long(j)) += w * keypoints.col(k);
    if (offsets) out.col(long(j)) += frame * joints[j].offset;
  }
  return out;
}

JointMap LoadJointMap(const fs::path& path) {
  CheckFileExists(path, "joint map");
  YamlMap map(LoadYamlDocument(path.string(), "handtrack.joint_map", 1),
              path.string(), "");
  map.Get<std::string>("format");
  map.Get<int>("version");
  JointMap out;
  out.dataset = map.Get<std::string>("dataset");
  out.description = map.Get<std::string>("description", "");
  DatasetLayout layout;
  try {
    layout = ParseDatasetLayout(out.dataset);
  } catch (const Error& e) {
    HT_THROW(path.string(), ": dataset: ", e.what());
  }
  const std::vector<std::string>& expected = DatasetJointNames(layout);
  const YAML::Node list = map.Raw("joints");
  if (!list || !list.IsSequence()) {
    HT_THROW(path.string(), ": 'joints' must be a list of {name, from}");
  }
  for (size_t j = 0; j < list.size(); ++j) {
    YamlMap e(list[j], path.string(), "joints[" + std::to_string(j) + "]");
    JointMapEntry entry;
    entry.name = e.Get<std::string>("name");
    const YAML::Node from = e.Raw("from");
    auto add = [&](const std::string& name, double w) {
      if (!std::isfinite(w)) {
        HT_THROW(path.string(), ": ", e.Field("from"), ": weight of '", name,
                 "' is not a finite number");
      }
      const int k = KeypointIndex(name);
      if (k < 0) {
        HT_THROW(path.string(), ": ", e.Field("from"), ": '", name,
                 "' is not one of our 21 keypoints (docs/datasets.md)");
      }
      entry.from.push_back({k, w});
    };
    double sum = 0;
    if (from && from.IsScalar()) {
      add(from.as<std::string>(), 1.0);
      sum = 1;
    } else if (from && from.IsMap()) {
      for (const auto& kv : from) {
        std::string name;
        double w = 0;
        try {
          name = kv.first.as<std::string>();
          w = kv.second.as<double>();
        } catch (const YAML::Exception&) {
          HT_THROW(path.string(), ": ", e.Field("from"),
                   " must map keypoint names to numbers");
        }
        add(name, w);
        sum += w;
      }
    } else {
      HT_THROW(path.string(), ": ", e.Field("from"),
               " must be a keypoint name or {keypoint: weight, ...}");
    }
    if (!(std::abs(sum - 1.0) <= 1e-6)) {
      HT_THROW(path.string(), ": ", e.Field("from"), ": weights sum to ", sum,
               ", not 1");
    }
    if (e.Has("offset")) {
      const std::vector<double> o = e.Get<std::vector<double>>("offset");
      if (o.size() != 3 || !std::isfinite(o[0] + o[1] + o[2])) {
        HT_THROW(path.string(), ": ", e.Field("offset"),
                 " must be [x, y, z] metres");
      }
      entry.offset = {o[0], o[1], o[2]};
      out.has_offsets |= !entry.offset.isZero(0);
    }
    e.Finish();
    out.joints.push_back(entry);
  }
  map.Finish();
  bool same = out.joints.size() == expected.size();
  for (size_t j = 0; same && j < expected.size(); ++j) {
    same = out.joints[j].name == expected[j];
  }
  if (!same) {
    std::string names;
    for (const auto& n : expected) names += (names.empty() ? "" : ", ") + n;
    HT_THROW(path.string(), ": joints must be ", out.dataset,
             "'s, in its order: ", names);
  }
  return out;
}

JointMap ResolveJointMap(const std::string& name_or_path) {
  const fs::path as_path(name_or_path);
  const std::string ext = as_path.extension().string();
  if (ext == ".yaml" || ext == ".yml") return LoadJointMap(as_path);
  return LoadJointMap(DataDir() / "configs/joints" / (name_or_path + ".yaml"));
}

void SaveJointMap(const JointMap& map, const fs::path& path) {
  const std::vector<std::string>& names =
      DatasetJointNames(DatasetLayout::kHandtrack);
  std::string text =
      "format: handtrack.joint_map\nversion: 1\ndataset: " + map.dataset + "\n";
  if (!map.description.empty()) {
    YAML::Emitter d;
    d << map.description;
    text += "description: " + std::string(d.c_str()) + "\n";
  }
  text += "joints:\n";
  for (const JointMapEntry& e : map.joints) {
    text += "  - name: " + e.name + "\n    from: {";
    for (size_t k = 0; k < e.from.size(); ++k) {
      text += (k ? ", " : "") + names[size_t(e.from[k].first)] + ": " +
              Num(e.from[k].second);
    }
    text += "}\n";
    if (!e.offset.isZero(0)) {
      text += "    offset: [" + Num(e.offset.x()) + ", " + Num(e.offset.y()) +
              ", " + Num(e.offset.z()) + "]\n";
    }
  }
  WriteTextFile(path, text);
}

long FitJointOffsets(const std::vector<Eigen::Matrix3Xd>& estimates,
                     const std::vector<Eigen::Matrix3Xd>& truths, JointMap* map,
                     double max_mean_error) {
  HT_CHECK(estimates.size() == truths.size(),
           "FitJointOffsets: ", estimates.size(), " estimates but ",
           truths.size(), " truths");
  const long n = long(map->joints.size());
  Eigen::Matrix3Xd sum = Eigen::Matrix3Xd::Zero(3, n);
  long used = 0;
  for (size_t f = 0; f < estimates.size(); ++f) {
    if (estimates[f].cols() == 0) continue;
    HT_CHECK(truths[f].cols() == n, "FitJointOffsets: frame ", f, " has ",
             truths[f].cols(), " true joints, the map ", n);
    const Eigen::Matrix3Xd d = truths[f] - map->Apply(estimates[f], false);
    if (!(d.colwise().norm().mean() <= max_mean_error)) continue;
    sum += HandFrame(estimates[f]).transpose() * d;
    ++used;
  }
  if (used == 0) return 0;
  map->has_offsets = false;
  for (long j = 0; j < n; ++j) {
    map->joints[size_t(j)].offset = sum.col(j) / double(used);
    map->has_offsets |= !map->joints[size_t(j)].offset.isZero(0);
  }
  return used;
}

JointConversion::JointConversion(const std::string& from,
                                 const std::string& to) {
  const auto& from_names = DatasetJointNames(ParseDatasetLayout(from));
  const auto& to_names = DatasetJointNames(ParseDatasetLayout(to));
  if (from_names == to_names) {
    copy_ = true;
    return;
  }
  map_ = ResolveJointMap(to);
  if (from == "handtrack") return;
  const JointMap back = ResolveJointMap(from);
  to_ours_.assign(21, -1);
  for (size_t j = 0; j < back.joints.size(); ++j) {
    const auto& f = back.joints[j].from;
    if (f.size() == 1 && f[0].second == 1.0 &&
        to_ours_[size_t(f[0].first)] < 0) {
      to_ours_[size_t(f[0].first)] = int(j);
    }
  }
  if (std::count(to_ours_.begin(), to_ours_.end(), -1) > 0) {
    HT_THROW("cannot convert joints of the ", from, " convention into ", to,
             "'s: ", from,
             "'s joints do not hold all of our 21 keypoints (convert to "
             "handtrack to keep them as they are)");
  }
}

Eigen::Matrix3Xd JointConversion::operator()(const Eigen::Matrix3Xd& j) const {
  if (copy_ || j.cols() == 0) return j;
  if (to_ours_.empty()) return map_.Apply(j);
  Eigen::Matrix3Xd ours(3, 21);
  for (int k = 0; k < 21; ++k) ours.col(k) = j.col(to_ours_[size_t(k)]);
  return map_.Apply(ours);
}

}  // namespace handtrack
