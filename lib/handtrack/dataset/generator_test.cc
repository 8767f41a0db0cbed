#include "handtrack/dataset/generator.h"

#include <H5Cpp.h>
#include <gtest/gtest.h>

#include <fstream>

#include "handtrack/dataset/test_data.h"
#include "handtrack/hand/shape_sampler.h"
#include "handtrack/hand/skeleton.h"
#include "handtrack/io/config_io.h"
#include "handtrack/io/data_path.h"
#include "handtrack/mesh/test_hand.h"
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

// Two random hands far apart in size (coarse meshes, about 0.1 s each).
std::vector<HandModel> TwoRandomHands() {
  static const std::vector<HandModel> hands = [] {
    MeshBuildOptions mesh;
    mesh.voxel_size = 0.002;
    ShapeDistribution small, large;
    small.scale_min = small.scale_max = 0.7;
    large.scale_min = large.scale_max = 1.15;
    return std::vector<HandModel>{
        BuildHandModel(SampleHandShape(DefaultHandShape(), small, 3), mesh),
        BuildHandModel(SampleHandShape(DefaultHandShape(), large, 4), mesh)};
  }();
  return hands;
}

// The wrist-to-middle-MCP distance: the hand's size, whatever the pose.
double PalmLength(const Eigen::Matrix3Xf& joints) {
  return (joints.col(0) - joints.col(9)).cast<double>().norm();
}

TEST(Generator, ShapeVariedSamplesUseTheirOwnHand) {
  GeneratorInputs in = Inputs(2);
  in.hands = TwoRandomHands();
  const GeneratorOptions o = SmallOptions();
  const auto one = Generate(in, o, 0, o.count);
  // Deterministic whatever the threads, batches and ranges.
  GeneratorInputs single = in;
  single.render.num_threads = 1;
  GeneratorOptions other_batch = o;
  other_batch.batch_size = 5;
  ExpectSame(one, Generate(single, other_batch, 0, o.count));
  auto split = Generate(in, o, 0, 10);
  const auto rest = Generate(in, o, 10, o.count);
  split.insert(split.end(), rest.begin(), rest.end());
  ExpectSame(one, split);

  // Each sample's keypoints are those of the hand ShapeOfSample names, and
  // both hands are used.
  const double palm[2] = {
      PalmLength(KeypointPositions(ForwardKinematics(in.hands[0].skeleton,
                                                     in.hands[0].layout(),
                                                     one[0].theta))
                     .cast<float>()),
      PalmLength(KeypointPositions(ForwardKinematics(in.hands[1].skeleton,
                                                     in.hands[1].layout(),
                                                     one[0].theta))
                     .cast<float>())};
  ASSERT_GT(palm[1], palm[0] * 1.4);
  int used[2] = {0, 0};
  for (long i = 0; i < o.count; ++i) {
    const int h = ShapeOfSample(o.seed, i, 2);
    ++used[h];
    EXPECT_NEAR(PalmLength(one[size_t(i)].joints), palm[h], 1e-5) << i;
  }
  EXPECT_GT(used[0], 0);
  EXPECT_GT(used[1], 0);
  // The small hand covers fewer pixels than the large one at a similar
  // depth; checked through the box size per metre of depth.
  double box_per_depth[2] = {0, 0};
  for (long i = 0; i < o.count; ++i) {
    const int h = ShapeOfSample(o.seed, i, 2);
    box_per_depth[h] += one[size_t(i)].box.Width() *
                        PoseLayout::Translation(one[size_t(i)].theta).z() /
                        used[h];
  }
  EXPECT_LT(box_per_depth[0], box_per_depth[1]);

  // With base_share, some samples are the base model's.
  GeneratorOptions mixed = o;
  mixed.base_share = 0.5;
  const auto with_base = Generate(in, mixed, 0, o.count);
  const double base_palm = PalmLength(
      KeypointPositions(ForwardKinematics(in.model.skeleton, in.model.layout(),
                                          with_base[0].theta))
          .cast<float>());
  int base = 0;
  for (long i = 0; i < o.count; ++i) {
    const int h = ShapeOfSample(o.seed, i, 2, 0.5);
    base += h < 0;
    EXPECT_NEAR(PalmLength(with_base[size_t(i)].joints),
                h < 0 ? base_palm : palm[h], 1e-5)
        << i;
  }
  EXPECT_GT(base, 0);
  EXPECT_LT(base, o.count);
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
  EXPECT_NE(ErrorOf([&] {
              GenerateTrainingSet(in, o, "{\"a\": 1}", path);
            }).find("pass --resume"),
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

TEST_F(TrainingSetFileTest, JoiningKeepsFilesTheWriterDidNotMake) {
  const GeneratorInputs in = Inputs(0);
  const GeneratorOptions o = SmallOptions();
  const fs::path path = dir_ / "set.h5";
  const fs::path partial = dir_ / "set.h5.partial";
  GenerateTrainingSet(in, o, "{}", dir_ / "whole.h5");
  {
    TrainingSetInfo info = TrainingSetReader(dir_ / "whole.h5").info();
    TrainingSetWriter writer(path, info, WriteMode::kResumable);
    writer.Write(0, Generate(in, o, 0, 5));
    writer.SetCompleted(5);
  }
  // Someone keeps notes in the folder; joining removes only the segments.
  WriteTextFile(partial / "notes.txt", "mine");
  GenerateTrainingSet(in, o, "{}", path, nullptr, Shard(), true);
  EXPECT_EQ(TrainingSetReader(path).info().count, o.count);
  EXPECT_EQ(ReadTextFile(partial / "notes.txt"), "mine");
  for (const auto& e : fs::directory_iterator(partial)) {
    EXPECT_EQ(e.path().filename(), "notes.txt");
  }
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
  // Files on which HDF5 1.10.8 itself crashes or allocates gigabytes
  // (fuzz/known/, docs/reliability.md): errors naming the file.
  for (const auto& k : fs::directory_iterator(DataDir() / "fuzz/known")) {
    if (k.path().extension() != ".h5") continue;
    e = ErrorOf([&] { TrainingSetReader r(k.path()); });
    EXPECT_NE(e.find("cannot read training set " + k.path().string()),
              std::string::npos)
        << e;
  }
  e = ErrorOf([&] { TrainingSetReader r(dir_ / "missing.h5"); });
  EXPECT_NE(e.find("not found"), std::string::npos) << e;
  const fs::path text = dir_ / "text.h5";
  WriteTextFile(text, "hello");
  e = ErrorOf([&] { TrainingSetReader r(text); });
  EXPECT_NE(e.find("not an HDF5 file"), std::string::npos) << e;
}

// Writes one element (coordinates `at`) of dataset `name` in place.
template <typename T>
void Overwrite(const fs::path& path, const std::string& name,
               const std::vector<hsize_t>& at, const H5::PredType& type,
               T value) {
  H5::H5File file(path.string(), H5F_ACC_RDWR);
  H5::DataSet dataset = file.openDataSet(name);
  H5::DataSpace space = dataset.getSpace();
  space.selectElements(H5S_SELECT_SET, 1, at.data());
  const hsize_t one = 1;
  dataset.write(&value, type, H5::DataSpace(1, &one), space);
}

// Labels and indices read from a file index tables downstream (layer 2's
// proto-pose histograms, the rotation bins, part classes): out of range,
// they must be errors naming the file and the sample, not wild reads.
TEST_F(TrainingSetFileTest, OutOfRangeLabelsAreClearErrors) {
  const GeneratorInputs in = Inputs(0);
  GeneratorOptions o = SmallOptions();
  o.count = 8;
  const fs::path good = dir_ / "good.h5";
  GenerateTrainingSet(in, o, "{}", good);
  const int labels = NumPartLabels();
  struct Case {
    const char* dataset;
    std::vector<hsize_t> at;
    int32_t value;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {"proto_pose",
       {3},
       1 << 30,
       "sample 3: proto_pose 1073741824 out of range [0, 6)"},
      {"proto_pose", {5}, -7, "sample 5: proto_pose -7 out of range [0, 6)"},
      {"rotation_bin",
       {0},
       128,
       "sample 0: rotation_bin 128 out of range [0, 128)"},
      {"rotation_bin",
       {7},
       -1,
       "sample 7: rotation_bin -1 out of range [0, 128)"},
      {"labels",
       {2, 5, 6},
       200,
       StrCat("sample 2: labels pixel ", 5 * o.roi_size + 6,
              ": part label 200 out of range [0, ", labels, ")")},
  };
  for (const Case& c : cases) {
    const fs::path bad = dir_ / "bad.h5";
    fs::copy_file(good, bad, fs::copy_options::overwrite_existing);
    if (std::string(c.dataset) == "labels") {
      Overwrite(bad, c.dataset, c.at, H5::PredType::NATIVE_UINT8,
                uint8_t(c.value));
    } else {
      Overwrite(bad, c.dataset, c.at, H5::PredType::NATIVE_INT32, c.value);
    }
    TrainingSetReader reader(bad);
    const std::string e = ErrorOf([&] { reader.Read(0, o.count); });
    EXPECT_NE(e.find(bad.string() + ": " + c.expected), std::string::npos)
        << c.dataset << ": " << e;
  }
  // Reads that leave the bad sample out still work.
  const fs::path bad = dir_ / "bad.h5";
  fs::copy_file(good, bad, fs::copy_options::overwrite_existing);
  Overwrite(bad, "proto_pose", {7}, H5::PredType::NATIVE_INT32, 99);
  EXPECT_EQ(TrainingSetReader(bad).Read(0, 7).size(), 7u);
}

TEST_F(TrainingSetFileTest, OutOfRangeFrameLabelsAreClearErrors) {
  const GeneratorInputs in = Inputs(0);
  GeneratorOptions o = SmallOptions();
  o.count = 2;
  o.full_frames = true;
  const fs::path path = dir_ / "frames.h5";
  GenerateTrainingSet(in, o, "{}", path);
  Overwrite(path, "frame_labels", {1, 0, 3}, H5::PredType::NATIVE_UINT8,
            uint8_t(255));
  const std::string e =
      ErrorOf([&] { TrainingSetReader(path).Read(0, o.count); });
  EXPECT_NE(e.find(path.string() + ": sample 1: frame_labels pixel 3: part "
                                   "label 255 out of range"),
            std::string::npos)
      << e;
}

TEST_F(TrainingSetFileTest, BadHeadersAreClearErrors) {
  const GeneratorInputs in = Inputs(0);
  GeneratorOptions o = SmallOptions();
  o.count = 4;
  const fs::path good = dir_ / "good.h5";
  GenerateTrainingSet(in, o, "{}", good);
  auto with_attribute = [&](const char* name, int64_t value) {
    const fs::path bad = dir_ / "bad.h5";
    fs::copy_file(good, bad, fs::copy_options::overwrite_existing);
    H5::H5File file(bad.string(), H5F_ACC_RDWR);
    H5::Attribute a = file.openGroup("/").openAttribute(name);
    a.write(H5::PredType::NATIVE_INT64, &value);
    return bad;
  };
  fs::path bad = with_attribute("roi_size", -32);
  std::string e = ErrorOf([&] { TrainingSetReader r(bad); });
  EXPECT_NE(e.find(bad.string()), std::string::npos) << e;
  EXPECT_NE(e.find("roi_size -32 out of range"), std::string::npos) << e;
  bad = with_attribute("first_index", int64_t(1) << 62);
  e = ErrorOf([&] { TrainingSetReader r(bad); });
  EXPECT_NE(e.find("do not fit"), std::string::npos) << e;
  // A header claiming 2^40 samples (extents are checked against what the
  // file stores, not allocated).
  bad = dir_ / "bad.h5";
  fs::copy_file(good, bad, fs::copy_options::overwrite_existing);
  {
    H5::H5File file(bad.string(), H5F_ACC_RDWR);
    const hsize_t dims[2] = {hsize_t(1) << 40, 4};
    const hsize_t max_dims[2] = {H5S_UNLIMITED, 4};
    const hsize_t chunk[2] = {64, 4};
    H5::DSetCreatPropList props;
    props.setChunk(2, chunk);
    file.unlink("rotation_bins");
    file.createDataSet("rotation_bins", H5::PredType::NATIVE_DOUBLE,
                       H5::DataSpace(2, dims, max_dims), props);
  }
  e = ErrorOf([&] { TrainingSetReader r(bad); });
  EXPECT_NE(e.find(bad.string()), std::string::npos) << e;
  EXPECT_NE(e.find("rotation_bins' claims 4398046511104 elements"),
            std::string::npos)
      << e;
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
