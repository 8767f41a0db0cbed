#include "handtrack/dataset/synthetic_benchmark.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "handtrack/dataset/test_data.h"
#include "handtrack/geometry/rotation.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/data_path.h"
#include "handtrack/io/depth_io.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"

namespace handtrack {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

class SyntheticBenchmarkTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / "handtrack_synthetic_benchmark_test";
    fs::remove_all(dir_);
    in_ = TestGeneratorInputs(0, true);
    options_.count = 6;
    options_.prior.far_depth = 2.0;
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::vector<json> Truth(const fs::path& out) {
    std::vector<json> lines;
    std::stringstream in(ReadTextFile(out / "ground_truth.jsonl"));
    std::string line;
    while (std::getline(in, line)) lines.push_back(json::parse(line));
    return lines;
  }
  fs::path dir_;
  GeneratorInputs in_;
  SyntheticBenchmarkOptions options_;
};

TEST_F(SyntheticBenchmarkTest, WritesFramesGroundTruthAndManifest) {
  const fs::path out = dir_ / "synthetic";
  BuildSyntheticBenchmark(in_, options_, out);
  const json manifest = json::parse(ReadTextFile(out / "manifest.json"));
  EXPECT_EQ(manifest["format"], "handtrack.benchmark");
  EXPECT_EQ(manifest["kind"], "synthetic");
  EXPECT_EQ(manifest["count"], 6);
  EXPECT_EQ(manifest["seed"], 2002);
  const auto truth = Truth(out);
  ASSERT_EQ(truth.size(), 6u);
  int perturbed = 0;
  for (const auto& t : truth) {
    const DepthImage depth =
        ReadDepthPng16(out / t["depth"].get<std::string>(), 10.0f);
    EXPECT_EQ(depth.width(), 512);
    long valid = 0;
    for (float z : depth.pixels()) valid += z < 10.0f;
    EXPECT_GE(valid, 50);
    const auto pose = t["pose"].get<std::vector<double>>();
    const auto start = t["start_pose"].get<std::vector<double>>();
    ASSERT_EQ(pose.size(), 74u);
    ASSERT_EQ(t["joints"].size(), 21u);
    const Eigen::Quaterniond q(pose[6], pose[7], pose[8], pose[9]);
    const Eigen::Quaterniond qs(start[6], start[7], start[8], start[9]);
    if (t["start"] == "perturbed") {
      ++perturbed;
      EXPECT_LT(RotationAngle(q, qs), 50.0 * M_PI / 180.0);
      EXPECT_LT(std::abs(pose[5] - start[5]), 0.1);
    }
  }
  EXPECT_EQ(perturbed, 3);

  // The reader gives back what was written.
  const SyntheticBenchmark read = ReadSyntheticBenchmark(out);
  ASSERT_EQ(read.frames.size(), 6u);
  EXPECT_EQ(read.camera.width, 512);
  EXPECT_EQ(read.frames[1].index, 1);
  EXPECT_EQ(read.frames[1].start, truth[1]["start"].get<std::string>());
  EXPECT_EQ(read.frames[1].joints.cols(), 21);
  EXPECT_DOUBLE_EQ(read.frames[1].joints(2, 3),
                   truth[1]["joints"][3][2].get<double>());
  EXPECT_EQ(read.frames[1].start_pose.size(), 74);
  fs::remove(read.frames[2].depth);
  EXPECT_THROW(ReadSyntheticBenchmark(out), Error);
  EXPECT_THROW(ReadSyntheticBenchmark(dir_ / "absent"), Error);
}

TEST_F(SyntheticBenchmarkTest, SeededBySplit) {
  BuildSyntheticBenchmark(in_, options_, dir_ / "a");
  BuildSyntheticBenchmark(in_, options_, dir_ / "b");
  EXPECT_EQ(ReadTextFile(dir_ / "a/ground_truth.jsonl"),
            ReadTextFile(dir_ / "b/ground_truth.jsonl"));
  EXPECT_EQ(ReadTextFile(dir_ / "a/frames/000003.png"),
            ReadTextFile(dir_ / "b/frames/000003.png"));
  options_.split = "validation";
  BuildSyntheticBenchmark(in_, options_, dir_ / "v");
  EXPECT_NE(ReadTextFile(dir_ / "a/ground_truth.jsonl"),
            ReadTextFile(dir_ / "v/ground_truth.jsonl"));
}

// Malformed ground truth (found by review for the fuzz target
// synthetic_benchmark): const JSON operator[] does not check its index, and
// get<long>() of 1e300 is undefined behaviour.
TEST_F(SyntheticBenchmarkTest, MalformedGroundTruthIsAnErrorNamingTheLine) {
  const fs::path out = dir_ / "bad";
  fs::create_directories(out / "frames");
  WriteTextFile(out / "frames/000000.png", "");
  WriteTextFile(out / "manifest.json",
                R"({"format": "handtrack.benchmark", "kind": "synthetic"})");
  auto error_for = [&](const std::string& line) {
    WriteTextFile(out / "ground_truth.jsonl", line + "\n");
    try {
      ReadSyntheticBenchmark(out);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string good_start =
      R"({"depth": "frames/000000.png", "start": "random", "start_pose": [0], )";
  const std::string where = (out / "ground_truth.jsonl").string() + ":1: ";
  EXPECT_NE(error_for(good_start + R"("frame": 0, "joints": [[1]]})")
                .find(where + "joints[0] is not [x, y, z]"),
            std::string::npos);
  EXPECT_NE(error_for(good_start + R"("frame": 0, "joints": 5})")
                .find(where + "joints is not an array"),
            std::string::npos);
  EXPECT_NE(error_for(good_start + R"("frame": 1e300, "joints": []})")
                .find(where + "frame is not an integer"),
            std::string::npos);
  EXPECT_NE(error_for(good_start + R"("frame": 0, "joints": [["a", 1, 2]]})")
                .find(where + "joints[0][0] is not a number"),
            std::string::npos);
}

TEST_F(SyntheticBenchmarkTest, BadOptionsLeaveNothing) {
  options_.count = 0;
  EXPECT_THROW(BuildSyntheticBenchmark(in_, options_, dir_ / "x"), Error);
  options_.count = 4;
  options_.split = "train";
  EXPECT_THROW(BuildSyntheticBenchmark(in_, options_, dir_ / "x"), Error);
  EXPECT_FALSE(fs::exists(dir_ / "x"));
}

}  // namespace
}  // namespace handtrack
