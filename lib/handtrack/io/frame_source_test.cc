#include "handtrack/io/frame_source.h"

#include <H5Cpp.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>

#include "handtrack/io/data_path.h"
#include "handtrack/io/depth_io.h"
#include "handtrack/util/error.h"

namespace handtrack {
namespace {
namespace fs = std::filesystem;

constexpr float kZBg = 10.0f;

class FrameSourceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / "handtrack_frame_source_test";
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A 6x4 frame: background, a valid block whose depth encodes `value`.
  static DepthImage Frame(float value) {
    DepthImage d(6, 4, kZBg);
    for (int y = 1; y < 3; ++y)
      for (int x = 2; x < 5; ++x) d(x, y) = value;
    return d;
  }

  static void WriteGarbage(const fs::path& path, const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
  }

  // Expects f() to throw an Error whose message contains every string.
  template <typename F>
  static void ExpectError(F&& f, const std::vector<std::string>& parts) {
    try {
      f();
      FAIL() << "expected an error mentioning " << parts[0];
    } catch (const Error& e) {
      const std::string msg = e.what();
      for (const auto& p : parts) {
        EXPECT_NE(msg.find(p), std::string::npos) << msg << " lacks " << p;
      }
    }
  }

  // frame_depth (n, h, w) of millimetres, optionally with camera attributes.
  void WriteHdf5(const fs::path& path, const std::vector<uint16_t>& mm, int n,
                 int h, int w, bool camera, const char* dataset) {
    H5::H5File file(path.string(), H5F_ACC_TRUNC);
    const hsize_t dims[3] = {hsize_t(n), hsize_t(h), hsize_t(w)};
    file.createDataSet(dataset, H5::PredType::NATIVE_UINT16,
                       H5::DataSpace(3, dims))
        .write(mm.data(), H5::PredType::NATIVE_UINT16);
    if (!camera) return;
    H5::Group root = file.openGroup("/");
    auto write_int = [&](const char* name, int32_t v) {
      root.createAttribute(name, H5::PredType::NATIVE_INT32,
                           H5::DataSpace(H5S_SCALAR))
          .write(H5::PredType::NATIVE_INT32, &v);
    };
    auto write_double = [&](const char* name, double v) {
      root.createAttribute(name, H5::PredType::NATIVE_DOUBLE,
                           H5::DataSpace(H5S_SCALAR))
          .write(H5::PredType::NATIVE_DOUBLE, &v);
    };
    write_int("camera_width", w);
    write_int("camera_height", h);
    write_double("camera_fx", 100.0);
    write_double("camera_fy", 101.0);
    write_double("camera_cx", 2.5);
    write_double("camera_cy", 1.5);
    H5::StrType str(H5::PredType::C_S1, H5T_VARIABLE);
    root.createAttribute("camera_name", str, H5::DataSpace(H5S_SCALAR))
        .write(str, std::string("tiny"));
  }

  fs::path dir_;
};

TEST_F(FrameSourceTest, FolderOfPngsInNameOrder) {
  WriteDepthPng16(dir_ / "000002.png", Frame(0.7f), kZBg);
  WriteDepthPng16(dir_ / "000000.png", Frame(0.5f), kZBg);
  WriteDepthPng16(dir_ / "000001.png", Frame(0.6f), kZBg);
  WriteGarbage(dir_ / "notes.txt", "not a frame");
  WriteGarbage(dir_ / ".000003.tmp1_0.png", "a writer's temporary");
  const FrameSource source = FrameSource::Open(dir_, kZBg);
  EXPECT_EQ(source.kind(), FrameSource::Kind::kFolder);
  ASSERT_EQ(source.size(), 3);
  EXPECT_FALSE(source.camera().has_value());
  for (long i = 0; i < 3; ++i) {
    EXPECT_EQ(source.Name(i), "00000" + std::to_string(i));
    const DepthImage d = source.Read(i);
    ASSERT_EQ(d.width(), 6);
    ASSERT_EQ(d.height(), 4);
    EXPECT_NEAR(d(3, 1), 0.5f + 0.1f * i, 1e-6);
    EXPECT_EQ(d(0, 0), kZBg);  // 0 mm = invalid
  }
}

TEST_F(FrameSourceTest, SequenceFolderReadsItsDepthSubfolder) {
  fs::create_directories(dir_ / "depth");
  fs::create_directories(dir_ / "labels");
  WriteDepthPng16(dir_ / "depth" / "000000.png", Frame(0.5f), kZBg);
  WriteDepthPng16(dir_ / "depth" / "000001.png", Frame(0.6f), kZBg);
  WriteGarbage(dir_ / "ground_truth.jsonl", "{}\n");
  const FrameSource source = FrameSource::Open(dir_, kZBg);
  EXPECT_EQ(source.size(), 2);
  EXPECT_EQ(source.frames_path(), dir_ / "depth");
  EXPECT_EQ(source.path(), dir_);
  EXPECT_NEAR(source.Read(1)(2, 2), 0.6f, 1e-6);
}

TEST_F(FrameSourceTest, ExrFramesAndSingleImages) {
  WriteDepthExr(dir_ / "a.exr", Frame(0.8125f));
  WriteDepthPng16(dir_ / "b.png", Frame(0.9f), kZBg);
  const FrameSource folder = FrameSource::Open(dir_, kZBg);
  ASSERT_EQ(folder.size(), 2);
  EXPECT_EQ(folder.Name(0), "a");
  EXPECT_EQ(folder.Read(0)(2, 1), 0.8125f);

  const FrameSource single = FrameSource::Open(dir_ / "b.png", kZBg);
  EXPECT_EQ(single.kind(), FrameSource::Kind::kImage);
  ASSERT_EQ(single.size(), 1);
  EXPECT_EQ(single.Name(0), "b");
  EXPECT_NEAR(single.Read(0)(4, 2), 0.9f, 1e-6);
}

TEST_F(FrameSourceTest, Hdf5FullFrames) {
  std::vector<uint16_t> mm(2 * 4 * 6, 0);
  mm[0 * 24 + 1 * 6 + 2] = 500;
  mm[1 * 24 + 3 * 6 + 5] = 1234;
  WriteHdf5(dir_ / "frames.h5", mm, 2, 4, 6, true, "frame_depth");
  const FrameSource source = FrameSource::Open(dir_ / "frames.h5", kZBg);
  EXPECT_EQ(source.kind(), FrameSource::Kind::kHdf5);
  ASSERT_EQ(source.size(), 2);
  EXPECT_EQ(source.Name(1), "1");
  const DepthImage f0 = source.Read(0), f1 = source.Read(1);
  ASSERT_EQ(f0.width(), 6);
  ASSERT_EQ(f0.height(), 4);
  EXPECT_NEAR(f0(2, 1), 0.5f, 1e-6);
  EXPECT_EQ(f0(5, 3), kZBg);
  EXPECT_NEAR(f1(5, 3), 1.234f, 1e-6);
  ASSERT_TRUE(source.camera().has_value());
  EXPECT_EQ(source.camera()->name, "tiny");
  EXPECT_EQ(source.camera()->width, 6);
  EXPECT_EQ(source.camera()->fy, 101.0);

  WriteHdf5(dir_ / "bare.h5", mm, 2, 4, 6, false, "frame_depth");
  EXPECT_FALSE(FrameSource::Open(dir_ / "bare.h5", kZBg).camera().has_value());
}

TEST_F(FrameSourceTest, ErrorsNameThePath) {
  ExpectError([&] { FrameSource::Open(dir_ / "absent", kZBg); },
              {"input not found", (dir_ / "absent").string()});
  fs::create_directories(dir_ / "empty");
  WriteGarbage(dir_ / "empty" / "readme.txt", "no frames here");
  ExpectError([&] { FrameSource::Open(dir_ / "empty", kZBg); },
              {"no depth images", (dir_ / "empty").string()});
  WriteGarbage(dir_ / "frames.mp4", "video");
  ExpectError([&] { FrameSource::Open(dir_ / "frames.mp4", kZBg); },
              {"unsupported input", "frames.mp4"});

  WriteGarbage(dir_ / "fake.h5", "not hdf5 at all");
  ExpectError([&] { FrameSource::Open(dir_ / "fake.h5", kZBg); },
              {"fake.h5", "not an HDF5 file"});
  WriteHdf5(dir_ / "other.h5", std::vector<uint16_t>(24, 1), 1, 4, 6, false,
            "depth");
  ExpectError([&] { FrameSource::Open(dir_ / "other.h5", kZBg); },
              {"other.h5", "frame_depth"});
  // Files on which HDF5 1.10.8 itself crashes or allocates gigabytes
  // (fuzz/known/, docs/reliability.md).
  for (const auto& e : fs::directory_iterator(DataDir() / "fuzz/known")) {
    if (e.path().extension() != ".h5") continue;
    ExpectError([&] { FrameSource::Open(e.path(), kZBg); },
                {e.path().string()});
  }
}

TEST_F(FrameSourceTest, UnreadableFramesFailOnReadNamingTheFile) {
  WriteDepthPng16(dir_ / "000000.png", Frame(0.5f), kZBg);
  WriteGarbage(dir_ / "000001.png", "\x89PNG\r\n\x1a\n truncated");
  const FrameSource source = FrameSource::Open(dir_, kZBg);
  ASSERT_EQ(source.size(), 2);
  EXPECT_NO_THROW(source.Read(0));
  ExpectError([&] { source.Read(1); }, {(dir_ / "000001.png").string()});
  ExpectError([&] { source.Read(2); }, {"out of range"});
}

}  // namespace
}  // namespace handtrack
