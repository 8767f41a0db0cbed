#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "handtrack/image/image.h"

namespace handtrack {

// Largest images the readers accept (each side, and pixels in all), checked
// against the file's header before anything is allocated: a damaged or
// hostile header cannot make a small file allocate gigabytes. Depth
// sensors and our renders are far below both.
inline constexpr int kMaxImageSide = 16384;
inline constexpr long kMaxImagePixels = 1L << 26;  // 64 Mpx: 256 MB as float

// Empty when width x height is within the caps above, else the problem.
std::string CheckImageSize(long width, long height);

// All writers go through a temporary name and rename when complete; all
// readers throw naming the file and the problem.

// OpenEXR, one FLOAT channel "Z" holding depth in metres (background z_bg
// kept as is).
void WriteDepthExr(const std::filesystem::path& path, const DepthImage& depth);
DepthImage ReadDepthExr(const std::filesystem::path& path);

// 16-bit PNG in millimetres, 0 = invalid, the common sensor format. Depth
// >= z_bg or beyond 65.535 m is written as 0; reading maps 0 to z_bg.
void WriteDepthPng16(const std::filesystem::path& path, const DepthImage& depth,
                     float z_bg);
DepthImage ReadDepthPng16(const std::filesystem::path& path, float z_bg);

// Millimetres as WriteDepthPng16 stores a depth: 0 for invalid
// (non-finite, <= 0, >= z_bg or beyond 65.535 m).
uint16_t DepthToMillimetres(float z, float z_bg);

// Reads a depth image by extension: .exr (metres) or .png (16-bit mm).
DepthImage ReadDepthImage(const std::filesystem::path& path, float z_bg);

// 8-bit colour PNG for people: near = warm, far = cool, background black.
// The colour range spans the valid depths of the image.
void WriteDepthFalseColour(const std::filesystem::path& path,
                           const DepthImage& depth, float z_bg);
// The same false colours as interleaved 8-bit RGB (width * height * 3
// bytes, row-major), e.g. to draw on.
std::vector<uint8_t> DepthFalseColourRgb(const DepthImage& depth, float z_bg);

// An 8-bit colour PNG from interleaved RGB (width * height * 3 bytes,
// row-major); throws naming the path on a size mismatch or write error.
void WriteRgbPng(const std::filesystem::path& path, int width, int height,
                 const std::vector<uint8_t>& rgb);

// A contact sheet for people: each depth image in false colour, cropped to a
// square around its valid pixels (around its hand pixels, label >= 2, when
// `labels` is given), with a 20% margin, scaled to cell x cell pixels, laid
// out `columns` to a row. Empty images give black cells.
void WriteContactSheet(const std::filesystem::path& path,
                       const std::vector<DepthImage>& depths,
                       const std::vector<LabelImage>* labels, float z_bg,
                       int columns, int cell);

// The same sheet built one image at a time, so that a tool need not keep
// every image: memory is the sheet's alone. Throws when the sheet would
// exceed kMaxContactSheetBytes.
class ContactSheet {
 public:
  static constexpr double kMaxContactSheetBytes = 512.0 * 1024 * 1024;
  ContactSheet(int count, int columns, int cell);
  void Add(int index, const DepthImage& depth, const LabelImage* labels,
           float z_bg);
  void Write(const std::filesystem::path& path) const;

 private:
  int count_ = 0, cols_ = 0, rows_ = 0, cell_ = 0;
  std::vector<uint8_t> bgr_;
};

// Part labels as an 8-bit single-channel PNG of label indices, and as a
// colour PNG with a fixed palette (background black).
void WriteLabelPng(const std::filesystem::path& path, const LabelImage& labels);
void WriteLabelColourPng(const std::filesystem::path& path,
                         const LabelImage& labels);
LabelImage ReadLabelPng(const std::filesystem::path& path);

}  // namespace handtrack
