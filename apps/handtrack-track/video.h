#pragma once

#include <filesystem>
#include <memory>

#include "overlay.h"

namespace handtrack {

// Writes overlays as a video through OpenCV's VideoWriter (codec "mp4v"; the
// container follows the file's extension). Available only in builds where
// CMake found OpenCV's videoio module.
class VideoSink {
 public:
  // Throws naming the path when the build has no video support or OpenCV
  // cannot open a writer for it.
  VideoSink(const std::filesystem::path& path, int width, int height,
            double fps);
  ~VideoSink();
  VideoSink(const VideoSink&) = delete;
  VideoSink& operator=(const VideoSink&) = delete;

  void Write(const RgbImage& image);
  void Close();

  // True when this build can write videos.
  static bool Available();
  // Throws naming `path` and the reason when Available() is false.
  static void CheckAvailable(const std::filesystem::path& path);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace handtrack
