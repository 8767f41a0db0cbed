#include "handtrack/io/frame_source.h"

#include <H5Cpp.h>

#include <algorithm>
#include <cstdint>

#include "handtrack/io/depth_io.h"
#include "handtrack/util/error.h"
#include "handtrack/util/h5_limits.h"
#include "handtrack/util/hdf5_check.h"

namespace handtrack {
namespace fs = std::filesystem;

namespace {

bool IsDepthImage(const fs::path& path) {
  const std::string ext = path.extension().string();
  return ext == ".png" || ext == ".exr";
}

bool IsHdf5(const fs::path& path) {
  const std::string ext = path.extension().string();
  return ext == ".h5" || ext == ".hdf5";
}

// Depth images directly in `dir`, by file name.
std::vector<fs::path> ListDepthImages(const fs::path& dir) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const fs::path& p = entry.path();
    if (p.filename().string().front() == '.') continue;
    if (entry.is_regular_file() && IsDepthImage(p)) files.push_back(p);
  }
  if (ec) HT_THROW("cannot list frames in ", dir.string(), ": ", ec.message());
  std::sort(files.begin(), files.end(),
            [](const fs::path& a, const fs::path& b) {
              return a.filename() < b.filename();
            });
  return files;
}

std::optional<CameraIntrinsics> ReadCameraAttributes(const H5::Group& root) {
  for (const char* name : {"camera_width", "camera_height", "camera_fx",
                           "camera_fy", "camera_cx", "camera_cy"}) {
    if (!root.attrExists(name)) return std::nullopt;
  }
  CameraIntrinsics camera;
  auto read_int = [&](const char* name) {
    int32_t v = 0;
    root.openAttribute(name).read(H5::PredType::NATIVE_INT32, &v);
    return int(v);
  };
  auto read_double = [&](const char* name, double fallback) {
    if (!root.attrExists(name)) return fallback;
    double v = 0;
    root.openAttribute(name).read(H5::PredType::NATIVE_DOUBLE, &v);
    return v;
  };
  if (root.attrExists("camera_name")) {
    H5::Attribute a = root.openAttribute("camera_name");
    a.read(a.getStrType(), camera.name);
  }
  camera.width = read_int("camera_width");
  camera.height = read_int("camera_height");
  camera.fx = read_double("camera_fx", camera.fx);
  camera.fy = read_double("camera_fy", camera.fy);
  camera.cx = read_double("camera_cx", camera.cx);
  camera.cy = read_double("camera_cy", camera.cy);
  camera.min_depth = read_double("camera_min_depth", camera.min_depth);
  camera.max_depth = read_double("camera_max_depth", camera.max_depth);
  return camera;
}

}  // namespace

struct FrameSource::Impl {
  Kind kind = Kind::kFolder;
  fs::path path, frames_path;
  float z_bg = 10.0f;
  std::vector<fs::path> files;  // folders and single images
  // HDF5 files.
  H5::H5File file;
  H5::DataSet frame_depth;
  long count = 0;
  int width = 0, height = 0;
  std::optional<CameraIntrinsics> camera;
};

FrameSource::FrameSource(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
FrameSource::FrameSource(FrameSource&&) noexcept = default;
FrameSource& FrameSource::operator=(FrameSource&&) noexcept = default;
FrameSource::~FrameSource() = default;

FrameSource FrameSource::Open(const fs::path& path, float z_bg) {
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->frames_path = path;
  impl->z_bg = z_bg;
  std::error_code ec;
  if (!fs::exists(path, ec)) HT_THROW("input not found: ", path.string());

  if (fs::is_directory(path, ec)) {
    impl->kind = Kind::kFolder;
    impl->files = ListDepthImages(path);
    for (const char* sub : {"depth", "frames"}) {
      if (impl->files.empty() && fs::is_directory(path / sub, ec)) {
        impl->frames_path = path / sub;
        impl->files = ListDepthImages(impl->frames_path);
      }
    }
    if (impl->files.empty()) {
      HT_THROW("no depth images (.png, .exr) in ", impl->frames_path.string());
    }
    impl->count = long(impl->files.size());
    return FrameSource(std::move(impl));
  }

  if (IsDepthImage(path)) {
    impl->kind = Kind::kImage;
    impl->files = {path};
    impl->count = 1;
    return FrameSource(std::move(impl));
  }

  if (!IsHdf5(path)) {
    HT_THROW("unsupported input ", path.string(),
             " (expected a folder of .png / .exr frames, an .h5 file or a "
             "single .png / .exr)");
  }
  impl->kind = Kind::kHdf5;
  H5::Exception::dontPrint();
  try {
    CheckHdf5File(path);
    impl->file = H5::H5File(path.string(), H5F_ACC_RDONLY);
    if (!impl->file.nameExists("frame_depth")) {
      HT_THROW(
          "has no frame_depth dataset (make full frames with "
          "handtrack-generate --full-frames)");
    }
    impl->frame_depth = impl->file.openDataSet("frame_depth");
    H5::DataSpace space = impl->frame_depth.getSpace();
    if (space.getSimpleExtentNdims() != 3 ||
        impl->frame_depth.getTypeClass() != H5T_INTEGER) {
      HT_THROW(
          "frame_depth must be an (N, H, W) integer dataset (millimetres)");
    }
    hsize_t dims[3] = {0, 0, 0};
    space.getSimpleExtentDims(dims);
    const std::string bad =
        CheckImageSize(long(std::min<hsize_t>(dims[2], kMaxImagePixels + 1)),
                       long(std::min<hsize_t>(dims[1], kMaxImagePixels + 1)));
    if (!bad.empty()) HT_THROW("frame_depth: ", bad);
    h5limits::CheckStored(impl->frame_depth, "frame_depth",
                          impl->frame_depth.getDataType().getSize());
    impl->count = long(dims[0]);
    impl->height = int(dims[1]);
    impl->width = int(dims[2]);
    impl->camera = ReadCameraAttributes(impl->file.openGroup("/"));
    if (impl->camera) {
      const std::string problem = impl->camera->Validate();
      if (!problem.empty()) HT_THROW("camera attributes: ", problem);
    }
    if (impl->camera && (impl->camera->width != impl->width ||
                         impl->camera->height != impl->height)) {
      HT_THROW("frame_depth holds ", impl->width, "x", impl->height,
               " frames but the camera attributes say ", impl->camera->width,
               "x", impl->camera->height);
    }
  } catch (const Error& e) {
    HT_THROW(path.string(), ": ", e.what());
  } catch (const H5::Exception& e) {
    HT_THROW("cannot read ", path.string(), ": ", e.getDetailMsg(),
             " (truncated or damaged file?)");
  }
  if (impl->count == 0)
    HT_THROW(path.string(), ": frame_depth holds no frames");
  return FrameSource(std::move(impl));
}

long FrameSource::size() const { return impl_->count; }

DepthImage FrameSource::Read(long i) const {
  HT_CHECK(i >= 0 && i < impl_->count, impl_->path.string(), ": frame ", i,
           " out of range [0, ", impl_->count, ")");
  if (impl_->kind != Kind::kHdf5) {
    return ReadDepthImage(impl_->files[size_t(i)], impl_->z_bg);
  }
  DepthImage depth(impl_->width, impl_->height);
  std::vector<uint16_t> mm(depth.size());
  try {
    H5::DataSpace file_space = impl_->frame_depth.getSpace();
    const hsize_t start[3] = {hsize_t(i), 0, 0};
    const hsize_t count[3] = {1, hsize_t(impl_->height), hsize_t(impl_->width)};
    file_space.selectHyperslab(H5S_SELECT_SET, count, start);
    const H5::DataSpace memory(3, count);
    impl_->frame_depth.read(mm.data(), H5::PredType::NATIVE_UINT16, memory,
                            file_space);
  } catch (const H5::Exception& e) {
    HT_THROW("cannot read frame ", i, " of ", impl_->path.string(), ": ",
             e.getDetailMsg(), " (truncated or damaged file?)");
  }
  for (size_t k = 0; k < mm.size(); ++k) {
    depth.data()[k] = mm[k] ? mm[k] * 0.001f : impl_->z_bg;
  }
  return depth;
}

std::string FrameSource::Name(long i) const {
  HT_CHECK(i >= 0 && i < impl_->count, impl_->path.string(), ": frame ", i,
           " out of range [0, ", impl_->count, ")");
  if (impl_->kind == Kind::kHdf5) return std::to_string(i);
  return impl_->files[size_t(i)].stem().string();
}

FrameSource::Kind FrameSource::kind() const { return impl_->kind; }
const fs::path& FrameSource::path() const { return impl_->path; }
const fs::path& FrameSource::frames_path() const { return impl_->frames_path; }
const std::optional<CameraIntrinsics>& FrameSource::camera() const {
  return impl_->camera;
}

std::string FrameSourceKindName(FrameSource::Kind kind) {
  switch (kind) {
    case FrameSource::Kind::kFolder:
      return "folder";
    case FrameSource::Kind::kHdf5:
      return "hdf5";
    case FrameSource::Kind::kImage:
      return "image";
  }
  return "";
}

}  // namespace handtrack
