#include "handtrack/io/depth_io.h"

#include <gtest/gtest.h>

#include <fstream>
#include <limits>

#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"

namespace handtrack {
namespace {
namespace fs = std::filesystem;

class DepthIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / "handtrack_depth_io_test";
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    depth_ = DepthImage(17, 9, 10.0f);
    for (int y = 2; y < 7; ++y)
      for (int x = 3; x < 12; ++x)
        depth_(x, y) = 0.5f + 0.0123f * x + 0.001f * y;
  }
  void TearDown() override { fs::remove_all(dir_); }
  // Throws and names the file in the message.
  template <typename F>
  void ExpectErrorNaming(F&& f, const fs::path& path, const std::string& what) {
    try {
      f();
      FAIL() << "expected an error for " << path;
    } catch (const Error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path.string()), std::string::npos) << msg;
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
    }
  }
  fs::path dir_;
  DepthImage depth_;
};

TEST_F(DepthIoTest, ExrRoundTripsExactly) {
  const fs::path path = dir_ / "d.exr";
  WriteDepthExr(path, depth_);
  EXPECT_EQ(ReadDepthExr(path), depth_);
  EXPECT_EQ(ReadDepthImage(path, 10.0f), depth_);
}

TEST_F(DepthIoTest, Png16RoundTripsToMillimetres) {
  const fs::path path = dir_ / "d.png";
  depth_(0, 0) = std::numeric_limits<float>::quiet_NaN();
  WriteDepthPng16(path, depth_, 10.0f);
  const DepthImage back = ReadDepthPng16(path, 10.0f);
  ASSERT_EQ(back.width(), 17);
  EXPECT_EQ(back(0, 0), 10.0f);  // NaN was written as invalid
  for (int y = 0; y < 9; ++y) {
    for (int x = 0; x < 17; ++x) {
      if (x == 0 && y == 0) continue;
      EXPECT_NEAR(back(x, y), depth_(x, y), 0.00051f);
    }
  }
}

TEST_F(DepthIoTest, TruncatedExrIsAnErrorNamingTheFile) {
  const fs::path path = dir_ / "t.exr";
  WriteDepthExr(path, depth_);
  const std::string bytes = ReadTextFile(path);
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(bytes.data(), bytes.size() / 2);
  ExpectErrorNaming([&] { ReadDepthExr(path); }, path, "cannot read EXR");
}

TEST_F(DepthIoTest, WrongInputsAreErrors) {
  ExpectErrorNaming([&] { ReadDepthImage(dir_ / "missing.png", 10.0f); },
                    dir_ / "missing.png", "not found");
  const fs::path colour = dir_ / "colour.png";
  LabelImage labels(4, 4, 3);
  WriteLabelColourPng(colour, labels);
  ExpectErrorNaming([&] { ReadDepthPng16(colour, 10.0f); }, colour, "16-bit");
  const fs::path junk = dir_ / "junk.png";
  WriteTextFile(junk, "not a png");
  ExpectErrorNaming([&] { ReadDepthPng16(junk, 10.0f); }, junk, "not a valid");
  ExpectErrorNaming([&] { ReadDepthImage(dir_ / "d.tiff", 10.0f); },
                    dir_ / "d.tiff", "unsupported");
}

// Overwrites 4 bytes at `at` with `value`, little- or big-endian.
void Patch32(std::string* bytes, size_t at, uint32_t value, bool big_endian) {
  for (int k = 0; k < 4; ++k) {
    const int shift = big_endian ? 24 - 8 * k : 8 * k;
    (*bytes)[at + k] = char((value >> shift) & 0xff);
  }
}

TEST_F(DepthIoTest, HugeExrHeaderIsRejectedBeforeAllocating) {
  // A small file whose data window claims 20000 x 20000 pixels (1.6 GB as
  // float) must be an error, not an allocation.
  const fs::path path = dir_ / "huge.exr";
  WriteDepthExr(path, depth_);
  std::string bytes = ReadTextFile(path);
  const std::string key("dataWindow\0box2i\0", 17);
  const size_t at = bytes.find(key);
  ASSERT_NE(at, std::string::npos);
  // Then the size (16) and xMin, yMin, xMax, yMax.
  Patch32(&bytes, at + key.size() + 4 + 8, 19999, false);
  Patch32(&bytes, at + key.size() + 4 + 12, 19999, false);
  // Room for the line offset table the header now implies (1250 blocks of
  // 16 lines), so that OpenEXR opens the file and our check decides.
  bytes.append(20000 * 8, '\0');
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(bytes.data(), bytes.size());
  ExpectErrorNaming([&] { ReadDepthExr(path); }, path, "exceeds the limit");
}

TEST_F(DepthIoTest, HugePngHeaderIsRejectedBeforeAllocating) {
  const fs::path path = dir_ / "huge.png";
  WriteDepthPng16(path, depth_, 10.0f);
  std::string bytes = ReadTextFile(path);
  Patch32(&bytes, 16, 20000, true);  // IHDR width and height
  Patch32(&bytes, 20, 20000, true);
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(bytes.data(), bytes.size());
  ExpectErrorNaming([&] { ReadDepthPng16(path, 10.0f); }, path,
                    "exceeds the limit");
  ExpectErrorNaming([&] { ReadLabelPng(path); }, path, "exceeds the limit");
}

TEST_F(DepthIoTest, ImageSizeCaps) {
  EXPECT_EQ(CheckImageSize(640, 480), "");
  EXPECT_EQ(CheckImageSize(kMaxImageSide, kMaxImagePixels / kMaxImageSide), "");
  EXPECT_NE(CheckImageSize(kMaxImageSide + 1, 1), "");
  EXPECT_NE(CheckImageSize(kMaxImageSide, kMaxImageSide), "");
  EXPECT_NE(CheckImageSize(0, 5), "");
  EXPECT_NE(CheckImageSize(-3, 5), "");
}

TEST_F(DepthIoTest, LabelPngRoundTripsAndPreviewsWrite) {
  LabelImage labels(5, 3, 0);
  labels(1, 1) = 17;
  labels(4, 2) = 2;
  WriteLabelPng(dir_ / "l.png", labels);
  EXPECT_EQ(ReadLabelPng(dir_ / "l.png"), labels);
  WriteDepthFalseColour(dir_ / "f.png", depth_, 10.0f);
  EXPECT_TRUE(fs::is_regular_file(dir_ / "f.png"));
  // No temporaries are left behind.
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir_)) {
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos);
    ++files;
  }
  EXPECT_EQ(files, 2);
}

TEST_F(DepthIoTest, FalseColourRgbAndRgbPng) {
  const std::vector<uint8_t> rgb = DepthFalseColourRgb(depth_, 10.0f);
  ASSERT_EQ(rgb.size(), size_t(depth_.width()) * depth_.height() * 3);
  auto at = [&](int x, int y, int c) {
    return int(rgb[(size_t(y) * depth_.width() + x) * 3 + c]);
  };
  EXPECT_EQ(at(0, 0, 0) + at(0, 0, 1) + at(0, 0, 2), 0);  // background
  // Near = warm (red), far = cool (blue).
  EXPECT_GT(at(3, 2, 0), at(3, 2, 2));
  EXPECT_GT(at(11, 6, 2), at(11, 6, 0));

  const fs::path png = dir_ / "rgb.png";
  WriteRgbPng(png, depth_.width(), depth_.height(), rgb);
  std::ifstream in(png, std::ios::binary);
  char signature[8] = {};
  in.read(signature, 8);
  EXPECT_EQ(std::string(signature + 1, 3), "PNG");
  ExpectErrorNaming([&] { WriteRgbPng(dir_ / "bad.png", 4, 4, rgb); },
                    dir_ / "bad.png", "RGB image");
  EXPECT_FALSE(fs::exists(dir_ / "bad.png"));
}

}  // namespace
}  // namespace handtrack
