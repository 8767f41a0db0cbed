// The reinitializer's model file (format "handtrack.reinitializer", see
// docs/formats.md).

#include <H5Cpp.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "handtrack/learn/forest_io.h"
#include "handtrack/learn/h5_util.h"
#include "handtrack/reinit/reinit_model.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"
#include "handtrack/util/h5_untimed.h"
#include "handtrack/util/hdf5_check.h"
#include "handtrack/util/version.h"

namespace handtrack {
namespace fs = std::filesystem;
using H5::PredType;
using nlohmann::json;

namespace {

void WritePixels(H5::Group& g, const PixelSampling& p) {
  h5::WriteInt(g, "train_pixels", p.train_pixels);
  h5::WriteInt(g, "test_pixels", p.test_pixels);
  h5::WriteDouble(g, "feature_radius", p.feature_radius);
}

PixelSampling ReadPixels(const H5::Group& g) {
  PixelSampling p;
  p.train_pixels = h5::ReadInt(g, "train_pixels");
  p.test_pixels = h5::ReadInt(g, "test_pixels");
  p.feature_radius = float(h5::ReadDouble(g, "feature_radius"));
  const std::string problem = p.Validate();
  if (!problem.empty()) HT_THROW("pixel sampling: ", problem);
  return p;
}

void WriteProtoPose(H5::Group& g, const ProtoPose& p) {
  h5::WriteString(g, "name", p.name);
  h5::WriteInt(g, "id", p.id);
  h5::WriteInt(g, "pinch", p.pinch ? 1 : 0);
  std::vector<double> joints;
  for (const auto& joint : p.joints) {
    for (const AngleRule& r : joint) {
      joints.push_back(r.mean);
      joints.push_back(r.jitter);
    }
  }
  h5::WriteVector(g, "joints", PredType::NATIVE_DOUBLE, joints,
                  PredType::IEEE_F64LE);
  std::vector<double> curl;
  for (const auto& c : p.curl) {
    curl.insert(curl.end(),
                {c.min, c.max, c.flexion[0], c.flexion[1], c.flexion[2]});
  }
  h5::WriteVector(g, "curl", PredType::NATIVE_DOUBLE, curl,
                  PredType::IEEE_F64LE);
}

ProtoPose ReadProtoPose(const H5::Group& g) {
  ProtoPose p;
  p.name = h5::ReadString(g, "name");
  p.id = h5::ReadInt(g, "id");
  p.pinch = h5::ReadInt(g, "pinch") != 0;
  const auto joints = h5::ReadVector<double>(
      g, "joints", PredType::NATIVE_DOUBLE, long(p.joints.size()) * 6);
  for (size_t j = 0; j < p.joints.size(); ++j) {
    for (int a = 0; a < 3; ++a) {
      p.joints[j][a] = {joints[j * 6 + a * 2], joints[j * 6 + a * 2 + 1]};
    }
  }
  const auto curl =
      h5::ReadVector<double>(g, "curl", PredType::NATIVE_DOUBLE, 5 * 5);
  for (int d = 0; d < 5; ++d) {
    auto& c = p.curl[d];
    c.min = curl[d * 5];
    c.max = curl[d * 5 + 1];
    c.flexion = {curl[d * 5 + 2], curl[d * 5 + 3], curl[d * 5 + 4]};
  }
  const std::string problem = p.Validate();
  if (!problem.empty()) HT_THROW("proto-pose '", p.name, "': ", problem);
  return p;
}

template <typename Feature, typename Stats>
void WriteJungle(H5::Group& parent, const std::string& name,
                 const Jungle<Feature, Stats>& jungle) {
  H5::Group g = h5::CreateUntimedGroup(parent, name);
  h5::WriteForestTables(g, JungleToTables(jungle, true));
}

template <typename Feature, typename Stats>
Jungle<Feature, Stats> ReadJungle(const H5::Group& parent,
                                  const std::string& name) {
  if (!parent.nameExists(name)) HT_THROW("missing group '", name, "'");
  return JungleFromTables<Feature, Stats>(
      h5::ReadForestTables(parent.openGroup(name), "handtrack.jungle"), name);
}

template <typename Stats>
int StatsWidth(const Jungle<DepthPairFeature, Stats>& j) {
  return Packing<Stats>::Width(j[0].levels[0][0].stats);
}

std::string BinName(int b) {
  char name[16];
  std::snprintf(name, sizeof(name), "bin_%03d", b);
  return name;
}

Layer1Classifier ReadLayer1(const H5::Group& g, int num_bins, int roi_size) {
  const std::string name = h5::ReadString(g, "model");
  const int classes = h5::ReadInt(g, "num_bins");
  const PixelSampling pixels = ReadPixels(g);
  if (classes != num_bins) {
    HT_THROW("layer 1 predicts ", classes, " bins, the file has ", num_bins);
  }
  if (name == "ferns") {
    if (!g.nameExists("ferns")) HT_THROW("missing group 'layer1/ferns'");
    FernEnsemble ferns = FernEnsemble::LoadFrom(g.openGroup("ferns"));
    if (ferns.num_classes() != num_bins ||
        ferns.options().roi_size != roi_size) {
      HT_THROW("layer-1 ferns do not match the bins or the RoI size");
    }
    return Layer1Classifier(std::move(ferns), classes, pixels);
  }
  if (name == "forest") {
    if (!g.nameExists("forest")) HT_THROW("missing group 'layer1/forest'");
    PixelClassForest forest =
        ForestFromTables<DepthPairFeature, ClassHistogram>(
            h5::ReadForestTables(g.openGroup("forest"), "handtrack.forest"),
            "layer1/forest");
    if (int(forest[0].nodes[0].stats.counts.size()) != num_bins) {
      HT_THROW("layer-1 forest does not predict ", num_bins, " bins");
    }
    return Layer1Classifier(std::move(forest), classes, pixels);
  }
  if (name == "jungle") {
    PixelClassJungle jungle =
        ReadJungle<DepthPairFeature, ClassHistogram>(g, "jungle");
    if (StatsWidth(jungle) != num_bins) {
      HT_THROW("layer-1 jungle does not predict ", num_bins, " bins");
    }
    return Layer1Classifier(std::move(jungle), classes, pixels);
  }
  if (name == "cnn") {
    if (!g.nameExists("cnn")) HT_THROW("missing group 'layer1/cnn'");
    ConvNet net = ConvNet::LoadFrom(g.openGroup("cnn"));
    if (net.num_classes() != num_bins || net.roi_size() != roi_size) {
      HT_THROW("layer-1 network does not match the bins or the RoI size");
    }
    return Layer1Classifier(std::move(net), classes, pixels);
  }
  HT_THROW("unknown layer-1 model '", name, "'");
}

json ParseConfig(const std::string& text) {
  if (text.empty()) return json::object();
  json j = json::parse(text, nullptr, false);
  return j.is_object() ? j : json::object();
}

}  // namespace

void ReinitModel::Save(const fs::path& path) const {
  H5::Exception::dontPrint();
  const auto fill = [&](H5::H5File& file) {
    H5::Group root = file.openGroup("/");
    h5::WriteString(root, "format", kReinitFormat);
    h5::WriteInt(root, "version", kReinitVersion);
    h5::WriteString(root, "handtrack_version", Version());
    h5::WriteInt(root, "roi_size", roi_size_);
    h5::WriteDouble(root, "background_depth", z_bg_);
    h5::WriteString(root, "config", config_json_);
    h5::WriteInt(root, "num_bins", bins_.size());
    h5::WriteInt(root, "complete", Complete() ? 1 : 0);
    h5::WriteString(root, "rotation_frame", RotationFrameName(rotation_frame));
    std::vector<double> q;
    for (const auto& b : bins_.bins()) {
      q.insert(q.end(), {b.w(), b.x(), b.y(), b.z()});
    }
    h5::WriteVector(root, "rotation_bins", PredType::NATIVE_DOUBLE, q,
                    PredType::IEEE_F64LE);
    H5::Group protos = h5::CreateUntimedGroup(root, "proto_poses");
    h5::WriteInt(protos, "count", int(proto_poses_.size()));
    for (const ProtoPose& p : proto_poses_) {
      H5::Group g =
          h5::CreateUntimedGroup(protos, "proto_" + std::to_string(p.id));
      WriteProtoPose(g, p);
    }
    if (segmenter) {
      H5::Group g = h5::CreateUntimedGroup(root, "segmenter");
      h5::WriteForestTables(g, ForestToTables(*segmenter, true));
      h5::WriteInt(g, "pixels_per_frame", segmenter_options.pixels_per_frame);
      h5::WriteDouble(g, "feature_radius", segmenter_options.feature_radius);
    }
    if (layer1) {
      H5::Group g = h5::CreateUntimedGroup(root, "layer1");
      h5::WriteString(g, "model", Layer1KindName(layer1->kind()));
      h5::WriteInt(g, "num_bins", layer1->num_bins());
      WritePixels(g, layer1->pixels());
      const Layer1Classifier::Model& model = layer1->model();
      if (const auto* ferns = std::get_if<FernEnsemble>(&model)) {
        H5::Group m = h5::CreateUntimedGroup(g, "ferns");
        ferns->SaveTo(m);
      } else if (const auto* forest = std::get_if<PixelClassForest>(&model)) {
        H5::Group m = h5::CreateUntimedGroup(g, "forest");
        h5::WriteForestTables(m, ForestToTables(*forest, true));
      } else if (const auto* net = std::get_if<ConvNet>(&model)) {
        H5::Group m = h5::CreateUntimedGroup(g, "cnn");
        net->SaveTo(m);
      } else {
        WriteJungle(g, "jungle", std::get<PixelClassJungle>(model));
      }
    }
    H5::Group l2 = h5::CreateUntimedGroup(root, "layer2");
    WritePixels(l2, layer2_pixels);
    h5::WriteInt(l2, "top_bins", sampling.top_bins);
    h5::WriteDouble(l2, "rotation_noise_deg", sampling.rotation_noise_deg);
    h5::WriteDouble(l2, "translation_noise", sampling.translation_noise);
    h5::WriteDouble(l2, "rotation_bandwidth", sampling.rotation_bandwidth);
    h5::WriteDouble(l2, "translation_bandwidth",
                    sampling.translation_bandwidth);
    // Per bin: 0 = not in this file, 1 = trained, 2 = covered but the bin
    // had no training images.
    std::vector<int32_t> covered(bins_.size(), 0);
    for (int b = 0; b < bins_.size(); ++b) {
      if (!layer2_done[b]) continue;
      covered[b] = layer2[b] ? 1 : 2;
      if (!layer2[b]) continue;
      H5::Group g = h5::CreateUntimedGroup(l2, BinName(b));
      h5::WriteInt(g, "num_examples", int(layer2[b]->num_examples));
      WriteJungle(g, "rotation", layer2[b]->rotation);
      WriteJungle(g, "offset", layer2[b]->offset);
      WriteJungle(g, "proto_pose", layer2[b]->proto);
    }
    h5::WriteVector(l2, "covered", PredType::NATIVE_INT32, covered,
                    PredType::STD_I32LE);
  };
  WriteFileAtomically(path, [&](const fs::path& tmp) {
    h5::WriteMemoryFile(tmp, "reinitializer " + path.string(), fill);
  });
}

ReinitModel ReinitModel::Load(const fs::path& path) {
  H5::Exception::dontPrint();
  CheckFileExists(path, "reinitializer model");
  ReinitModel m;
  try {
    CheckHdf5File(path);
    H5::H5File file(path.string(), H5F_ACC_RDONLY);
    H5::Group root = file.openGroup("/");
    const std::string format =
        root.attrExists("format") ? h5::ReadString(root, "format") : "";
    if (format != kReinitFormat) {
      HT_THROW("format is '", format, "', expected ", kReinitFormat);
    }
    const int version = h5::ReadInt(root, "version");
    if (version != kReinitVersion) {
      HT_THROW("unsupported ", kReinitFormat, " version ", version,
               " (this build reads version ", kReinitVersion, ")");
    }
    m.roi_size_ = h5::ReadInt(root, "roi_size");
    m.z_bg_ = float(h5::ReadDouble(root, "background_depth"));
    m.config_json_ = h5::ReadString(root, "config");
    m.rotation_frame =
        ParseRotationFrame(h5::ReadString(root, "rotation_frame"));
    const int num_bins = h5::ReadInt(root, "num_bins");
    if (num_bins < 1 || m.roi_size_ < 2 || m.roi_size_ > 4096 ||
        !(m.z_bg_ > 0) || !std::isfinite(m.z_bg_)) {
      HT_THROW("invalid header");
    }
    const auto q = h5::ReadVector<double>(
        root, "rotation_bins", PredType::NATIVE_DOUBLE, long(num_bins) * 4);
    std::vector<Eigen::Quaterniond> bins;
    for (int b = 0; b < num_bins; ++b) {
      bins.emplace_back(q[b * 4], q[b * 4 + 1], q[b * 4 + 2], q[b * 4 + 3]);
    }
    m.bins_ = RotationBins(bins);
    if (!root.nameExists("proto_poses"))
      HT_THROW("missing group 'proto_poses'");
    H5::Group protos = root.openGroup("proto_poses");
    const int num_protos = h5::ReadInt(protos, "count");
    if (num_protos < 1) HT_THROW("no proto-poses");
    m.proto_poses_.clear();
    for (int p = 0; p < num_protos; ++p) {
      const std::string name = "proto_" + std::to_string(p);
      if (!protos.nameExists(name)) HT_THROW("missing proto-pose ", p);
      m.proto_poses_.push_back(ReadProtoPose(protos.openGroup(name)));
      if (m.proto_poses_.back().id != p)
        HT_THROW("proto-pose ids out of order");
    }
    if (root.nameExists("segmenter")) {
      H5::Group g = root.openGroup("segmenter");
      m.segmenter = ForestFromTables<DepthPairFeature, ClassHistogram>(
          h5::ReadForestTables(g, "handtrack.forest"), "segmenter");
      if ((*m.segmenter)[0].nodes[0].stats.counts.size() != 2) {
        HT_THROW("segmenter: expected 2 classes (arm, hand)");
      }
      m.segmenter_options.pixels_per_frame = h5::ReadInt(g, "pixels_per_frame");
      m.segmenter_options.feature_radius =
          float(h5::ReadDouble(g, "feature_radius"));
    }
    if (root.nameExists("layer1")) {
      m.layer1 = ReadLayer1(root.openGroup("layer1"), num_bins, m.roi_size_);
    }
    m.layer2.assign(num_bins, std::nullopt);
    m.layer2_done.assign(num_bins, false);
    if (!root.nameExists("layer2")) HT_THROW("missing group 'layer2'");
    H5::Group l2 = root.openGroup("layer2");
    m.layer2_pixels = ReadPixels(l2);
    m.sampling.top_bins = h5::ReadInt(l2, "top_bins");
    m.sampling.rotation_noise_deg = h5::ReadDouble(l2, "rotation_noise_deg");
    m.sampling.translation_noise = h5::ReadDouble(l2, "translation_noise");
    m.sampling.rotation_bandwidth = h5::ReadDouble(l2, "rotation_bandwidth");
    m.sampling.translation_bandwidth =
        h5::ReadDouble(l2, "translation_bandwidth");
    const std::string problem = m.sampling.Validate();
    if (!problem.empty()) HT_THROW("sampling options: ", problem);
    const auto covered = h5::ReadVector<int32_t>(
        l2, "covered", PredType::NATIVE_INT32, num_bins);
    for (int b = 0; b < num_bins; ++b) {
      if (covered[b] < 0 || covered[b] > 2) HT_THROW("invalid bin coverage");
      m.layer2_done[b] = covered[b] != 0;
      if (covered[b] != 1) continue;
      const std::string name = BinName(b);
      if (!l2.nameExists(name)) HT_THROW("missing group 'layer2/", name, "'");
      H5::Group g = l2.openGroup(name);
      BinPredictors p;
      p.num_examples = h5::ReadInt(g, "num_examples");
      p.rotation = ReadJungle<DepthPairFeature, QuaternionStats>(g, "rotation");
      p.offset = ReadJungle<DepthPairFeature, VectorStats<3>>(g, "offset");
      p.proto = ReadJungle<DepthPairFeature, ClassHistogram>(g, "proto_pose");
      if (StatsWidth(p.proto) != num_protos) {
        HT_THROW(name, ": proto-pose classifier has ", StatsWidth(p.proto),
                 " classes, the file has ", num_protos, " proto-poses");
      }
      m.layer2[b] = std::move(p);
    }
  } catch (const Error& e) {
    HT_THROW("cannot read reinitializer ", path.string(), ": ", e.what());
  } catch (const H5::Exception& e) {
    HT_THROW("cannot read reinitializer ", path.string(), ": ",
             e.getDetailMsg(), " (truncated or damaged file?)");
  }
  return m;
}

ReinitModel ReinitModel::Merge(const std::vector<ReinitModel>& parts,
                               const std::vector<std::string>& names,
                               bool replace) {
  HT_CHECK(!parts.empty() && parts.size() == names.size(),
           "merge: need named parts");
  ReinitModel out = parts[0];
  out.segmenter.reset();
  out.layer1.reset();
  out.layer2.assign(out.bins_.size(), std::nullopt);
  out.layer2_done.assign(out.bins_.size(), false);
  json config = json::object();
  bool frame_set = false;
  for (size_t k = 0; k < parts.size(); ++k) {
    const ReinitModel& p = parts[k];
    const std::string& name = names[k];
    if (p.bins_.size() != out.bins_.size() || p.roi_size_ != out.roi_size_ ||
        p.z_bg_ != out.z_bg_ ||
        p.proto_poses_.size() != out.proto_poses_.size()) {
      HT_THROW(name,
               ": rotation bins, RoI size, background depth or "
               "proto-poses differ from ",
               names[0]);
    }
    for (int b = 0; b < out.bins_.size(); ++b) {
      if (p.bins_[b].angularDistance(out.bins_[b]) > 1e-9) {
        HT_THROW(name, ": rotation bins differ from ", names[0]);
      }
    }
    for (size_t i = 0; i < p.proto_poses_.size(); ++i) {
      if (p.proto_poses_[i].name != out.proto_poses_[i].name) {
        HT_THROW(name, ": proto-poses differ from ", names[0]);
      }
    }
    const bool predicts = p.layer1 || std::count(p.layer2_done.begin(),
                                                 p.layer2_done.end(), true) > 0;
    if (predicts && !frame_set) {
      out.rotation_frame = p.rotation_frame;
      frame_set = true;
    } else if (predicts && p.rotation_frame != out.rotation_frame) {
      HT_THROW(name, ": rotations in the ", RotationFrameName(p.rotation_frame),
               " frame, an earlier part's in the ",
               RotationFrameName(out.rotation_frame), " frame");
    }
    // Stage configurations: each stage's entry must agree where two parts
    // both have it (the slices of layer 2 share theirs), unless the stage is
    // being replaced.
    const bool has_layer2 =
        std::count(p.layer2_done.begin(), p.layer2_done.end(), true) > 0;
    auto replaces = [&](const std::string& key) {
      return replace &&
             ((key == "segmenter" && p.segmenter) ||
              (key == "layer1" && p.layer1) || (key == "layer2" && has_layer2));
    };
    const json c = ParseConfig(p.config_json_);
    for (auto it = c.begin(); it != c.end(); ++it) {
      if (it.key() == "timings" || it.key() == "peak_memory") {
        // Per stage and slice: seconds, bytes.
        for (auto t = it.value().begin(); t != it.value().end(); ++t) {
          config[it.key()][t.key()] = t.value();
        }
        continue;
      }
      if (config.contains(it.key()) && config[it.key()] != it.value() &&
          !replaces(it.key())) {
        HT_THROW(name, ": its '", it.key(),
                 "' configuration differs from an earlier part's");
      }
      config[it.key()] = it.value();
    }
    if (p.segmenter) {
      if (out.segmenter && !replace) HT_THROW(name, ": a second segmenter");
      out.segmenter = p.segmenter;
      out.segmenter_options = p.segmenter_options;
    }
    if (p.layer1) {
      if (out.layer1 && !replace) HT_THROW(name, ": a second layer 1");
      out.layer1 = p.layer1;
    }
    bool has_bins = false;
    for (int b = 0; b < out.bins_.size(); ++b) {
      if (!p.layer2_done[b]) continue;
      if (out.layer2_done[b] && !replace) {
        HT_THROW(name, ": bin ", b, " is in two parts");
      }
      out.layer2_done[b] = true;
      out.layer2[b] = p.layer2[b];
      has_bins = true;
    }
    if (has_bins) {
      out.layer2_pixels = p.layer2_pixels;
      out.sampling = p.sampling;
    }
  }
  // Layer 1 and layer 2 must see one generator stream: the same generator
  // configuration and seed. Sample i depends only on (seed, i), so such sets
  // differ only in how many samples they hold (the smaller is the larger's
  // first part) and the file name; neither counts, nor "shard": [0, 1] (the
  // whole set; files written before shards were recorded lack the field).
  // A real shard, a different seed or any other setting is another set.
  auto stream = [&](const char* stage) {
    json t = config[stage].value("training_set", json());
    if (!t.is_object()) return t;
    if (t.value("shard", json()) == json::array({0, 1})) t.erase("shard");
    for (const char* key : {"file", "count", "used"}) t.erase(key);
    return t;
  };
  if (config.contains("layer1") && config.contains("layer2") &&
      stream("layer1") != stream("layer2")) {
    HT_THROW(
        "layer 1 and layer 2 were trained on different training sets (not "
        "one generator configuration and seed)");
  }
  out.config_json_ = config.dump();
  return out;
}

}  // namespace handtrack
