#include "handtrack/io/datasets/public_dataset.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <sstream>

#include "handtrack/hand/skeleton.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/depth_io.h"
#include "handtrack/io/json_util.h"
#include "handtrack/io/mat_file.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"
#include "handtrack/util/version.h"

namespace handtrack {
namespace fs = std::filesystem;

namespace {

constexpr int kNyuJoints = 36;

const std::vector<std::string>& NyuJointNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const char* f : {"F1", "F2", "F3", "F4", "TH"}) {
      for (const char* k :
           {"KNU3_A", "KNU3_B", "KNU2_A", "KNU2_B", "KNU1_A", "KNU1_B"}) {
        n.push_back(std::string(f) + "_" + k);
      }
    }
    for (int p = 1; p <= 6; ++p) n.push_back("PALM_" + std::to_string(p));
    return n;
  }();
  return names;
}

const std::vector<std::string>& IcvlJointNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n = {"palm"};
    for (const char* f : {"thumb", "index", "middle", "ring", "little"}) {
      for (const char* k : {"root", "mid", "tip"}) {
        n.push_back(std::string(f) + "_" + k);
      }
    }
    return n;
  }();
  return names;
}

const std::vector<std::string>& MsraJointNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n = {"wrist"};
    for (const char* f : {"index", "middle", "ring", "little", "thumb"}) {
      for (const char* k : {"mcp", "pip", "dip", "tip"}) {
        n.push_back(std::string(f) + "_" + k);
      }
    }
    return n;
  }();
  return names;
}

// BigHand2.2M's order, used by HANDS2017 and FPHA.
const std::vector<std::string>& BigHandJointNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n = {"Wrist"};
    const char* digits = "TIMRP";
    for (int d = 0; d < 5; ++d) n.push_back(std::string(1, digits[d]) + "MCP");
    for (int d = 0; d < 5; ++d) {
      for (const char* k : {"PIP", "DIP", "TIP"}) {
        n.push_back(std::string(1, digits[d]) + k);
      }
    }
    return n;
  }();
  return names;
}

const std::vector<std::string>& HandtrackJointNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (int j : KeypointJoints()) n.push_back(HandJointDefs()[j].name);
    return n;
  }();
  return names;
}

std::string DefaultAnnotationName(DatasetLayout layout) {
  switch (layout) {
    case DatasetLayout::kHandtrack:
      return "ground_truth.jsonl";
    case DatasetLayout::kNyu:
      return "joint_data.mat";
    case DatasetLayout::kIcvl:
      return "labels.txt";
    case DatasetLayout::kMsra:
      return "joint.txt";
    case DatasetLayout::kHands2017:
      return "Training_Annotation.txt";
    case DatasetLayout::kFpha:
      return "skeleton.txt";
  }
  return "";
}

// Files in `dir` whose names start with `prefix` and end with `suffix`, by
// name; names starting with '.' (temporaries) are skipped.
std::vector<fs::path> ListFiles(const fs::path& dir, const std::string& prefix,
                                const std::string& suffix) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.empty() || name.front() == '.') continue;
    if (name.size() < prefix.size() + suffix.size()) continue;
    if (name.compare(0, prefix.size(), prefix) != 0) continue;
    if (name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0)
      continue;
    if (entry.is_regular_file()) files.push_back(entry.path());
  }
  if (ec) HT_THROW("cannot list ", dir.string(), ": ", ec.message());
  std::sort(files.begin(), files.end());
  return files;
}

// Whitespace-separated numbers of one annotation line after `skip` leading
// words; throws naming the file and line unless there are exactly `count`.
std::vector<double> ParseNumbers(const std::string& line, size_t skip,
                                 size_t count, const fs::path& file,
                                 long line_number,
                                 std::vector<std::string>* words = nullptr) {
  std::istringstream in(line);
  std::string word;
  std::vector<double> values;
  size_t k = 0;
  while (in >> word) {
    if (k++ < skip) {
      if (words) words->push_back(word);
      continue;
    }
    char* end = nullptr;
    const double v = std::strtod(word.c_str(), &end);
    if (end == word.c_str() || *end != '\0' || !std::isfinite(v)) {
      HT_THROW(file.string(), ":", line_number, ": '", word,
               "' is not a finite number");
    }
    values.push_back(v);
  }
  if (k < skip || values.size() != count) {
    HT_THROW(file.string(), ":", line_number, ": expected ",
             skip ? "a name and " : "", count, " numbers, found ",
             values.size());
  }
  return values;
}

std::vector<std::string> ReadLines(const fs::path& path) {
  std::istringstream in(ReadTextFile(path));
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(line);
  }
  return lines;
}

bool Blank(const std::string& line) {
  return line.find_first_not_of(" \t") == std::string::npos;
}

// Joints of `count` points from (x, y, z) mm triples, each axis multiplied
// by `sign` (to our convention) and converted to metres.
Eigen::Matrix3Xd PointsFromMm(const std::vector<double>& v, int count,
                              const Eigen::Vector3d& sign) {
  Eigen::Matrix3Xd p(3, count);
  for (int j = 0; j < count; ++j) {
    for (int a = 0; a < 3; ++a) p(a, j) = sign[a] * v[3 * j + a] * 0.001;
  }
  return p;
}

void CheckFrameSize(const fs::path& file, int width, int height,
                    const CameraIntrinsics& camera) {
  if (width != camera.width || height != camera.height) {
    HT_THROW(file.string(), ": frame is ", width, "x", height, " but camera ",
             camera.name, " is ", camera.width, "x", camera.height,
             " (pass the dataset's camera with --camera)");
  }
}

float MmToMetres(double mm, float z_bg) {
  return std::isfinite(mm) && mm > 0 ? float(mm) * 0.001f : z_bg;
}

// Printed so that reading gives the same double back.
std::string Num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string FrameNumber(long i, int digits) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%0*ld", digits, i);
  return buf;
}

}  // namespace

const std::vector<std::string>& DatasetLayoutNames() {
  static const std::vector<std::string> names = {
      "handtrack", "nyu", "icvl", "msra", "hands2017", "fpha"};
  return names;
}

DatasetLayout ParseDatasetLayout(const std::string& name) {
  const auto& names = DatasetLayoutNames();
  for (size_t k = 0; k < names.size(); ++k) {
    if (names[k] == name) return DatasetLayout(k);
  }
  std::string known;
  for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
  HT_THROW("unknown dataset layout '", name, "' (known: ", known, ")");
}

std::string DatasetLayoutName(DatasetLayout layout) {
  return DatasetLayoutNames()[size_t(layout)];
}

std::string DatasetCameraName(DatasetLayout layout) {
  switch (layout) {
    case DatasetLayout::kHandtrack:
      return "";
    case DatasetLayout::kNyu:
      return "nyu_kinect1";
    case DatasetLayout::kIcvl:
      return "icvl";
    case DatasetLayout::kMsra:
      return "msra";
    case DatasetLayout::kHands2017:
      return "hands2017_sr300";
    case DatasetLayout::kFpha:
      return "fpha_sr300";
  }
  return "";
}

CameraIntrinsics DatasetInputCamera(DatasetLayout layout, const fs::path& input,
                                    const std::string& flag) {
  if (layout != DatasetLayout::kHandtrack) {
    return ResolveCamera(flag.empty() ? DatasetCameraName(layout) : flag);
  }
  for (const fs::path& m :
       {input / "manifest.json", input / ".." / ".." / "manifest.json"}) {
    std::error_code ec;
    if (!fs::is_regular_file(m, ec)) continue;
    std::optional<CameraIntrinsics> stored;
    try {
      const nlohmann::json j = nlohmann::json::parse(ReadTextFile(m));
      if (j.contains("camera")) stored = CameraFromJson(j.at("camera"), m);
    } catch (const nlohmann::json::exception& e) {
      HT_THROW(m.string(), ": ", e.what());
    }
    if (!stored) continue;
    if (flag.empty()) return *stored;
    const CameraIntrinsics given = ResolveCamera(flag);
    if (!SameIntrinsics(given, *stored)) {
      HT_THROW("--camera ", given.name, " differs from the camera ",
               stored->name, " of ", m.string());
    }
    return given;
  }
  return ResolveCamera(flag.empty() ? "kinect_v2" : flag);
}

const std::vector<std::string>& DatasetJointNames(DatasetLayout layout) {
  switch (layout) {
    case DatasetLayout::kNyu:
      return NyuJointNames();
    case DatasetLayout::kIcvl:
      return IcvlJointNames();
    case DatasetLayout::kMsra:
      return MsraJointNames();
    case DatasetLayout::kHands2017:
    case DatasetLayout::kFpha:
      return BigHandJointNames();
    case DatasetLayout::kHandtrack:
      break;
  }
  return HandtrackJointNames();
}

// ---------------------------------------------------------------------------
// Reading

struct DatasetReader::Impl {
  DatasetLayout layout = DatasetLayout::kHandtrack;
  fs::path input, annotations;
  CameraIntrinsics camera;
  DatasetReadOptions options;
  std::vector<fs::path> files;
  std::vector<std::string> names;        // ICVL: the label paths, no extension
  std::vector<Eigen::Matrix3Xd> joints;  // empty: none
  std::string convention = "handtrack";
};

DatasetReader::DatasetReader(std::unique_ptr<Impl> impl)
    : impl_(std::move(impl)) {}
DatasetReader::DatasetReader(DatasetReader&&) noexcept = default;
DatasetReader& DatasetReader::operator=(DatasetReader&&) noexcept = default;
DatasetReader::~DatasetReader() = default;

namespace {

fs::path AnnotationPath(const DatasetReader::Impl& r, bool required) {
  fs::path path = r.options.annotations;
  if (!path.empty()) {
    CheckFileExists(path, "annotation file");
    return path;
  }
  path = r.input / DefaultAnnotationName(r.layout);
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) return path;
  if (required) {
    HT_THROW(r.input.string(), ": no ", DefaultAnnotationName(r.layout),
             " (pass the annotation file with --gt)");
  }
  return {};
}

void CheckJointCount(const DatasetReader::Impl& r, size_t frames) {
  if (!r.joints.empty() && r.joints.size() != frames) {
    HT_THROW(r.annotations.string(), ": ", r.joints.size(),
             " annotated frames but ", frames, " frames in ", r.input.string());
  }
}

void OpenHandtrack(DatasetReader::Impl* r) {
  fs::path frames_dir = r->input / "depth";
  std::error_code ec;
  if (!fs::is_directory(frames_dir, ec)) frames_dir = r->input / "frames";
  if (!fs::is_directory(frames_dir, ec)) {
    HT_THROW(r->input.string(),
             ": not a sequence folder (no depth/ or frames/ subfolder)");
  }
  r->files = ListFiles(frames_dir, "", ".png");
  r->annotations = AnnotationPath(*r, false);
  if (r->annotations.empty()) return;
  const std::vector<std::string> lines = ReadLines(r->annotations);
  for (size_t k = 0; k < lines.size(); ++k) {
    if (Blank(lines[k])) continue;
    try {
      const nlohmann::json j = nlohmann::json::parse(lines[k]);
      const long frame = IntegerFromJson(j.at("frame"), "frame", 0, 1L << 40);
      if (frame != long(r->joints.size())) {
        HT_THROW("frame ", frame, " where frame ", r->joints.size(),
                 " was due");
      }
      const std::string convention = j.contains("convention")
                                         ? j.at("convention").get<std::string>()
                                         : std::string("handtrack");
      if (r->joints.empty()) {
        ParseDatasetLayout(convention);  // a known convention
        r->convention = convention;
      } else if (convention != r->convention) {
        HT_THROW("convention '", convention, "' after '", r->convention, "'");
      }
      r->joints.push_back(PointsFromJson(j.at("joints"), "joints"));
      const size_t expected =
          DatasetJointNames(ParseDatasetLayout(r->convention)).size();
      if (size_t(r->joints.back().cols()) != expected) {
        HT_THROW(r->joints.back().cols(), " joints, expected ", expected, " (",
                 r->convention, ")");
      }
    } catch (const std::exception& e) {
      HT_THROW(r->annotations.string(), ":", k + 1, ": ", e.what());
    }
  }
  CheckJointCount(*r, r->files.size());
}

void OpenNyu(DatasetReader::Impl* r) {
  const int k = r->options.nyu_kinect;
  HT_CHECK(k >= 1 && k <= 3, "NYU kinect must be 1, 2 or 3, got ", k);
  r->files = ListFiles(r->input, "depth_" + std::to_string(k) + "_", ".png");
  r->annotations = AnnotationPath(*r, false);
  if (r->annotations.empty()) return;
  const auto vars = ReadMatFile(r->annotations, {"joint_xyz"});
  auto it = vars.find("joint_xyz");
  if (it == vars.end()) {
    HT_THROW(r->annotations.string(), ": has no variable joint_xyz");
  }
  const MatVariable& xyz = it->second;
  if (xyz.kind != MatVariable::Kind::kNumeric || xyz.dims.size() != 4 ||
      xyz.dims[2] != kNyuJoints || xyz.dims[3] != 3 || xyz.dims[0] < k) {
    std::string dims;
    for (long d : xyz.dims)
      dims += (dims.empty() ? "" : "x") + std::to_string(d);
    HT_THROW(r->annotations.string(), ": joint_xyz is ", dims,
             ", expected kinects x frames x 36 x 3 with kinect ", k);
  }
  // Frame depth_K_NNNNNNN is row NNNNNNN - 1.
  for (const fs::path& file : r->files) {
    const std::string stem = file.stem().string();
    const std::string digits = stem.substr(stem.rfind('_') + 1);
    char* end = nullptr;
    const long n = std::strtol(digits.c_str(), &end, 10) - 1;
    if (digits.empty() || *end != '\0' || n < 0 || n >= xyz.dims[1]) {
      HT_THROW(file.string(), ": no row of joint_xyz in ",
               r->annotations.string(), " for this frame (", xyz.dims[1],
               " rows)");
    }
    Eigen::Matrix3Xd p(3, kNyuJoints);
    for (int j = 0; j < kNyuJoints; ++j) {
      for (int a = 0; a < 3; ++a) {
        const double v = xyz.at({k - 1, n, j, a});
        if (!std::isfinite(v)) {
          HT_THROW(r->annotations.string(), ": joint_xyz of frame ", n + 1,
                   " is not finite");
        }
        p(a, j) = (a == 1 ? -v : v) * 0.001;  // y up in the file
      }
    }
    r->joints.push_back(p);
  }
}

void OpenIcvl(DatasetReader::Impl* r) {
  r->annotations = AnnotationPath(*r, true);
  const fs::path base = fs::is_directory(r->annotations.parent_path() / "Depth")
                            ? r->annotations.parent_path() / "Depth"
                            : r->annotations.parent_path();
  const std::vector<std::string> lines = ReadLines(r->annotations);
  const CameraIntrinsics& c = r->camera;
  for (size_t k = 0; k < lines.size(); ++k) {
    if (Blank(lines[k])) continue;
    std::vector<std::string> words;
    const std::vector<double> v =
        ParseNumbers(lines[k], 1, 16 * 3, r->annotations, long(k) + 1, &words);
    r->files.push_back(base / words[0]);
    r->names.push_back(fs::path(words[0]).replace_extension().generic_string());
    Eigen::Matrix3Xd p(3, 16);
    for (int j = 0; j < 16; ++j) {
      p.col(j) = c.BackProject(v[3 * j], v[3 * j + 1], v[3 * j + 2] * 0.001);
    }
    r->joints.push_back(p);
  }
  if (r->files.empty()) HT_THROW(r->annotations.string(), ": no frames");
}

void OpenMsra(DatasetReader::Impl* r) {
  r->files = ListFiles(r->input, "", "_depth.bin");
  r->annotations = AnnotationPath(*r, false);
  if (r->annotations.empty()) return;
  const std::vector<std::string> lines = ReadLines(r->annotations);
  size_t k = 0;
  while (k < lines.size() && Blank(lines[k])) ++k;
  if (k == lines.size()) HT_THROW(r->annotations.string(), ": empty");
  const std::vector<double> n =
      ParseNumbers(lines[k], 0, 1, r->annotations, long(k) + 1);
  if (n[0] < 0 || n[0] != std::floor(n[0]) || n[0] > double(lines.size())) {
    HT_THROW(r->annotations.string(), ":", k + 1,
             ": the first line must be the frame count (got ", lines[k], ")");
  }
  const long count = long(n[0]);
  for (++k; k < lines.size(); ++k) {
    if (Blank(lines[k])) continue;
    const std::vector<double> v =
        ParseNumbers(lines[k], 0, 21 * 3, r->annotations, long(k) + 1);
    r->joints.push_back(PointsFromMm(v, 21, {1, -1, -1}));  // y up, z < 0
  }
  if (long(r->joints.size()) != count) {
    HT_THROW(r->annotations.string(), ": says ", count, " frames but holds ",
             r->joints.size(), " joint lines");
  }
  CheckJointCount(*r, r->files.size());
}

// HANDS2017 (a name per line) and FPHA (a frame index per line).
void OpenBigHand(DatasetReader::Impl* r) {
  const bool hands = r->layout == DatasetLayout::kHands2017;
  const fs::path frames_dir = r->input / (hands ? "images" : "depth");
  std::error_code ec;
  if (!fs::is_directory(frames_dir, ec)) {
    HT_THROW(r->input.string(), ": has no ", hands ? "images/" : "depth/",
             " folder");
  }
  r->annotations = AnnotationPath(*r, false);
  if (r->annotations.empty()) {
    r->files = ListFiles(frames_dir, hands ? "image_D" : "depth_", ".png");
    return;
  }
  const std::vector<std::string> lines = ReadLines(r->annotations);
  for (size_t k = 0; k < lines.size(); ++k) {
    if (Blank(lines[k])) continue;
    std::vector<std::string> words;
    const std::vector<double> v =
        ParseNumbers(lines[k], hands ? 1 : 0, hands ? 63 : 64, r->annotations,
                     long(k) + 1, &words);
    if (hands) {
      r->files.push_back(frames_dir / words[0]);
      r->joints.push_back(PointsFromMm(v, 21, {1, 1, 1}));
    } else {
      if (v[0] != double(r->joints.size())) {
        HT_THROW(r->annotations.string(), ":", k + 1, ": frame ", v[0],
                 " where frame ", r->joints.size(), " was due");
      }
      r->files.push_back(frames_dir /
                         ("depth_" + FrameNumber(long(v[0]), 4) + ".png"));
      r->joints.push_back(PointsFromMm(
          std::vector<double>(v.begin() + 1, v.end()), 21, {1, 1, 1}));
    }
  }
}

}  // namespace

DatasetReader DatasetReader::Open(DatasetLayout layout, const fs::path& input,
                                  const CameraIntrinsics& camera,
                                  const DatasetReadOptions& options) {
  auto r = std::make_unique<Impl>();
  r->layout = layout;
  r->input = input;
  r->camera = camera;
  r->options = options;
  std::error_code ec;
  if (!fs::exists(input, ec)) HT_THROW("input not found: ", input.string());
  if (!fs::is_directory(input, ec)) {
    HT_THROW(input.string(), ": a ", DatasetLayoutName(layout),
             " input must be a folder");
  }
  const std::string problem = camera.Validate();
  if (!problem.empty()) HT_THROW("camera ", camera.name, ": ", problem);
  switch (layout) {
    case DatasetLayout::kHandtrack:
      OpenHandtrack(r.get());
      break;
    case DatasetLayout::kNyu:
      OpenNyu(r.get());
      break;
    case DatasetLayout::kIcvl:
      OpenIcvl(r.get());
      break;
    case DatasetLayout::kMsra:
      OpenMsra(r.get());
      break;
    case DatasetLayout::kHands2017:
    case DatasetLayout::kFpha:
      OpenBigHand(r.get());
      break;
  }
  if (r->files.empty()) {
    HT_THROW(input.string(), ": no frames in the ", DatasetLayoutName(layout),
             " layout (docs/datasets.md)");
  }
  return DatasetReader(std::move(r));
}

DatasetLayout DatasetReader::layout() const { return impl_->layout; }
long DatasetReader::size() const { return long(impl_->files.size()); }

const fs::path& DatasetReader::FramePath(long i) const {
  HT_CHECK(i >= 0 && i < size(), impl_->input.string(), ": frame ", i,
           " out of range [0, ", size(), ")");
  return impl_->files[size_t(i)];
}

std::string DatasetReader::Name(long i) const {
  const fs::path& file = FramePath(i);
  if (impl_->layout != DatasetLayout::kIcvl) return file.stem().string();
  // ICVL's label paths span sequence folders: the id keeps them.
  std::string id = impl_->names[size_t(i)];
  std::replace(id.begin(), id.end(), '/', '_');
  return id;
}

DepthImage DatasetReader::Read(long i) const {
  const fs::path& file = FramePath(i);
  const float z_bg = impl_->options.z_bg;
  const CameraIntrinsics& camera = impl_->camera;
  DepthImage depth;
  if (impl_->layout == DatasetLayout::kMsra) {
    CheckFileExists(file, "frame");
    std::error_code ec;
    const uintmax_t file_size = fs::file_size(file, ec);
    if (ec) HT_THROW("cannot read ", file.string(), ": ", ec.message());
    if (file_size < 24) {
      HT_THROW(file.string(), ": truncated header (", file_size,
               " bytes, expected 24: width height left top right bottom)");
    }
    uint32_t h[6];
    {
      std::ifstream in(file, std::ios::binary);
      if (!in.read(reinterpret_cast<char*>(h), sizeof h)) {
        HT_THROW("cannot read ", file.string());
      }
    }
    if (h[0] != uint32_t(camera.width) || h[1] != uint32_t(camera.height)) {
      HT_THROW(file.string(), ": frame is ", h[0], "x", h[1], " but camera ",
               camera.name, " is ", camera.width, "x", camera.height,
               " (pass the dataset's camera with --camera)");
    }
    const uint32_t left = h[2], top = h[3], right = h[4], bottom = h[5];
    if (left > right || top > bottom || right > h[0] || bottom > h[1]) {
      HT_THROW(file.string(), ": bounding box [", left, ", ", right, ") x [",
               top, ", ", bottom, ") is not inside the ", h[0], "x", h[1],
               " image");
    }
    const size_t w = right - left, n = w * (bottom - top);
    if (file_size != 24 + 4 * n) {
      HT_THROW(file.string(), ": ", file_size - 24,
               " bytes of depth where the ", w, "x", bottom - top,
               " box needs ", 4 * n,
               file_size < 24 + 4 * n ? " (truncated file?)"
                                      : " (not an MSRA depth frame?)");
    }
    const std::string bytes = ReadTextFile(file);
    if (bytes.size() != file_size) {
      HT_THROW(file.string(), ": changed while being read");
    }
    depth = DepthImage(camera.width, camera.height, z_bg);
    for (size_t k = 0; k < n; ++k) {
      float mm = 0;
      std::memcpy(&mm, bytes.data() + 24 + 4 * k, 4);
      depth(int(left + k % w), int(top + k / w)) = MmToMetres(mm, z_bg);
    }
    return depth;
  }
  if (impl_->layout == DatasetLayout::kNyu) {
    CheckFileExists(file, "frame");
    const cv::Mat rgb = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
    if (rgb.empty()) HT_THROW(file.string(), ": cannot read the PNG");
    if (rgb.type() != CV_8UC3) {
      HT_THROW(file.string(),
               ": an NYU depth frame must be an 8-bit RGB PNG (depth in G "
               "and B)");
    }
    CheckFrameSize(file, rgb.cols, rgb.rows, camera);
    depth = DepthImage(rgb.cols, rgb.rows);
    for (int y = 0; y < rgb.rows; ++y) {
      for (int x = 0; x < rgb.cols; ++x) {
        const cv::Vec3b bgr = rgb.at<cv::Vec3b>(y, x);  // OpenCV: B, G, R
        depth(x, y) = MmToMetres((int(bgr[1]) << 8) | bgr[0], z_bg);
      }
    }
    return depth;
  }
  depth = ReadDepthPng16(file, z_bg);
  CheckFrameSize(file, depth.width(), depth.height(), camera);
  return depth;
}

bool DatasetReader::has_joints() const { return !impl_->joints.empty(); }

const Eigen::Matrix3Xd& DatasetReader::Joints(long i) const {
  HT_CHECK(has_joints(), impl_->input.string(), ": has no annotations");
  FramePath(i);  // range check
  return impl_->joints[size_t(i)];
}

const fs::path& DatasetReader::annotations() const {
  return impl_->annotations;
}
const std::string& DatasetReader::convention() const {
  return impl_->convention;
}

// ---------------------------------------------------------------------------
// Writing

struct DatasetWriter::Impl {
  DatasetLayout layout;
  fs::path dir;
  CameraIntrinsics camera;
  float z_bg = 10.0f;
  std::string convention;
  long frames = 0;
  bool with_joints = false, closed = false;
  std::string text;                      // the annotation file
  std::vector<Eigen::Matrix3Xd> joints;  // NYU: written at Close()
};

DatasetWriter::DatasetWriter(DatasetLayout layout, const fs::path& dir,
                             const CameraIntrinsics& camera, float z_bg,
                             const std::string& convention)
    : impl_(std::make_unique<Impl>()) {
  impl_->layout = layout;
  impl_->dir = dir;
  impl_->camera = camera;
  impl_->z_bg = z_bg;
  impl_->convention = convention;
  ParseDatasetLayout(convention);
  HT_CHECK(layout == DatasetLayout::kHandtrack || convention == "handtrack",
           "a joint convention is kept only in our own layout");
  const char* sub = nullptr;
  switch (layout) {
    case DatasetLayout::kHandtrack:
    case DatasetLayout::kFpha:
      sub = "depth";
      break;
    case DatasetLayout::kIcvl:
      sub = "Depth";
      break;
    case DatasetLayout::kHands2017:
      sub = "images";
      break;
    default:
      break;
  }
  std::error_code ec;
  fs::create_directories(sub ? dir / sub : dir, ec);
  if (ec) HT_THROW("cannot create ", dir.string(), ": ", ec.message());
}

DatasetWriter::DatasetWriter(DatasetWriter&&) noexcept = default;
DatasetWriter::~DatasetWriter() = default;

void DatasetWriter::Add(const DepthImage& depth,
                        const Eigen::Matrix3Xd& joints) {
  Impl& w = *impl_;
  HT_CHECK(!w.closed, "DatasetWriter: Add after Close");
  HT_CHECK(depth.width() == w.camera.width && depth.height() == w.camera.height,
           w.dir.string(), ": frame ", w.frames, " is ", depth.width(), "x",
           depth.height(), " but the writer's camera ", w.camera.name, " is ",
           w.camera.width, "x", w.camera.height);
  const bool has = joints.cols() > 0;
  if (w.frames == 0) w.with_joints = has;
  HT_CHECK(has == w.with_joints, w.dir.string(), ": frame ", w.frames,
           has ? " has joints but the first frame had none"
               : " has no joints but the first frame had");
  const DatasetLayout jl = w.layout == DatasetLayout::kHandtrack
                               ? ParseDatasetLayout(w.convention)
                               : w.layout;
  const long expected = long(DatasetJointNames(jl).size());
  HT_CHECK(!has || joints.cols() == expected, w.dir.string(), ": frame ",
           w.frames, " has ", joints.cols(), " joints, the ",
           DatasetLayoutName(jl), " convention ", expected);
  HT_CHECK(has || (w.layout != DatasetLayout::kIcvl &&
                   w.layout != DatasetLayout::kMsra),
           "the ", DatasetLayoutName(w.layout),
           " layout needs joints with every frame");
  HT_CHECK(!has || joints.allFinite(), w.dir.string(), ": frame ", w.frames,
           " has non-finite joints");
  const long i = w.frames++;
  const CameraIntrinsics& c = w.camera;
  auto mm = [&](const Eigen::Matrix3Xd& p, const Eigen::Vector3d& sign) {
    std::string s;
    for (int j = 0; j < p.cols(); ++j) {
      for (int a = 0; a < 3; ++a) s += " " + Num(sign[a] * p(a, j) * 1000.0);
    }
    return s;
  };
  switch (w.layout) {
    case DatasetLayout::kHandtrack: {
      WriteDepthPng16(w.dir / "depth" / (FrameNumber(i, 6) + ".png"), depth,
                      w.z_bg);
      if (has) {
        nlohmann::ordered_json line = {{"frame", i}};
        if (w.convention != "handtrack") line["convention"] = w.convention;
        nlohmann::json points = nlohmann::json::array();
        for (int j = 0; j < joints.cols(); ++j) {
          points.push_back({joints(0, j), joints(1, j), joints(2, j)});
        }
        line["joints"] = points;
        w.text += line.dump() + "\n";
      }
      break;
    }
    case DatasetLayout::kNyu: {
      std::vector<uint8_t> rgb(size_t(depth.width()) * depth.height() * 3, 0);
      for (int y = 0; y < depth.height(); ++y) {
        for (int x = 0; x < depth.width(); ++x) {
          const uint16_t v = DepthToMillimetres(depth(x, y), w.z_bg);
          uint8_t* px = &rgb[3 * (size_t(y) * depth.width() + x)];
          px[1] = uint8_t(v >> 8);   // G
          px[2] = uint8_t(v & 255);  // B
        }
      }
      WriteRgbPng(w.dir / ("depth_1_" + FrameNumber(i + 1, 7) + ".png"),
                  depth.width(), depth.height(), rgb);
      if (has) w.joints.push_back(joints);
      break;
    }
    case DatasetLayout::kIcvl: {
      const std::string name = "image_" + FrameNumber(i, 4) + ".png";
      WriteDepthPng16(w.dir / "Depth" / name, depth, w.z_bg);
      w.text += name;
      for (int j = 0; j < joints.cols(); ++j) {
        const Eigen::Vector2d uv = c.Project(joints.col(j));
        w.text += " " + Num(uv.x()) + " " + Num(uv.y()) + " " +
                  Num(joints(2, j) * 1000.0);
      }
      w.text += "\n";
      break;
    }
    case DatasetLayout::kMsra: {
      // The box of the valid pixels ([left, right) x [top, bottom)).
      int left = depth.width(), top = depth.height(), right = 0, bottom = 0;
      for (int y = 0; y < depth.height(); ++y) {
        for (int x = 0; x < depth.width(); ++x) {
          if (DepthToMillimetres(depth(x, y), w.z_bg) == 0) continue;
          left = std::min(left, x), right = std::max(right, x + 1);
          top = std::min(top, y), bottom = std::max(bottom, y + 1);
        }
      }
      if (right == 0) left = top = 0;
      const uint32_t h[6] = {uint32_t(depth.width()), uint32_t(depth.height()),
                             uint32_t(left),          uint32_t(top),
                             uint32_t(right),         uint32_t(bottom)};
      std::string bytes(reinterpret_cast<const char*>(h), sizeof h);
      for (int y = top; y < bottom; ++y) {
        for (int x = left; x < right; ++x) {
          // Whole millimetres, as the sensor gave them.
          const float v = float(DepthToMillimetres(depth(x, y), w.z_bg));
          bytes.append(reinterpret_cast<const char*>(&v), 4);
        }
      }
      const fs::path file = w.dir / (FrameNumber(i, 6) + "_depth.bin");
      WriteWholeFile(file, bytes);
      w.text += mm(joints, {1, -1, -1}).substr(1) + "\n";
      break;
    }
    case DatasetLayout::kHands2017: {
      const std::string name = "image_D" + FrameNumber(i + 1, 8) + ".png";
      WriteDepthPng16(w.dir / "images" / name, depth, w.z_bg);
      if (has) w.text += name + mm(joints, {1, 1, 1}) + "\n";
      break;
    }
    case DatasetLayout::kFpha: {
      WriteDepthPng16(w.dir / "depth" / ("depth_" + FrameNumber(i, 4) + ".png"),
                      depth, w.z_bg);
      if (has) w.text += std::to_string(i) + mm(joints, {1, 1, 1}) + "\n";
      break;
    }
  }
}

void DatasetWriter::Close() {
  Impl& w = *impl_;
  HT_CHECK(!w.closed, "DatasetWriter: Close twice");
  w.closed = true;
  if (w.layout == DatasetLayout::kHandtrack) {
    // The camera, for DatasetInputCamera (and people).
    const nlohmann::ordered_json manifest = {
        {"format", "handtrack.sequence"},
        {"version", 1},
        {"frames", w.frames},
        {"camera", CameraJson(w.camera)},
        {"joints", w.with_joints ? w.convention : std::string()},
        {"handtrack_version", Version()}};
    WriteWholeFile(w.dir / "manifest.json", manifest.dump(2) + "\n");
  }
  if (!w.with_joints) return;
  const fs::path file = w.dir / DefaultAnnotationName(w.layout);
  if (w.layout == DatasetLayout::kMsra) {
    w.text = std::to_string(w.frames) + "\n" + w.text;
  }
  if (w.layout != DatasetLayout::kNyu) {
    WriteWholeFile(file, w.text);
    return;
  }
  // joint_xyz and joint_uvd: [1 kinect, N, 36, 3], column-major.
  const long n = long(w.joints.size());
  MatVariable xyz, uvd, names;
  xyz.name = "joint_xyz";
  uvd.name = "joint_uvd";
  xyz.dims = uvd.dims = {1, n, kNyuJoints, 3};
  xyz.data.resize(size_t(n) * kNyuJoints * 3);
  uvd.data.resize(xyz.data.size());
  for (long f = 0; f < n; ++f) {
    for (int j = 0; j < kNyuJoints; ++j) {
      const Eigen::Vector3d p = w.joints[size_t(f)].col(j);
      const Eigen::Vector2d uv = w.camera.Project(p);
      const double x[3] = {p.x() * 1000, -p.y() * 1000, p.z() * 1000};
      const double u[3] = {uv.x(), uv.y(), p.z() * 1000};
      for (int a = 0; a < 3; ++a) {
        const size_t k = size_t(f + n * (j + kNyuJoints * a));
        xyz.data[k] = x[a];
        uvd.data[k] = u[a];
      }
    }
  }
  names.name = "joint_names";
  names.kind = MatVariable::Kind::kCell;
  names.dims = {1, kNyuJoints};
  for (const std::string& s : NyuJointNames()) {
    MatVariable c;
    c.kind = MatVariable::Kind::kChar;
    c.dims = {1, long(s.size())};
    c.text = s;
    names.cells.push_back(c);
  }
  WriteMatFile(file, {names, uvd, xyz});
}

}  // namespace handtrack
