#include "video.h"

#include "handtrack/util/error.h"

#ifdef HANDTRACK_HAVE_VIDEOIO
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#endif

namespace handtrack {

#ifdef HANDTRACK_HAVE_VIDEOIO

struct VideoSink::Impl {
  std::filesystem::path path;
  cv::VideoWriter writer;
  int width = 0, height = 0;
};

VideoSink::VideoSink(const std::filesystem::path& path, int width, int height,
                     double fps)
    : impl_(std::make_unique<Impl>()) {
  HT_CHECK(fps > 0, "--video-fps must be positive, got ", fps);
  impl_->path = path;
  impl_->width = width;
  impl_->height = height;
  if (!impl_->writer.open(path.string(),
                          cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps,
                          cv::Size(width, height))) {
    HT_THROW("cannot open a video writer for ", path.string(),
             " (OpenCV has no mp4v encoder for this container?)");
  }
}

void VideoSink::Write(const RgbImage& image) {
  HT_CHECK(image.width == impl_->width && image.height == impl_->height,
           "video ", impl_->path.string(), ": frame is ", image.width, "x",
           image.height, ", expected ", impl_->width, "x", impl_->height);
  const cv::Mat rgb(image.height, image.width, CV_8UC3,
                    const_cast<uint8_t*>(image.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  impl_->writer.write(bgr);
}

void VideoSink::Close() { impl_->writer.release(); }

bool VideoSink::Available() { return true; }
void VideoSink::CheckAvailable(const std::filesystem::path&) {}

#else

struct VideoSink::Impl {};

VideoSink::VideoSink(const std::filesystem::path& path, int, int, double) {
  CheckAvailable(path);
}

void VideoSink::Write(const RgbImage&) {}
void VideoSink::Close() {}
bool VideoSink::Available() { return false; }
void VideoSink::CheckAvailable(const std::filesystem::path& path) {
  HT_THROW("cannot write ", path.string(),
           ": this build has no video support (OpenCV's videoio module was "
           "not found when CMake configured it); use --overlay DIR for PNGs");
}

#endif

VideoSink::~VideoSink() = default;

}  // namespace handtrack
