#include "handtrack/io/depth_io.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIO.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"

namespace handtrack {
namespace fs = std::filesystem;

std::string CheckImageSize(long width, long height) {
  if (width < 1 || height < 1) {
    return StrCat("image size must be positive, got ", width, "x", height);
  }
  if (width > kMaxImageSide || height > kMaxImageSide ||
      width * height > kMaxImagePixels) {
    return StrCat("image size ", width, "x", height, " exceeds the limit (",
                  kMaxImageSide, " per side, ", kMaxImagePixels, " pixels)");
  }
  return "";
}

namespace {

// Encodes in memory, then writes with every write checked: imwrite does not
// report a short write (a full disk gave a truncated PNG and success).
void WritePng(const fs::path& path, const cv::Mat& image) {
  std::vector<uchar> bytes;
  if (!cv::imencode(".png", image, bytes)) {
    HT_THROW("cannot encode PNG ", path.string());
  }
  WriteFileAtomically(path, [&](const fs::path& tmp) {
    WriteWholeFile(tmp, std::string(bytes.begin(), bytes.end()), path.string());
  });
}

// An EXR written into memory: OpenEXR writes its line-offset table when the
// file object is destroyed, where a failed write cannot be reported.
class MemoryOStream : public Imf::OStream {
 public:
  explicit MemoryOStream(const std::string& name)
      : Imf::OStream(name.c_str()) {}
  void write(const char c[], int n) override {
    if (pos_ + size_t(n) > bytes_.size()) bytes_.resize(pos_ + size_t(n));
    std::copy(c, c + n, bytes_.begin() + long(pos_));
    pos_ += size_t(n);
  }
  uint64_t tellp() override { return pos_; }
  void seekp(uint64_t pos) override { pos_ = size_t(pos); }
  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
  size_t pos_ = 0;
};

// Reads a PNG file whole after checking its signature and the size in its
// IHDR chunk (OpenCV would otherwise allocate what any header claims, and
// decodes other formats too whatever the file's extension).
cv::Mat ReadPng(const fs::path& path, int flags, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) HT_THROW("cannot open ", what, " ", path.string());
  const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                   std::istreambuf_iterator<char>());
  static constexpr uint8_t kSignature[8] = {0x89, 'P',  'N',  'G',
                                            '\r', '\n', 0x1a, '\n'};
  if (bytes.size() < 33 ||
      !std::equal(kSignature, kSignature + 8, bytes.begin()) ||
      std::memcmp(bytes.data() + 12, "IHDR", 4) != 0) {
    HT_THROW("cannot read PNG ", path.string(),
             ": not a valid PNG file (no PNG signature and IHDR)");
  }
  auto be32 = [&](size_t at) {
    return (uint32_t(bytes[at]) << 24) | (uint32_t(bytes[at + 1]) << 16) |
           (uint32_t(bytes[at + 2]) << 8) | uint32_t(bytes[at + 3]);
  };
  const std::string problem = CheckImageSize(be32(16), be32(20));
  if (!problem.empty()) HT_THROW("PNG ", path.string(), ": ", problem);
  cv::Mat m;
  try {
    m = cv::imdecode(bytes, flags);
  } catch (const cv::Exception& e) {
    HT_THROW("cannot read PNG ", path.string(), ": ", e.what());
  }
  if (m.empty())
    HT_THROW("cannot read PNG ", path.string(), ": not a valid image");
  return m;
}

}  // namespace

void WriteDepthExr(const fs::path& path, const DepthImage& depth) {
  HT_CHECK(!depth.empty(), "cannot write empty depth image to ", path.string());
  MemoryOStream stream(path.string());
  try {
    Imf::Header header(depth.width(), depth.height());
    header.channels().insert("Z", Imf::Channel(Imf::FLOAT));
    Imf::OutputFile file(stream, header);
    Imf::FrameBuffer fb;
    fb.insert(
        "Z",
        Imf::Slice(Imf::FLOAT,
                   reinterpret_cast<char*>(const_cast<float*>(depth.data())),
                   sizeof(float), sizeof(float) * depth.width()));
    file.setFrameBuffer(fb);
    file.writePixels(depth.height());
  } catch (const std::exception& e) {
    HT_THROW("cannot write EXR ", path.string(), ": ", e.what());
  }
  WriteFileAtomically(path, [&](const fs::path& tmp) {
    WriteWholeFile(tmp, stream.bytes(), path.string());
  });
}

DepthImage ReadDepthExr(const fs::path& path) {
  CheckFileExists(path, "depth image");
  try {
    Imf::InputFile file(path.c_str());
    const Imath::Box2i dw = file.header().dataWindow();
    // In long: a hostile data window's corners may lie 2^32 apart.
    const long width = long(dw.max.x) - dw.min.x + 1;
    const long height = long(dw.max.y) - dw.min.y + 1;
    const std::string problem = CheckImageSize(width, height);
    if (!problem.empty()) HT_THROW(problem);
    const Imf::ChannelList& channels = file.header().channels();
    const char* name = channels.findChannel("Z")   ? "Z"
                       : channels.findChannel("R") ? "R"
                       : channels.findChannel("Y") ? "Y"
                                                   : nullptr;
    if (!name) HT_THROW("has no Z, R or Y channel");
    DepthImage depth(static_cast<int>(width), static_cast<int>(height));
    Imf::FrameBuffer fb;
    // Slice::Make offsets the pointer by the data window's origin without
    // forming an out-of-bounds pointer here.
    fb.insert(name, Imf::Slice::Make(Imf::FLOAT, depth.data(), dw,
                                     sizeof(float), sizeof(float) * width));
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    return depth;
  } catch (const Error& e) {
    HT_THROW("cannot read EXR ", path.string(), ": ", e.what());
  } catch (const std::exception& e) {
    HT_THROW("cannot read EXR ", path.string(), ": ", e.what());
  }
}

uint16_t DepthToMillimetres(float z, float z_bg) {
  const bool valid = std::isfinite(z) && z > 0 && z < z_bg && z < 65.535f;
  return valid ? static_cast<uint16_t>(std::lround(z * 1000.0f)) : 0;
}

void WriteDepthPng16(const fs::path& path, const DepthImage& depth,
                     float z_bg) {
  HT_CHECK(!depth.empty(), "cannot write empty depth image to ", path.string());
  cv::Mat mm(depth.height(), depth.width(), CV_16UC1);
  for (int y = 0; y < depth.height(); ++y) {
    for (int x = 0; x < depth.width(); ++x) {
      mm.at<uint16_t>(y, x) = DepthToMillimetres(depth(x, y), z_bg);
    }
  }
  WritePng(path, mm);
}

DepthImage ReadDepthPng16(const fs::path& path, float z_bg) {
  CheckFileExists(path, "depth image");
  const cv::Mat mm = ReadPng(path, cv::IMREAD_ANYDEPTH, "depth image");
  if (mm.type() != CV_16UC1) {
    HT_THROW("depth PNG ", path.string(),
             " must be 16-bit single-channel (millimetres)");
  }
  DepthImage depth(mm.cols, mm.rows);
  for (int y = 0; y < mm.rows; ++y) {
    for (int x = 0; x < mm.cols; ++x) {
      const uint16_t v = mm.at<uint16_t>(y, x);
      depth(x, y) = v == 0 ? z_bg : v * 0.001f;
    }
  }
  return depth;
}

DepthImage ReadDepthImage(const fs::path& path, float z_bg) {
  const std::string ext = path.extension().string();
  if (ext == ".exr") return ReadDepthExr(path);
  if (ext == ".png") return ReadDepthPng16(path, z_bg);
  HT_THROW("unsupported depth image format '", ext, "' for ", path.string(),
           " (expected .exr or .png)");
}

namespace {

// Near = warm, far = cool, background black, over the valid depth range.
cv::Mat FalseColour(const DepthImage& depth, float z_bg) {
  float lo = 1e30f, hi = -1e30f;
  for (float z : depth.pixels()) {
    if (std::isfinite(z) && z > 0 && z < z_bg) {
      lo = std::min(lo, z);
      hi = std::max(hi, z);
    }
  }
  cv::Mat grey(depth.height(), depth.width(), CV_8UC1, cv::Scalar(0));
  cv::Mat mask(depth.height(), depth.width(), CV_8UC1, cv::Scalar(0));
  const float range = std::max(hi - lo, 1e-3f);
  for (int y = 0; y < depth.height(); ++y) {
    for (int x = 0; x < depth.width(); ++x) {
      const float z = depth(x, y);
      if (!(std::isfinite(z) && z > 0 && z < z_bg)) continue;
      grey.at<uint8_t>(y, x) =
          static_cast<uint8_t>(255.0f - 235.0f * (z - lo) / range);
      mask.at<uint8_t>(y, x) = 255;
    }
  }
  cv::Mat colour;
  cv::applyColorMap(grey, colour, cv::COLORMAP_JET);
  cv::Mat out(colour.size(), colour.type(), cv::Scalar::all(0));
  colour.copyTo(out, mask);
  return out;
}

}  // namespace

void WriteDepthFalseColour(const fs::path& path, const DepthImage& depth,
                           float z_bg) {
  WritePng(path, FalseColour(depth, z_bg));
}

std::vector<uint8_t> DepthFalseColourRgb(const DepthImage& depth, float z_bg) {
  if (depth.empty()) return {};
  cv::Mat rgb;
  cv::cvtColor(FalseColour(depth, z_bg), rgb, cv::COLOR_BGR2RGB);
  return std::vector<uint8_t>(rgb.data, rgb.data + rgb.total() * 3);
}

void WriteRgbPng(const fs::path& path, int width, int height,
                 const std::vector<uint8_t>& rgb) {
  HT_CHECK(width > 0 && height > 0 &&
               rgb.size() == size_t(width) * size_t(height) * 3,
           "cannot write ", path.string(), ": ", rgb.size(),
           " bytes are not a ", width, "x", height, " RGB image");
  const cv::Mat view(height, width, CV_8UC3, const_cast<uint8_t*>(rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(view, bgr, cv::COLOR_RGB2BGR);
  WritePng(path, bgr);
}

void WriteContactSheet(const fs::path& path,
                       const std::vector<DepthImage>& depths,
                       const std::vector<LabelImage>* labels, float z_bg,
                       int columns, int cell) {
  HT_CHECK(!depths.empty(), "contact sheet ", path.string(), ": no images");
  ContactSheet sheet(int(depths.size()), columns, cell);
  for (size_t i = 0; i < depths.size(); ++i) {
    sheet.Add(int(i), depths[i], labels ? &(*labels)[i] : nullptr, z_bg);
  }
  sheet.Write(path);
}

ContactSheet::ContactSheet(int count, int columns, int cell) {
  HT_CHECK(count > 0, "contact sheet: no images");
  if (columns < 1 || cell < 1) {
    HT_THROW("contact sheet: columns and cell size must be positive, got ",
             columns, " and ", cell);
  }
  count_ = count;
  cols_ = std::min(columns, count);
  rows_ = (count + cols_ - 1) / cols_;
  cell_ = cell;
  const double bytes = double(rows_) * cell * double(cols_) * cell * 3;
  if (bytes > kMaxContactSheetBytes || double(rows_) * cell > 32767 ||
      double(cols_) * cell > 32767) {
    HT_THROW("a contact sheet of ", count, " images in ", cols_, " columns of ",
             cell, " px cells would be ", rows_ * double(cell), " x ",
             cols_ * double(cell),
             " px; use fewer poses, more columns or a smaller cell (at most "
             "32767 px a side and 512 MB)");
  }
  bgr_.assign(size_t(bytes), 0);
}

void ContactSheet::Add(int i, const DepthImage& depth, const LabelImage* labels,
                       float z_bg) {
  HT_CHECK(i >= 0 && i < count_, "contact sheet: image ", i,
           " out of range [0, ", count_, ")");
  cv::Mat sheet(rows_ * cell_, cols_ * cell_, CV_8UC3, bgr_.data());
  const cv::Mat colour = FalseColour(depth, z_bg);
  cv::Mat mask;
  if (labels) {
    const LabelImage& l = *labels;
    cv::Mat(l.height(), l.width(), CV_8UC1, const_cast<uint8_t*>(l.data()))
        .copyTo(mask);
    mask = mask >= 2;  // hand parts, not the forearm
  } else {
    cv::cvtColor(colour, mask, cv::COLOR_BGR2GRAY);
  }
  std::vector<cv::Point> points;
  cv::findNonZero(mask, points);
  if (points.empty()) return;
  const cv::Rect box = cv::boundingRect(points);
  const int side = int(1.4 * std::max(box.width, box.height)) + 2;
  const int cx = box.x + box.width / 2, cy = box.y + box.height / 2;
  cv::Mat square(side, side, CV_8UC3, cv::Scalar::all(0));
  const cv::Rect src = cv::Rect(cx - side / 2, cy - side / 2, side, side) &
                       cv::Rect(0, 0, colour.cols, colour.rows);
  colour(src).copyTo(
      square(cv::Rect(src.x - (cx - side / 2), src.y - (cy - side / 2),
                      src.width, src.height)));
  cv::Mat scaled;
  cv::resize(square, scaled, cv::Size(cell_, cell_), 0, 0, cv::INTER_AREA);
  scaled.copyTo(
      sheet(cv::Rect((i % cols_) * cell_, (i / cols_) * cell_, cell_, cell_)));
}

void ContactSheet::Write(const fs::path& path) const {
  const cv::Mat sheet(rows_ * cell_, cols_ * cell_, CV_8UC3,
                      const_cast<uint8_t*>(bgr_.data()));
  WritePng(path, sheet);
}

void WriteLabelPng(const fs::path& path, const LabelImage& labels) {
  cv::Mat m(labels.height(), labels.width(), CV_8UC1,
            const_cast<uint8_t*>(labels.data()));
  WritePng(path, m);
}

void WriteLabelColourPng(const fs::path& path, const LabelImage& labels) {
  // Golden-angle hues keep neighbouring labels apart; 0 stays black.
  static const std::vector<cv::Vec3b> palette = [] {
    cv::Mat hsv(1, 256, CV_8UC3);
    for (int l = 0; l < 256; ++l) {
      hsv.at<cv::Vec3b>(0, l) = cv::Vec3b(
          uint8_t(std::fmod(l * 137.508, 360.0) / 2.0), 200, l % 2 ? 255 : 190);
    }
    cv::Mat bgr;
    cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
    std::vector<cv::Vec3b> colours(256);
    for (int l = 1; l < 256; ++l) colours[l] = bgr.at<cv::Vec3b>(0, l);
    return colours;
  }();
  cv::Mat out(labels.height(), labels.width(), CV_8UC3);
  for (int y = 0; y < labels.height(); ++y) {
    for (int x = 0; x < labels.width(); ++x) {
      out.at<cv::Vec3b>(y, x) = palette[labels(x, y)];
    }
  }
  WritePng(path, out);
}

LabelImage ReadLabelPng(const fs::path& path) {
  CheckFileExists(path, "label image");
  const cv::Mat m = ReadPng(path, cv::IMREAD_UNCHANGED, "label image");
  if (m.type() != CV_8UC1) {
    HT_THROW("label PNG ", path.string(), " must be 8-bit single-channel");
  }
  LabelImage labels(m.cols, m.rows);
  for (int y = 0; y < m.rows; ++y) {
    for (int x = 0; x < m.cols; ++x) labels(x, y) = m.at<uint8_t>(y, x);
  }
  return labels;
}

}  // namespace handtrack
