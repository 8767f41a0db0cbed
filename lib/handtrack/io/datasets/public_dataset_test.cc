#include "handtrack/io/datasets/public_dataset.h"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <limits>

#include "handtrack/dataset/fingerpaint_benchmark.h"
#include "handtrack/dataset/test_data.h"
#include "handtrack/hand/kinematics.h"
#include "handtrack/io/datasets/joint_map.h"
#include "handtrack/io/depth_io.h"
#include "handtrack/io/mat_file.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"

namespace handtrack {
namespace {
namespace fs = std::filesystem;

// Rendered frames of a short sequence of the coarse test hand, seen by a
// layout's camera, with the keypoints of each pose.
struct Rendered {
  CameraIntrinsics camera;
  std::vector<DepthImage> frames;
  std::vector<Eigen::Matrix3Xd> keypoints;
};

Rendered Render(const std::string& camera_name) {
  GeneratorInputs inputs = TestGeneratorInputs();
  inputs.camera = ResolveCamera(camera_name);
  FingerpaintOptions options;
  options.frames = 3;
  options.distance = 0.75;  // beyond NYU's 0.5 m near limit
  const HandModel& hand = CoarseTestHand();
  const std::vector<Eigen::VectorXd> poses =
      FingerpaintSequencePoses(inputs, hand, options, 2, 7);
  Rendered r;
  r.camera = inputs.camera;
  r.frames = RenderSequenceFrames(inputs, hand, poses, 1, 7);
  for (const Eigen::VectorXd& pose : poses) {
    r.keypoints.push_back(KeypointPositions(
        ForwardKinematics(hand.skeleton, hand.layout(), pose)));
  }
  return r;
}

// The depth every layout stores for `z`: whole millimetres (MSRA: as
// floats).
float Quantized(float z, float z_bg) {
  const uint16_t mm = DepthToMillimetres(z, z_bg);
  return mm == 0 ? z_bg : mm * 0.001f;
}

class PublicDatasetTest : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    dir_ =
        fs::temp_directory_path() / ("handtrack_public_dataset_" + GetParam());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  DatasetLayout layout() const { return ParseDatasetLayout(GetParam()); }
  std::string CameraName() const {
    const std::string c = DatasetCameraName(layout());
    return c.empty() ? "icvl" : c;
  }
  // Writes the rendered frames with their joints in the layout's convention.
  Rendered Write() {
    Rendered r = Render(CameraName());
    const JointMap map = ResolveJointMap(GetParam());
    DatasetWriter writer(layout(), dir_, r.camera, kZBg);
    for (size_t f = 0; f < r.frames.size(); ++f) {
      writer.Add(r.frames[f], map.Apply(r.keypoints[f]));
    }
    writer.Close();
    return r;
  }
  static constexpr float kZBg = 10.0f;
  fs::path dir_;
};

TEST_P(PublicDatasetTest, RoundTripKeepsDepthAndJoints) {
  const Rendered r = Write();
  const JointMap map = ResolveJointMap(GetParam());
  DatasetReadOptions options;
  options.z_bg = kZBg;
  const DatasetReader reader =
      DatasetReader::Open(layout(), dir_, r.camera, options);
  ASSERT_EQ(reader.size(), long(r.frames.size()));
  ASSERT_TRUE(reader.has_joints());
  long hand_pixels = 0;
  for (long f = 0; f < reader.size(); ++f) {
    const DepthImage depth = reader.Read(f);
    const DepthImage& source = r.frames[size_t(f)];
    ASSERT_EQ(depth.width(), source.width());
    ASSERT_EQ(depth.height(), source.height());
    for (int y = 0; y < depth.height(); ++y) {
      for (int x = 0; x < depth.width(); ++x) {
        const float want = Quantized(source(x, y), kZBg);
        ASSERT_FLOAT_EQ(depth(x, y), want)
            << GetParam() << " frame " << f << " pixel " << x << "," << y;
        hand_pixels += want < kZBg;
      }
    }
    const Eigen::Matrix3Xd want = map.Apply(r.keypoints[size_t(f)]);
    const Eigen::Matrix3Xd& got = reader.Joints(f);
    ASSERT_EQ(got.cols(), want.cols());
    EXPECT_LT((got - want).cwiseAbs().maxCoeff(), 1e-9) << GetParam();
  }
  EXPECT_GT(hand_pixels, 300) << "the hand should be in view";
}

TEST_P(PublicDatasetTest, WrongFrameSizeIsRejected) {
  Write();
  // The layout's frames read with a camera of another size.
  const CameraIntrinsics other = ResolveCamera(
      CameraName() == "icvl" || CameraName() == "msra" ? "nyu_kinect1"
                                                       : "icvl");
  try {
    const DatasetReader reader = DatasetReader::Open(layout(), dir_, other);
    reader.Read(0);
    FAIL() << "expected a size error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(dir_.string()), std::string::npos) << msg;
    EXPECT_NE(msg.find(" is " + std::to_string(other.width)), std::string::npos)
        << msg;
  }
}

INSTANTIATE_TEST_SUITE_P(Layouts, PublicDatasetTest,
                         ::testing::Values("handtrack", "nyu", "icvl", "msra",
                                           "hands2017", "fpha"));

class PublicDatasetErrorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / "handtrack_public_dataset_errors";
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  void WriteSet(DatasetLayout layout, const std::string& camera) {
    const Rendered r = Render(camera);
    const JointMap map = ResolveJointMap(DatasetLayoutName(layout));
    DatasetWriter writer(layout, dir_, r.camera, 10.0f);
    for (size_t f = 0; f < r.frames.size(); ++f) {
      writer.Add(r.frames[f], map.Apply(r.keypoints[f]));
    }
    writer.Close();
    camera_ = r.camera;
  }
  // The error of opening (and reading frame 0 of) the set.
  std::string OpenError(DatasetLayout layout) {
    try {
      DatasetReader::Open(layout, dir_, camera_).Read(0);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  }
  static void Rewrite(const fs::path& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << text;
  }
  fs::path dir_;
  CameraIntrinsics camera_;
};

TEST_F(PublicDatasetErrorTest, TruncatedMsraHeaderAndBody) {
  WriteSet(DatasetLayout::kMsra, "msra");
  const fs::path bin = dir_ / "000000_depth.bin";
  const std::string bytes = ReadTextFile(bin);
  Rewrite(bin, bytes.substr(0, 10));
  std::string msg = OpenError(DatasetLayout::kMsra);
  EXPECT_NE(msg.find(bin.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("truncated header"), std::string::npos) << msg;
  Rewrite(bin, bytes.substr(0, bytes.size() - 6));
  msg = OpenError(DatasetLayout::kMsra);
  EXPECT_NE(msg.find("truncated file"), std::string::npos) << msg;
  // A box outside the image.
  std::string bad = bytes;
  const uint32_t right = 400;
  std::memcpy(&bad[16], &right, 4);
  Rewrite(bin, bad);
  msg = OpenError(DatasetLayout::kMsra);
  EXPECT_NE(msg.find("bounding box"), std::string::npos) << msg;
}

TEST_F(PublicDatasetErrorTest, MsraJointCountMustMatch) {
  WriteSet(DatasetLayout::kMsra, "msra");
  std::string text = ReadTextFile(dir_ / "joint.txt");
  text = text.substr(0, text.rfind('\n', text.size() - 2) + 1);  // drop one
  Rewrite(dir_ / "joint.txt", text);
  const std::string msg = OpenError(DatasetLayout::kMsra);
  EXPECT_NE(msg.find((dir_ / "joint.txt").string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("says 3 frames but holds 2"), std::string::npos) << msg;
}

TEST_F(PublicDatasetErrorTest, ShortAnnotationLinesNameTheLine) {
  WriteSet(DatasetLayout::kHands2017, "hands2017_sr300");
  const fs::path file = dir_ / "Training_Annotation.txt";
  std::string text = ReadTextFile(file);
  const size_t second = text.find('\n') + 1;
  const size_t end = text.find('\n', second);
  text.erase(text.rfind(' ', end), end - text.rfind(' ', end));  // one number
  Rewrite(file, text);
  const std::string msg = OpenError(DatasetLayout::kHands2017);
  EXPECT_NE(msg.find(file.string() + ":2: expected a name and 63 numbers"),
            std::string::npos)
      << msg;
}

TEST_F(PublicDatasetErrorTest, IcvlMissingFrameAndBadNumber) {
  WriteSet(DatasetLayout::kIcvl, "icvl");
  fs::remove(dir_ / "Depth/image_0000.png");
  std::string msg = OpenError(DatasetLayout::kIcvl);
  EXPECT_NE(msg.find("image_0000.png"), std::string::npos) << msg;
  EXPECT_NE(msg.find("not found"), std::string::npos) << msg;
  const fs::path labels = dir_ / "labels.txt";
  std::string text = ReadTextFile(labels);
  text.replace(text.find(' ') + 1, 1, "x");
  Rewrite(labels, text);
  msg = OpenError(DatasetLayout::kIcvl);
  EXPECT_NE(msg.find(labels.string() + ":1:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("is not a finite number"), std::string::npos) << msg;
}

TEST_F(PublicDatasetErrorTest, NyuTruncatedMatAndNonRgbFrame) {
  WriteSet(DatasetLayout::kNyu, "nyu_kinect1");
  const fs::path mat = dir_ / "joint_data.mat";
  const std::string bytes = ReadTextFile(mat);
  Rewrite(mat, bytes.substr(0, bytes.size() / 2));
  std::string msg = OpenError(DatasetLayout::kNyu);
  EXPECT_NE(msg.find(mat.string()), std::string::npos) << msg;
  Rewrite(mat, bytes);
  // A 16-bit single-channel PNG where NYU has RGB.
  const fs::path frame = dir_ / "depth_1_0000001.png";
  WriteDepthPng16(frame, DepthImage(640, 480, 0.5f), 10.0f);
  msg = OpenError(DatasetLayout::kNyu);
  EXPECT_NE(msg.find(frame.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("8-bit RGB"), std::string::npos) << msg;
}

TEST_F(PublicDatasetErrorTest, MissingInputAndUnknownLayout) {
  try {
    DatasetReader::Open(DatasetLayout::kFpha, dir_ / "nothing",
                        ResolveCamera("fpha_sr300"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("input not found"), std::string::npos);
  }
  try {
    ParseDatasetLayout("bighand");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("known: handtrack, nyu"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(PublicDatasetErrorTest, NanDepthIsInvalidInMsra) {
  WriteSet(DatasetLayout::kMsra, "msra");
  const fs::path bin = dir_ / "000000_depth.bin";
  std::string bytes = ReadTextFile(bin);
  uint32_t h[6];
  std::memcpy(h, bytes.data(), sizeof h);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&bytes[24], &nan, 4);  // the box's first pixel
  Rewrite(bin, bytes);
  const DepthImage depth =
      DatasetReader::Open(DatasetLayout::kMsra, dir_, camera_).Read(0);
  EXPECT_EQ(depth(int(h[2]), int(h[3])), 10.0f);
}

// Files written by hand in each layout (not by DatasetWriter), read with
// the conventions the datasets document: the reader's signs, orders and
// byte layouts, checked against values worked out here.
class PublicDatasetGoldenTest : public PublicDatasetErrorTest {
 protected:
  // 21 joints as text: joint 0 is `first`, the others 0 0 0.
  static std::string Joints21(const std::string& first) {
    std::string t = first;
    for (int j = 1; j < 21; ++j) t += " 0 0 0";
    return t;
  }
};

TEST_F(PublicDatasetGoldenTest, Msra) {
  fs::create_directories(dir_);
  // 320 x 240, box [10, 12) x [20, 21): two pixels, 500 mm and invalid.
  const uint32_t h[6] = {320, 240, 10, 20, 12, 21};
  const float body[2] = {500.0f, 0.0f};
  std::string bytes(reinterpret_cast<const char*>(h), sizeof h);
  bytes.append(reinterpret_cast<const char*>(body), sizeof body);
  Rewrite(dir_ / "000000_depth.bin", bytes);
  Rewrite(dir_ / "joint.txt", "1\n" + Joints21("10 20 -500") + "\n");
  camera_ = ResolveCamera("msra");
  const DatasetReader r =
      DatasetReader::Open(DatasetLayout::kMsra, dir_, ResolveCamera("msra"));
  const DepthImage d = r.Read(0);
  EXPECT_FLOAT_EQ(d(10, 20), 0.5f);
  EXPECT_EQ(d(11, 20), 10.0f);
  EXPECT_EQ(d(0, 0), 10.0f);
  // y up and z negative in the file: ours is (x, -y, -z).
  EXPECT_TRUE(r.Joints(0).col(0).isApprox(Eigen::Vector3d(0.01, -0.02, 0.5)));
  // A body longer than its box, and more .bin files than joint lines.
  Rewrite(dir_ / "000000_depth.bin", bytes + std::string(4, '\0'));
  std::string msg = OpenError(DatasetLayout::kMsra);
  EXPECT_NE(msg.find("not an MSRA depth frame"), std::string::npos) << msg;
  Rewrite(dir_ / "000000_depth.bin", bytes);
  Rewrite(dir_ / "000001_depth.bin", bytes);
  msg = OpenError(DatasetLayout::kMsra);
  EXPECT_NE(msg.find("1 annotated frames but 2 frames"), std::string::npos)
      << msg;
  // A frame count no file could hold.
  Rewrite(dir_ / "joint.txt", "1e300\n" + Joints21("10 20 -500") + "\n");
  msg = OpenError(DatasetLayout::kMsra);
  EXPECT_NE(msg.find("must be the frame count"), std::string::npos) << msg;
}

TEST_F(PublicDatasetGoldenTest, IcvlBackProjectsPixelsAndDepth) {
  const CameraIntrinsics c = ResolveCamera("icvl");
  fs::create_directories(dir_ / "Depth/seq_a");
  WriteDepthPng16(dir_ / "Depth/seq_a/image_0000.png",
                  DepthImage(320, 240, 0.5f), 10.0f);
  // Joint 0 at the principal point's column, 24.142 px below it, 500 mm:
  // x = 0, y = 24.142 * 0.5 / 241.42 = 0.05 m.
  std::string line = "seq_a/image_0000.png 160 144.142 500";
  for (int j = 1; j < 16; ++j) line += " 160 120 400";
  Rewrite(dir_ / "labels.txt", line + "\n");
  const DatasetReader r = DatasetReader::Open(DatasetLayout::kIcvl, dir_, c);
  EXPECT_EQ(r.Name(0), "seq_a_image_0000");
  EXPECT_TRUE(r.Joints(0).col(0).isApprox(Eigen::Vector3d(0, 0.05, 0.5)));
  EXPECT_TRUE(r.Joints(0).col(1).isApprox(Eigen::Vector3d(0, 0, 0.4)));
  EXPECT_FLOAT_EQ(r.Read(0)(3, 4), 0.5f);
}

TEST_F(PublicDatasetGoldenTest, Hands2017AndFphaAreCameraFrameMillimetres) {
  fs::create_directories(dir_ / "images");
  fs::create_directories(dir_ / "depth");
  const DepthImage frame(640, 480, 0.7f);
  WriteDepthPng16(dir_ / "images/image_D00000001.png", frame, 10.0f);
  WriteDepthPng16(dir_ / "depth/depth_0000.png", frame, 10.0f);
  Rewrite(dir_ / "Training_Annotation.txt",
          "image_D00000001.png\t" + Joints21("1 2 300") + "\n");
  Rewrite(dir_ / "skeleton.txt", "0 " + Joints21("-4 5 600") + "\n");
  const CameraIntrinsics c = ResolveCamera("hands2017_sr300");
  const DatasetReader h =
      DatasetReader::Open(DatasetLayout::kHands2017, dir_, c);
  EXPECT_TRUE(h.Joints(0).col(0).isApprox(Eigen::Vector3d(0.001, 0.002, 0.3)));
  EXPECT_FLOAT_EQ(h.Read(0)(5, 5), 0.7f);
  const DatasetReader f = DatasetReader::Open(DatasetLayout::kFpha, dir_, c);
  EXPECT_TRUE(f.Joints(0).col(0).isApprox(Eigen::Vector3d(-0.004, 0.005, 0.6)));
  // A word that is not a finite number.
  Rewrite(dir_ / "Training_Annotation.txt",
          "image_D00000001.png\t" + Joints21("1 nan 300") + "\n");
  camera_ = c;
  const std::string msg = OpenError(DatasetLayout::kHands2017);
  EXPECT_NE(msg.find("'nan' is not a finite number"), std::string::npos) << msg;
}

TEST_F(PublicDatasetGoldenTest, NyuColumnMajorJointsAndGreenBlueDepth) {
  fs::create_directories(dir_);
  // joint_xyz [3 kinects, 2 frames, 36, 3], column-major: element
  // (k, n, j, a) at k + 3 * (n + 2 * (j + 36 * a)).
  MatVariable xyz;
  xyz.name = "joint_xyz";
  xyz.dims = {3, 2, 36, 3};
  xyz.data.assign(3 * 2 * 36 * 3, 1.0);
  const double want[3] = {10, 20, 600};  // kinect 1, frame 2, joint 5
  for (int a = 0; a < 3; ++a)
    xyz.data[size_t(0 + 3 * (1 + 2 * (5 + 36 * a)))] = want[a];
  WriteMatFile(dir_ / "joint_data.mat", {xyz});
  // Frame 2 of Kinect 1; one pixel of 600 mm = G 2, B 88 (RGB order).
  std::vector<uint8_t> rgb(640 * 480 * 3, 0);
  rgb[3 * (7 * 640 + 9) + 1] = 2;
  rgb[3 * (7 * 640 + 9) + 2] = 88;
  WriteRgbPng(dir_ / "depth_1_0000002.png", 640, 480, rgb);
  const CameraIntrinsics c = ResolveCamera("nyu_kinect1");
  const DatasetReader r = DatasetReader::Open(DatasetLayout::kNyu, dir_, c);
  ASSERT_EQ(r.size(), 1);
  EXPECT_FLOAT_EQ(r.Read(0)(9, 7), 0.6f);
  EXPECT_EQ(r.Read(0)(0, 0), 10.0f);
  // y up in the file.
  EXPECT_TRUE(r.Joints(0).col(5).isApprox(Eigen::Vector3d(0.01, -0.02, 0.6)));
  EXPECT_TRUE(
      r.Joints(0).col(4).isApprox(Eigen::Vector3d(0.001, -0.001, 0.001)));
  // A frame with no row of joint_xyz.
  WriteRgbPng(dir_ / "depth_1_0000009.png", 640, 480, rgb);
  camera_ = c;
  const std::string msg = OpenError(DatasetLayout::kNyu);
  EXPECT_NE(msg.find("depth_1_0000009.png: no row of joint_xyz"),
            std::string::npos)
      << msg;
}
}  // namespace
}  // namespace handtrack
