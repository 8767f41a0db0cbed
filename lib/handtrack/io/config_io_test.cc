#include "handtrack/io/config_io.h"

#include <gtest/gtest.h>

#include "handtrack/hand/shape_sampler.h"
#include "handtrack/io/data_path.h"
#include "handtrack/io/pose_io.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"

namespace handtrack {
namespace {
namespace fs = std::filesystem;

class ConfigIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / "handtrack_config_io_test";
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path Write(const std::string& name, const std::string& text) {
    WriteTextFile(dir_ / name, text);
    return dir_ / name;
  }
  std::string ErrorOf(const std::function<void()>& f) {
    try {
      f();
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

TEST_F(ConfigIoTest, ShippedCameraIsKinectV2) {
  const CameraIntrinsics c = ResolveCamera("kinect_v2");
  EXPECT_EQ(c.width, 512);
  EXPECT_EQ(c.height, 424);
  EXPECT_NEAR(c.fx, 365.0, 5.0);
  EXPECT_NE(ErrorOf([] { ResolveCamera("no_such_camera"); }).find("kinect_v2"),
            std::string::npos);
}

TEST_F(ConfigIoTest, ShippedCamerasCarryNoiseModels) {
  const auto tof =
      LoadSensorNoise(DataDir() / "configs/cameras/kinect_v2.yaml");
  EXPECT_TRUE(tof.enabled);
  EXPECT_GT(tof.sigma_1, 0.0);
  const CameraIntrinsics vga = ResolveCamera("vga_structured_light");
  EXPECT_EQ(vga.width, 640);
  EXPECT_EQ(vga.height, 480);
  const auto sl =
      LoadSensorNoise(DataDir() / "configs/cameras/vga_structured_light.yaml");
  EXPECT_GT(sl.sigma_2, 0.0);
  const auto bad = Write("n.yaml",
                         "format: handtrack.camera\nversion: 1\nwidth: 4\n"
                         "height: 4\nfx: 1\nfy: 1\ncx: 1\ncy: 1\n"
                         "noise: {dropout_probability: 2}\n");
  EXPECT_NE(ErrorOf([&] { LoadSensorNoise(bad); }).find("probabilities"),
            std::string::npos);
  const auto none = Write("none.yaml",
                          "format: handtrack.camera\nversion: 1\nwidth: 4\n"
                          "height: 4\nfx: 1\nfy: 1\ncx: 1\ncy: 1\n");
  EXPECT_FALSE(LoadSensorNoise(none).enabled);
}

TEST_F(ConfigIoTest, ShippedHandShapesLoadAndAdultMediumIsTheDefault) {
  for (const char* name :
       {"adult_large", "adult_medium", "adult_small", "slender", "child"}) {
    const HandShape s = LoadHandShape(DataDir() / "configs/hands" /
                                      (std::string(name) + ".yaml"));
    EXPECT_EQ(s.name, name);
    EXPECT_TRUE(s.Validate().empty());
  }
  const HandShape medium =
      LoadHandShape(DataDir() / "configs/hands/adult_medium.yaml");
  const HandShape def = DefaultHandShape();
  for (int d = 0; d < 5; ++d) {
    EXPECT_LT((medium.digits[d].base - def.digits[d].base).norm(), 1e-12);
    EXPECT_EQ(medium.digits[d].lengths, def.digits[d].lengths);
    EXPECT_EQ(medium.digits[d].radii, def.digits[d].radii);
  }
  const HandShape child = LoadHandShape(DataDir() / "configs/hands/child.yaml");
  EXPECT_NEAR(child.scale, 0.7, 1e-12);
}

TEST_F(ConfigIoTest, SavedHandShapesLoadBackExactly) {
  for (uint64_t seed : {1u, 2u, 3u}) {
    const HandShape s =
        SampleHandShape(DefaultHandShape(), ShapeDistribution{}, seed);
    const fs::path path = dir_ / (s.name + ".yaml");
    SaveHandShape(s, path, "drawn \"at random\"");
    const HandShape t = LoadHandShape(path);
    EXPECT_EQ(t.name, s.name);
    EXPECT_EQ(t.scale, s.scale);
    EXPECT_EQ(t.wrist_width, s.wrist_width);
    EXPECT_EQ(t.palm_thickness_wrist, s.palm_thickness_wrist);
    EXPECT_EQ(t.palm_thickness_knuckles, s.palm_thickness_knuckles);
    EXPECT_EQ(t.forearm_length, s.forearm_length);
    EXPECT_EQ(t.forearm_width_wrist, s.forearm_width_wrist);
    EXPECT_EQ(t.forearm_thickness_far, s.forearm_thickness_far);
    EXPECT_EQ(t.blend_digit, s.blend_digit);
    for (int d = 0; d < 5; ++d) {
      EXPECT_EQ(t.digits[d].base, s.digits[d].base);
      EXPECT_EQ(t.digits[d].rest_rotation_deg, s.digits[d].rest_rotation_deg);
      EXPECT_EQ(t.digits[d].lengths, s.digits[d].lengths);
      EXPECT_EQ(t.digits[d].radii, s.digits[d].radii);
    }
  }
  HandShape bad = DefaultHandShape();
  bad.digits[2].radii[1] = -1;
  EXPECT_NE(
      ErrorOf([&] { SaveHandShape(bad, dir_ / "bad.yaml", ""); }).find("radii"),
      std::string::npos);
  EXPECT_FALSE(fs::exists(dir_ / "bad.yaml"));
}

TEST_F(ConfigIoTest, JointLimitsExpandWildcards) {
  const JointLimits limits = DefaultJointLimits();
  const int pip = FindJoint("ring_pip");
  EXPECT_NEAR(limits.ranges[pip][kDofFlexion].max, 110 * M_PI / 180, 1e-12);
  const int thumb_mcp = FindJoint("thumb_mcp");
  EXPECT_NEAR(limits.ranges[thumb_mcp][kDofFlexion].max, 70 * M_PI / 180,
              1e-12);
}

TEST_F(ConfigIoTest, BadFilesNameFileAndField) {
  const auto typo = Write("typo.yaml",
                          "format: handtrack.camera\nversion: 1\nwidth: 4\n"
                          "height: 4\nfx: 1\nfy: 1\ncx: 1\ncy: 1\nfocal: 3\n");
  EXPECT_NE(ErrorOf([&] { LoadCamera(typo); }).find("unknown field 'focal'"),
            std::string::npos);
  const auto version =
      Write("v.yaml", "format: handtrack.camera\nversion: 7\n");
  const std::string v = ErrorOf([&] { LoadCamera(version); });
  EXPECT_NE(v.find("version 7"), std::string::npos) << v;
  EXPECT_NE(v.find(version.string()), std::string::npos);
  const auto wrong =
      Write("w.yaml", "format: handtrack.hand_shape\nversion: 1\n");
  EXPECT_NE(
      ErrorOf([&] { LoadCamera(wrong); }).find("expected 'handtrack.camera'"),
      std::string::npos);
  const auto type = Write("t.yaml",
                          "format: handtrack.hand_shape\nversion: 1\n"
                          "digits: {index: {lengths: [0.1, 0.2]}}\n");
  EXPECT_NE(ErrorOf([&] { LoadHandShape(type); }).find("digits.index.lengths"),
            std::string::npos);
  const auto limits = Write("l.yaml",
                            "format: handtrack.joint_limits\nversion: 1\n"
                            "joints: {pinky_mcp: {flexion: [0, 10]}}\n");
  EXPECT_NE(ErrorOf([&] { LoadJointLimits(limits); }).find("pinky_mcp"),
            std::string::npos);
  const auto rig = Write("r.yaml",
                         "format: handtrack.rig_map\nversion: 1\n"
                         "joints: {wrist: Hand_R, elbow: Arm}\n");
  EXPECT_NE(ErrorOf([&] { LoadRigMap(rig); }).find("elbow"), std::string::npos);
}

TEST_F(ConfigIoTest, PosesRoundTripAndRejectUnknownParameters) {
  const PoseLayout& layout = PoseLayout::Hand();
  const auto path = Write("p.json",
                          R"({"format": "handtrack.pose", "version": 1,
                              "angles": "degrees",
                              "pose": {"translation_z": 0.6,
                                       "index_pip_flexion": 90}})");
  const auto poses = LoadPoses(path);
  ASSERT_EQ(poses.size(), 1u);
  EXPECT_DOUBLE_EQ(poses[0][layout.Find("translation_z")], 0.6);
  EXPECT_NEAR(poses[0][layout.Find("index_pip_flexion")], M_PI / 2, 1e-12);
  WritePoses(dir_ / "out.json", poses);
  const auto back = LoadPoses(dir_ / "out.json");
  EXPECT_LT((back[0] - poses[0]).norm(), 1e-12);
  const auto bad = Write("b.json",
                         R"({"format": "handtrack.pose", "version": 1,
                             "pose": {"index_pip_flex": 1}})");
  EXPECT_NE(ErrorOf([&] { LoadPoses(bad); }).find("index_pip_flex"),
            std::string::npos);
  const auto nan = Write("n.json",
                         R"({"format": "handtrack.pose", "version": 1,
                             "pose": {"rotation_w": 0}})");
  EXPECT_NE(ErrorOf([&] { LoadPoses(nan); }).find("quaternion"),
            std::string::npos);
  const auto trunc = Write("x.json", R"({"format": "handtrack.pose", "vers)");
  EXPECT_NE(ErrorOf([&] { LoadPoses(trunc); }).find("invalid JSON"),
            std::string::npos);
  // Converting 1e300 to int would be undefined behaviour.
  const auto huge = Write("h.json",
                          R"({"format": "handtrack.pose", "version": 1e300,
                              "pose": {}})");
  EXPECT_NE(ErrorOf([&] {
              LoadPoses(huge);
            }).find("h.json: unsupported handtrack.pose version 1e+300"),
            std::string::npos)
      << ErrorOf([&] { LoadPoses(huge); });
  const auto angles = Write("a.json",
                            R"({"format": "handtrack.pose", "version": 1,
                                "angles": 3, "pose": {}})");
  EXPECT_NE(ErrorOf([&] { LoadPoses(angles); }).find("a.json: angles must be"),
            std::string::npos);
}

}  // namespace
}  // namespace handtrack
