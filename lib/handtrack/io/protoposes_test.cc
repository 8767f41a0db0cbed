// The shipped proto-poses (protoposes/*.yaml) load, sample within the joint
// limits and look like their names.
#include <gtest/gtest.h>

#include "handtrack/hand/hand_shape.h"
#include "handtrack/hand/kinematics.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/data_path.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"
#include "handtrack/util/random.h"

namespace handtrack {
namespace {
namespace fs = std::filesystem;

// Mean distance of the four fingertips from the wrist (model frame).
double MeanTipReach(const Skeleton& skeleton, const Eigen::VectorXd& theta) {
  const auto frames = ForwardKinematics(skeleton, PoseLayout::Hand(), theta);
  double sum = 0.0;
  for (const char* tip :
       {"index_tip", "middle_tip", "ring_tip", "little_tip"}) {
    sum += frames[FindJoint(tip)].translation().norm();
  }
  return sum / 4.0;
}

TEST(ProtoPoses, ShippedSetIsThePapersSix) {
  const std::vector<ProtoPose> protos = DefaultProtoPoses();
  const std::vector<std::string> names = {"open",     "flat",      "closed",
                                          "pointing", "half_open", "pinching"};
  ASSERT_EQ(protos.size(), names.size());
  for (size_t i = 0; i < names.size(); ++i) {
    EXPECT_EQ(protos[i].name, names[i]);
    EXPECT_EQ(protos[i].id, int(i));
  }
  EXPECT_TRUE(protos[5].pinch);
}

TEST(ProtoPoses, SamplesStayWithinJointLimitsAndMatchTheirNames) {
  const std::vector<ProtoPose> protos = DefaultProtoPoses();
  const JointLimits limits = DefaultJointLimits();
  const Skeleton skeleton = BuildSkeleton(DefaultHandShape());
  const PoseLayout& layout = PoseLayout::Hand();
  std::vector<double> reach(protos.size(), 0.0);
  int pinch_contacts = 0;
  const int n = 200;
  for (size_t p = 0; p < protos.size(); ++p) {
    Rng rng(11, p);
    for (int i = 0; i < n; ++i) {
      Eigen::VectorXd theta = layout.RestPose();
      SampleProtoPose(protos[p], skeleton, limits, rng, &theta);
      ASSERT_TRUE(limits.Contains(layout, theta)) << protos[p].name;
      reach[p] += MeanTipReach(skeleton, theta) / n;
      if (protos[p].pinch) {
        pinch_contacts += ThumbIndexTipDistance(skeleton, theta) < 0.015;
      }
    }
  }
  // Fists are compact, open and flat hands are not, half-open in between.
  EXPECT_LT(reach[2], 0.75 * reach[0]);
  EXPECT_LT(reach[2], reach[4]);
  EXPECT_LT(reach[4], reach[0]);
  EXPECT_GT(reach[1], 0.95 * reach[0]);
  EXPECT_GE(pinch_contacts, 0.9 * n);
}

TEST(ProtoPoses, BadFilesAreClearErrors) {
  const fs::path dir = fs::temp_directory_path() / "handtrack_protoposes_test";
  fs::remove_all(dir);
  auto error_of = [](const fs::path& p) {
    try {
      LoadProtoPose(p);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string head("format: handtrack.protopose\nversion: 1\nid: 0\n");
  WriteTextFile(dir / "a.yaml",
                head + "joints: {pinky_mcp: {flexion: [1, 1]}}\n");
  EXPECT_NE(error_of(dir / "a.yaml").find("pinky_mcp"), std::string::npos);
  WriteTextFile(dir / "b.yaml",
                head + "joints: {\"*_pip\": {flexion: [1, -1]}}\n");
  EXPECT_NE(error_of(dir / "b.yaml").find("jitter >= 0"), std::string::npos);
  WriteTextFile(dir / "c.yaml",
                head + "curl: {toes: {range: [0, 1], flexion: [1, 1, 1]}}\n");
  EXPECT_NE(error_of(dir / "c.yaml").find("toes"), std::string::npos);
  fs::remove_all(dir);
  WriteTextFile(dir / "x.yaml", head);
  WriteTextFile(dir / "y.yaml", head);
  try {
    LoadProtoPoses(dir);
    ADD_FAILURE() << "duplicate ids accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("ids must be"), std::string::npos);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace handtrack
