#include "handtrack/dataset/generator.h"

#include <gtest/gtest.h>

#include <fstream>

#include "handtrack/dataset/test_data.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/data_path.h"
#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"

namespace handtrack {
namespace {
namespace fs = std::filesystem;

GeneratorInputs Inputs(int threads) {
  return TestGeneratorInputs(threads, true);
}

GeneratorOptions SmallOptions() {
  GeneratorOptions o;
  o.count = 24;
  o.roi_size = 32;
  o.batch_size = 8;
  o.prior.far_depth = 2.0;  // keeps the test's hands a few pixels large
  return o;
}

std::vector<TrainingSample> Generate(const GeneratorInputs& in,
                                     const GeneratorOptions& o, long begin,
                                     long end) {
  std::vector<TrainingSample> all;
  GenerateSamples(in, o, begin, end,
                  [&](long first, const std::vector<TrainingSample>& s) {
                    EXPECT_EQ(first, begin + long(all.size()));
                    all.insert(all.end(), s.begin(), s.end());
                  });
  return all;
}

void ExpectSame(const std::vector<TrainingSample>& a,
                const std::vector<TrainingSample>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].roi_depth, b[i].roi_depth) << i;
    EXPECT_EQ(a[i].roi_labels, b[i].roi_labels) << i;
    EXPECT_EQ(a[i].box, b[i].box) << i;
    EXPECT_EQ(a[i].theta, b[i].theta) << i;
    EXPECT_EQ(a[i].joints, b[i].joints) << i;
    EXPECT_EQ(a[i].rotation_bin, b[i].rotation_bin) << i;
    EXPECT_EQ(a[i].proto_pose, b[i].proto_pose) << i;
  }
}

TEST(Generator, SameSamplesWhateverTheThreadsBatchesAndRanges) {
  const GeneratorOptions o = SmallOptions();
  const auto one = Generate(Inputs(1), o, 0, o.count);
  const auto two = Generate(Inputs(2), o, 0, o.count);
  ExpectSame(one, two);
  GeneratorOptions other_batch = o;
  other_batch.batch_size = 5;
  ExpectSame(one, Generate(Inputs(2), other_batch, 0, o.count));
  auto split = Generate(Inputs(2), o, 0, 10);
  const auto rest = Generate(Inputs(2), o, 10, o.count);
  split.insert(split.end(), rest.begin(), rest.end());
  ExpectSame(one, split);
}

TEST(Generator, SamplesAreConsistent) {
  const GeneratorInputs in = Inputs(0);
  const GeneratorOptions o = SmallOptions();
  const auto samples = Generate(in, o, 0, o.count);
  const RotationBins& bins = RotationBins::Default();
  std::vector<int> protos(in.proto_poses.size(), 0);
  for (const auto& t : samples) {
    ASSERT_EQ(t.roi_depth.width(), o.roi_size);
    EXPECT_NEAR(t.box.Width(), t.box.Height(), 1e-9);
    EXPECT_TRUE(in.limits.Contains(PoseLayout::Hand(), t.theta));
    EXPECT_EQ(t.rotation_bin, bins.Nearest(PoseLayout::Rotation(t.theta)));
    long hand = 0, valid = 0;
    for (size_t k = 0; k < t.roi_labels.size(); ++k) {
      hand += t.roi_labels.data()[k] >= kLabelPalm;
      valid += t.roi_depth.data()[k] < in.render.background_depth;
    }
    EXPECT_GT(hand, 0);
    EXPECT_GT(valid, 0);
    // The wrist keypoint is the pose's translation.
    EXPECT_LT(
        (t.joints.col(0).cast<double>() - PoseLayout::Translation(t.theta))
            .norm(),
        1e-5);
    protos[t.proto_pose]++;
  }
  int used = 0;
  for (int c : protos) used += c > 0;
  EXPECT_GE(used, 4);
}

class TrainingSetFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / "handtrack_training_set_test";
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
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

TEST_F(TrainingSetFileTest, RoundTripsThroughHdf5) {
  const GeneratorInputs in = Inputs(0);
  const GeneratorOptions o = SmallOptions();
  const fs::path path = dir_ / "train.h5";
  const GeneratorSummary summary =
      GenerateTrainingSet(in, o, "{\"seed\": 1}", path);
  EXPECT_EQ(summary.samples, o.count);
  TrainingSetReader reader(path);
  EXPECT_EQ(reader.info().count, o.count);
  EXPECT_EQ(reader.info().roi_size, o.roi_size);
  EXPECT_EQ(reader.info().rotation_bins.size(), 128u);
  EXPECT_EQ(reader.info().pose_names, PoseLayout::Hand().Names());
  EXPECT_EQ(reader.info().proto_pose_names.size(), 6u);
  EXPECT_EQ(reader.info().camera.width, 512);
  EXPECT_EQ(reader.info().config_json, "{\"seed\": 1}");
  ExpectSame(reader.Read(0, o.count), Generate(in, o, 0, o.count));
  for (const auto& e : fs::directory_iterator(dir_)) {
    EXPECT_EQ(e.path().filename(), "train.h5");  // no temporaries left
  }
}

TEST_F(TrainingSetFileTest, FullFramesRoundTripInMillimetres) {
  const GeneratorInputs in = Inputs(0);
  GeneratorOptions o = SmallOptions();
  o.count = 5;
  o.full_frames = true;
  GenerateTrainingSet(in, o, "{}", dir_ / "frames.h5");
  TrainingSetReader reader(dir_ / "frames.h5");
  EXPECT_TRUE(reader.info().full_frames);
  const auto read = reader.Read(0, 5);
  const auto made = Generate(in, o, 0, 5);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(read[i].frame_labels, made[i].frame_labels);
    ASSERT_EQ(read[i].frame_depth.size(), size_t(512 * 424));
    for (size_t k = 0; k < read[i].frame_depth.size(); ++k) {
      ASSERT_NEAR(read[i].frame_depth.data()[k], made[i].frame_depth.data()[k],
                  0.0005f);
    }
    ExpectSame({read[i]}, {made[i]});
  }
}

TEST_F(TrainingSetFileTest, MergedShardsEqualASingleRun) {
  const GeneratorInputs in = Inputs(0);
  const GeneratorOptions o = SmallOptions();
  GenerateTrainingSet(in, o, "{}", dir_ / "whole.h5");
  std::vector<fs::path> shards;
  for (int k : {2, 0, 1}) {  // any order
    shards.push_back(dir_ / ("shard" + std::to_string(k) + ".h5"));
    GenerateTrainingSet(in, o, "{}", shards.back(), nullptr, Shard{k, 3});
  }
  EXPECT_EQ(TrainingSetReader(shards[1]).info().first_index, 0);
  EXPECT_EQ(TrainingSetReader(shards[0]).info().first_index, 16);
  MergeTrainingSets(shards, dir_ / "merged.h5");
  TrainingSetReader whole(dir_ / "whole.h5"), merged(dir_ / "merged.h5");
  EXPECT_EQ(merged.info().count, whole.info().count);
  EXPECT_EQ(merged.info().first_index, 0);
  EXPECT_EQ(merged.info().config_json, whole.info().config_json);
  ExpectSame(merged.Read(0, o.count), whole.Read(0, o.count));
  // A missing shard is an error and leaves no output.
  EXPECT_NE(ErrorOf([&] {
              MergeTrainingSets({shards[0], shards[1]}, dir_ / "bad.h5");
            }).find("missing"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(dir_ / "bad.h5"));
}

TEST_F(TrainingSetFileTest, ResumedRunEqualsAnUninterruptedOne) {
  const GeneratorInputs in = Inputs(0);
  const GeneratorOptions o = SmallOptions();
  GenerateTrainingSet(in, o, "{\"a\": 1}", dir_ / "whole.h5");
  const fs::path path = dir_ / "resumed.h5";
  {
    // A run killed after 13 samples: what GenerateTrainingSet leaves when
    // the process dies (the writer is never closed).
    TrainingSetInfo info = TrainingSetReader(dir_ / "whole.h5").info();
    TrainingSetWriter writer(path, info, WriteMode::kResumable);
    writer.Write(0, Generate(in, o, 0, 13));
    writer.SetCompleted(13);
  }
  ASSERT_TRUE(fs::is_directory(dir_ / "resumed.h5.partial"));
  EXPECT_FALSE(fs::exists(path));
  // A fresh run does not start over the interrupted one's samples.
  EXPECT_NE(ErrorOf([&] { GenerateTrainingSet(in, o, "{\"a\": 1}", path); })
                .find("pass --resume"),
            std::string::npos);
  // A different configuration does not resume it.
  EXPECT_NE(ErrorOf([&] {
              GenerateTrainingSet(in, o, "{\"a\": 2}", path, nullptr, Shard(),
                                  true);
            }).find("different configuration"),
            std::string::npos);
  GenerateTrainingSet(in, o, "{\"a\": 1}", path, nullptr, Shard(), true);
  EXPECT_FALSE(fs::exists(dir_ / "resumed.h5.partial"));
  TrainingSetReader whole(dir_ / "whole.h5"), resumed(path);
  ExpectSame(resumed.Read(0, o.count), whole.Read(0, o.count));
}

TEST_F(TrainingSetFileTest, DamagedFilesAreClearErrors) {
  const GeneratorInputs in = Inputs(0);
  GeneratorOptions o = SmallOptions();
  o.count = 8;
  const fs::path path = dir_ / "train.h5";
  GenerateTrainingSet(in, o, "{}", path);
  const std::string bytes = ReadTextFile(path);
  const fs::path truncated = dir_ / "truncated.h5";
  std::ofstream(truncated, std::ios::binary)
      .write(bytes.data(), bytes.size() / 2);
  std::string e = ErrorOf([&] {
    TrainingSetReader r(truncated);
    r.Read(0, 8);
  });
  EXPECT_NE(e.find(truncated.string()), std::string::npos) << e;
  e = ErrorOf([&] { TrainingSetReader r(dir_ / "missing.h5"); });
  EXPECT_NE(e.find("not found"), std::string::npos) << e;
  const fs::path text = dir_ / "text.h5";
  WriteTextFile(text, "hello");
  e = ErrorOf([&] { TrainingSetReader r(text); });
  EXPECT_NE(e.find("not an HDF5 file"), std::string::npos) << e;
}

TEST_F(TrainingSetFileTest, BadOptionsLeaveNoFile) {
  const GeneratorInputs in = Inputs(0);
  GeneratorOptions o = SmallOptions();
  o.count = -5;
  EXPECT_NE(ErrorOf([&] {
              GenerateTrainingSet(in, o, "{}", dir_ / "a.h5");
            }).find("count must be >= 0"),
            std::string::npos);
  o = SmallOptions();
  o.prior.near_depth = 3.0;
  o.prior.far_depth = 1.0;
  EXPECT_NE(ErrorOf([&] {
              GenerateTrainingSet(in, o, "{}", dir_ / "b.h5");
            }).find("far_depth"),
            std::string::npos);
  EXPECT_TRUE(fs::is_empty(dir_));
}

}  // namespace
}  // namespace handtrack
