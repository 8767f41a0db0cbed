#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "handtrack/geometry/camera.h"
#include "handtrack/image/image.h"

namespace handtrack {

// Recorded depth frames, read one at a time (docs/tracking.md):
//   - a folder of depth images (ReadDepthImage: 16-bit PNG in millimetres
//     with 0 = invalid, or EXR in metres), in file-name order; names
//     starting with '.' are skipped (temporaries of atomic writers). A
//     folder without images but with a depth/ subfolder (a FINGERPAINT
//     sequence folder) reads depth/, else one with frames/ (a SYNTHETIC
//     benchmark folder) reads frames/;
//   - an HDF5 file with a dataset `frame_depth` (N, H, W) of uint16
//     millimetres, 0 = invalid (handtrack-generate --full-frames); its
//     camera attributes (camera_width, camera_fx, ...) are read when
//     present;
//   - a single .png or .exr file.
// Invalid pixels of PNG and HDF5 frames become z_bg; EXR frames are
// returned as stored.
class FrameSource {
 public:
  enum class Kind { kFolder, kHdf5, kImage };

  // Throws handtrack::Error naming the path when it does not exist, is a
  // folder without depth images, is an HDF5 file without a usable
  // frame_depth dataset, or has an unsupported extension. Frame files
  // themselves are only read by Read().
  static FrameSource Open(const std::filesystem::path& path, float z_bg);

  FrameSource(FrameSource&&) noexcept;
  FrameSource& operator=(FrameSource&&) noexcept;
  ~FrameSource();

  long size() const;
  // Frame i (0 <= i < size()), metres. Throws handtrack::Error naming the
  // file (and the frame) and the problem when it cannot be read.
  DepthImage Read(long i) const;
  // Frame i's id: the file stem for folders and single images, the index
  // for HDF5 files.
  std::string Name(long i) const;

  Kind kind() const;
  // The path given to Open, and the folder or file frames come from (e.g.
  // the depth/ subfolder of a sequence folder).
  const std::filesystem::path& path() const;
  const std::filesystem::path& frames_path() const;
  // The camera stored with the frames (HDF5 files with camera attributes).
  const std::optional<CameraIntrinsics>& camera() const;

 private:
  struct Impl;
  explicit FrameSource(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

std::string FrameSourceKindName(FrameSource::Kind kind);

}  // namespace handtrack
