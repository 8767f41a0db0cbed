#include "handtrack/io/datasets/joint_map.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <fstream>

#include "handtrack/io/datasets/public_dataset.h"
#include "handtrack/util/error.h"

namespace handtrack {
namespace {
namespace fs = std::filesystem;

// 21 keypoints of a roughly hand-shaped, non-degenerate layout.
Eigen::Matrix3Xd Keypoints() {
  Eigen::Matrix3Xd k(3, 21);
  k.col(0) = Eigen::Vector3d(0, 0, 0.5);
  for (int d = 0; d < 5; ++d) {
    for (int s = 0; s < 4; ++s) {
      k.col(1 + 4 * d + s) =
          Eigen::Vector3d(0.04 - 0.02 * d, 0.05 + 0.025 * s, 0.5 + 0.003 * s);
    }
  }
  return k;
}

class JointMapTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / "handtrack_joint_map_test";
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string LoadError(const std::string& body) {
    const fs::path path = dir_ / "map.yaml";
    std::ofstream(path) << "format: handtrack.joint_map\nversion: 1\n" << body;
    try {
      LoadJointMap(path);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

TEST_F(JointMapTest, ShippedMapsCoverEachDatasetsJoints) {
  const Eigen::Matrix3Xd k = Keypoints();
  for (const std::string& name : DatasetLayoutNames()) {
    const JointMap map = ResolveJointMap(name);
    const Eigen::Matrix3Xd p = map.Apply(k);
    EXPECT_EQ(size_t(p.cols()),
              DatasetJointNames(ParseDatasetLayout(name)).size())
        << name;
    EXPECT_FALSE(map.has_offsets) << name;
  }
  // Ours is the identity; MSRA moves the thumb to the end.
  EXPECT_TRUE(ResolveJointMap("handtrack").Apply(k).isApprox(k));
  const Eigen::Matrix3Xd msra = ResolveJointMap("msra").Apply(k);
  EXPECT_TRUE(msra.col(1).isApprox(k.col(5)));   // index_mcp
  EXPECT_TRUE(msra.col(17).isApprox(k.col(1)));  // thumb "mcp" = our CMC
  EXPECT_TRUE(msra.col(20).isApprox(k.col(4)));  // thumb tip
  // ICVL's palm: halfway from the wrist to the middle MCP.
  const Eigen::Matrix3Xd icvl = ResolveJointMap("icvl").Apply(k);
  EXPECT_TRUE(icvl.col(0).isApprox(0.5 * (k.col(0) + k.col(9))));
}

TEST_F(JointMapTest, HandFrameIsARotationThatFollowsTheHand) {
  const Eigen::Matrix3Xd k = Keypoints();
  const Eigen::Matrix3d r = HandFrame(k);
  EXPECT_TRUE((r.transpose() * r).isIdentity(1e-12));
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
  const Eigen::Matrix3d turn =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
  const Eigen::Matrix3Xd moved =
      (turn * k).colwise() + Eigen::Vector3d(0.1, -0.2, 0.3);
  EXPECT_TRUE(HandFrame(moved).isApprox(turn * r, 1e-12));
}

TEST_F(JointMapTest, FittedOffsetsRecoverAFixedDisplacement) {
  JointMap map = ResolveJointMap("icvl");
  const Eigen::Vector3d shift(0.004, -0.01, 0.007);  // hand frame
  std::vector<Eigen::Matrix3Xd> estimates, truths;
  for (int f = 0; f < 5; ++f) {
    const Eigen::Matrix3d turn =
        Eigen::AngleAxisd(0.3 * f, Eigen::Vector3d::UnitZ()).matrix();
    const Eigen::Matrix3Xd k = turn * Keypoints();
    estimates.push_back(k);
    truths.push_back(map.Apply(k).colwise() + HandFrame(k) * shift);
  }
  estimates.push_back(Eigen::Matrix3Xd());  // a frame without estimate
  truths.push_back(truths.back());
  // A tracking failure: 10 cm off, left out by the error bound.
  estimates.push_back(Keypoints().colwise() + Eigen::Vector3d(0.1, 0, 0));
  truths.push_back(map.Apply(Keypoints()));
  JointMap unbounded = map;
  EXPECT_EQ(FitJointOffsets(estimates, truths, &unbounded), 6);
  EXPECT_FALSE(unbounded.joints[0].offset.isApprox(shift, 1e-3));
  EXPECT_EQ(FitJointOffsets(estimates, truths, &map, 0.02), 5);
  ASSERT_TRUE(map.has_offsets);
  for (const JointMapEntry& e : map.joints) {
    EXPECT_TRUE(e.offset.isApprox(shift, 1e-9)) << e.name;
  }
  EXPECT_LT((map.Apply(estimates[2]) - truths[2]).norm(), 1e-9);
  EXPECT_GT((map.Apply(estimates[2], false) - truths[2]).norm(), 1e-3);
  // Saved and read back, offsets included.
  SaveJointMap(map, dir_ / "fitted.yaml");
  const JointMap back = LoadJointMap(dir_ / "fitted.yaml");
  EXPECT_TRUE(back.has_offsets);
  EXPECT_EQ(back.dataset, "icvl");
  EXPECT_TRUE(
      back.Apply(estimates[2]).isApprox(map.Apply(estimates[2]), 1e-12));
}

TEST_F(JointMapTest, BadMapsNameTheFileAndField) {
  std::string msg =
      LoadError("dataset: msra\njoints:\n  - {name: wrist, from: elbow}\n");
  EXPECT_NE(msg.find("map.yaml"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'elbow' is not one of our 21 keypoints"),
            std::string::npos)
      << msg;
  msg = LoadError(
      "dataset: msra\njoints:\n  - {name: wrist, from: {wrist: 0.5, "
      "index_mcp: 0.2}}\n");
  EXPECT_NE(msg.find("weights sum to 0.7"), std::string::npos) << msg;
  msg = LoadError("dataset: msra\njoints:\n  - {name: wrist, from: wrist}\n");
  EXPECT_NE(msg.find("joints must be msra's, in its order"), std::string::npos)
      << msg;
  msg = LoadError("dataset: bighand\njoints: []\n");
  EXPECT_NE(msg.find("unknown dataset layout 'bighand'"), std::string::npos)
      << msg;
}

}  // namespace
}  // namespace handtrack
