#include "track_output.h"

#include <H5Cpp.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <vector>

#include "handtrack/hand/pose_layout.h"
#include "handtrack/hand/skeleton.h"
#include "handtrack/learn/h5_util.h"
#include "handtrack/util/error.h"
#include "handtrack/util/h5_untimed.h"
#include "handtrack/util/version.h"

namespace handtrack {
namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool HasPose(const TrackResult& r, long joints) {
  return r.pose.size() == PoseLayout::Hand().Size() &&
         r.joints.cols() == joints;
}

class JsonlWriter : public TrackWriter {
 public:
  JsonlWriter(const fs::path& path, std::string target, long joints)
      : target_(std::move(target)), joints_(joints), out_(path) {
    if (!out_) HT_THROW("cannot open ", target_, " for writing");
  }
  void Add(long frame, const std::string& id,
           const TrackResult& result) override {
    out_ << TrackResultJson(frame, id, result, joints_).dump() << '\n';
    if (!out_) HT_THROW("cannot write ", target_);
  }
  void Close() override {
    out_.close();
    if (!out_) HT_THROW("cannot write ", target_);
  }

 private:
  std::string target_;
  long joints_;
  std::ofstream out_;
};

// Keeps compact rows in memory; writes the file on Close().
class Hdf5Writer : public TrackWriter {
 public:
  Hdf5Writer(const fs::path& path, std::string target, std::string config,
             long joints)
      : path_(path),
        target_(std::move(target)),
        config_(std::move(config)),
        k_(joints) {}

  void Add(long frame, const std::string& id, const TrackResult& r) override {
    frames_.push_back(frame);
    ids_.push_back(id);
    reasons_.push_back(r.reason);
    lost_.push_back(r.lost);
    hand_found_.push_back(r.hand_found);
    const bool pose = HasPose(r, k_);
    const int p = PoseLayout::Hand().Size();
    for (int i = 0; i < p; ++i) poses_.push_back(pose ? r.pose[i] : kNaN);
    for (long j = 0; j < k_; ++j) {
      for (int c = 0; c < 3; ++c) {
        joints_.push_back(pose ? r.joints(c, j) : kNaN);
      }
    }
    energy_.push_back(pose ? r.energy : kNaN);
    confidence_.push_back(pose ? r.confidence : kNaN);
    const Box2d& b = r.roi.box;
    for (double v : {b.x_min, b.y_min, b.x_max, b.y_max}) {
      roi_.push_back(r.roi.found ? v : kNaN);
    }
    const TrackTimings& t = r.timings;
    for (double v : {t.roi_ms, t.reinit_ms, t.fit_ms, t.total_ms}) {
      timings_.push_back(v);
    }
  }

  void Close() override {
    h5::WriteMemoryFile(path_, target_, [&](H5::H5File& file) {
      const hsize_t n = frames_.size();
      const hsize_t p = hsize_t(PoseLayout::Hand().Size());
      const hsize_t k = hsize_t(k_);
      Write(file, "frame", H5::PredType::NATIVE_INT64, {n}, frames_.data());
      WriteStrings(file, "id", ids_);
      WriteStrings(file, "reason", reasons_);
      Write(file, "lost", H5::PredType::NATIVE_UINT8, {n}, lost_.data());
      Write(file, "hand_found", H5::PredType::NATIVE_UINT8, {n},
            hand_found_.data());
      Write(file, "pose", H5::PredType::NATIVE_DOUBLE, {n, p}, poses_.data());
      Write(file, "joints", H5::PredType::NATIVE_DOUBLE, {n, k, 3},
            joints_.data());
      Write(file, "energy", H5::PredType::NATIVE_DOUBLE, {n}, energy_.data());
      Write(file, "confidence", H5::PredType::NATIVE_DOUBLE, {n},
            confidence_.data());
      Write(file, "roi", H5::PredType::NATIVE_DOUBLE, {n, 4}, roi_.data());
      H5::DataSet timings = Write(file, "timings", H5::PredType::NATIVE_DOUBLE,
                                  {n, 4}, timings_.data());
      StringAttribute(timings, "columns", "roi,reinit,fit,total");
      StringAttribute(timings, "units", "ms");
      H5::Group root = file.openGroup("/");
      StringAttribute(root, "format", kTrackFormat);
      const int32_t version = kTrackVersion;
      root.createAttribute("version", H5::PredType::NATIVE_INT32,
                           H5::DataSpace(H5S_SCALAR))
          .write(H5::PredType::NATIVE_INT32, &version);
      std::string names;
      for (const auto& name : PoseLayout::Hand().Names()) {
        names += (names.empty() ? "" : ",") + name;
      }
      StringAttribute(root, "pose_names", names);
      StringAttribute(root, "config", config_);
      StringAttribute(root, "handtrack_version", Version());
    });
  }

 private:
  static H5::DataSet Write(H5::H5File& file, const std::string& name,
                           const H5::PredType& type,
                           const std::vector<hsize_t>& dims, const void* data) {
    H5::DataSet d = file.createDataSet(
        name, type, H5::DataSpace(int(dims.size()), dims.data()),
        h5::UntimedDatasetProps());
    d.write(data, type);
    return d;
  }
  static void WriteStrings(H5::H5File& file, const std::string& name,
                           const std::vector<std::string>& values) {
    std::vector<const char*> c;
    for (const auto& v : values) c.push_back(v.c_str());
    const hsize_t n = c.size();
    H5::StrType type(H5::PredType::C_S1, H5T_VARIABLE);
    file.createDataSet(name, type, H5::DataSpace(1, &n),
                       h5::UntimedDatasetProps())
        .write(c.data(), type);
  }
  static void StringAttribute(H5::H5Object& o, const std::string& name,
                              const std::string& value) {
    H5::StrType type(H5::PredType::C_S1, H5T_VARIABLE);
    o.createAttribute(name, type, H5::DataSpace(H5S_SCALAR)).write(type, value);
  }

  fs::path path_;
  std::string target_;
  std::string config_;
  std::vector<int64_t> frames_;
  std::vector<std::string> ids_, reasons_;
  std::vector<uint8_t> lost_, hand_found_;
  long k_;  // joints per frame
  std::vector<double> poses_, joints_, energy_, confidence_, roi_, timings_;
};

}  // namespace

json TrackResultJson(long frame, const std::string& id, const TrackResult& r,
                     long joints) {
  json j;
  j["frame"] = frame;
  j["id"] = id;
  j["lost"] = r.lost;
  j["hand_found"] = r.hand_found;
  j["reason"] = r.reason;
  if (HasPose(r, joints)) {
    j["pose"] =
        std::vector<double>(r.pose.data(), r.pose.data() + r.pose.size());
    json points = json::array();
    for (long k = 0; k < r.joints.cols(); ++k) {
      points.push_back({r.joints(0, k), r.joints(1, k), r.joints(2, k)});
    }
    j["joints"] = points;
    j["energy"] = r.energy;
    j["confidence"] = r.confidence;
  } else {
    j["pose"] = nullptr;
    j["joints"] = nullptr;
    j["energy"] = nullptr;
    j["confidence"] = nullptr;
  }
  if (r.roi.found) {
    const Box2d& b = r.roi.box;
    j["roi"] = {b.x_min, b.y_min, b.x_max, b.y_max};
  } else {
    j["roi"] = nullptr;
  }
  j["timings_ms"] = {{"roi", r.timings.roi_ms},
                     {"reinit", r.timings.reinit_ms},
                     {"fit", r.timings.fit_ms},
                     {"refine", r.timings.refine_ms},
                     {"total", r.timings.total_ms}};
  return j;
}

std::unique_ptr<TrackWriter> TrackWriter::Create(const std::string& format,
                                                 const fs::path& path,
                                                 const std::string& target,
                                                 const std::string& config,
                                                 long joints) {
  if (format == "jsonl") {
    return std::make_unique<JsonlWriter>(path, target, joints);
  }
  if (format == "hdf5") {
    return std::make_unique<Hdf5Writer>(path, target, config, joints);
  }
  HT_THROW("--format must be jsonl or hdf5, got '", format, "'");
}

}  // namespace handtrack
