#include "handtrack/reinit/reinit_model.h"

#include <H5Cpp.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <map>
#include <numeric>
#include <set>

#include "handtrack/dataset/test_data.h"
#include "handtrack/dataset/training_set.h"
#include "handtrack/geometry/rotation.h"
#include "handtrack/hand/hand_shape.h"
#include "handtrack/hand/kinematics.h"
#include "handtrack/hand/pose_layout.h"
#include "handtrack/image/depth_image.h"
#include "handtrack/io/data_path.h"
#include "handtrack/learn/forest_io.h"
#include "handtrack/render/depth_renderer.h"
#include "handtrack/train/reinit_data.h"
#include "handtrack/train/train_layer1.h"
#include "handtrack/train/train_layer2.h"
#include "handtrack/util/file_util.h"
#include "handtrack/util/random.h"

namespace handtrack {
namespace {

std::filesystem::path MakeTempDirectory(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("handtrack_" + name + "_" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// Rotations within 50 degrees of palm-toward-camera span a handful of bins:
// what a unit test can afford to learn (the full 128-bin problem needs the
// 100k sets of scripts/train_default.sh).
struct SmallSet {
  TrainingSetInfo info;
  ReinitData train, test;
};

ReinitData Generate(long begin, long end, TrainingSetInfo* info_out) {
  const GeneratorInputs in = TestGeneratorInputs();
  GeneratorOptions o = SmallTestOptions(false);
  o.prior.rotation_spread_deg = 50.0;
  TrainingSetInfo info;
  info.roi_size = o.roi_size;
  info.camera = in.camera;
  info.background_depth = in.render.background_depth;
  ReinitData data;
  data.frame = RotationFrame::kView;
  const RotationBins& bins = RotationBins::Default();
  GenerateSamples(in, o, begin, end,
                  [&](long, const std::vector<TrainingSample>& samples) {
                    for (const auto& s : samples) data.Add(info, bins, s);
                  });
  for (const auto& p : in.proto_poses) info.proto_pose_names.push_back(p.name);
  if (info_out) *info_out = info;
  return data;
}

const SmallSet& Data() {
  static const SmallSet set = [] {
    SmallSet s;
    s.train = Generate(0, 1500, &s.info);
    s.test = Generate(5000, 5300, nullptr);
    return s;
  }();
  return set;
}

double MajorityShare(const std::vector<int>& train,
                     const std::vector<int>& test) {
  std::map<int, int> count;
  for (int c : train) ++count[c];
  int best = -1, n = 0;
  for (auto [c, k] : count) {
    if (k > n) best = c, n = k;
  }
  long hits = 0;
  for (int c : test) hits += c == best;
  return double(hits) / double(test.size());
}

double Top1(const Layer1Classifier& l1, const ReinitData& test) {
  long hits = 0;
  for (long i = 0; i < test.size(); ++i) {
    Rng rng(7, uint64_t(i));
    const auto p =
        l1.Predict(test.rois[i], float(test.cameras[i].fx), test.z_bg, rng);
    hits +=
        int(std::max_element(p.begin(), p.end()) - p.begin()) == test.bins[i];
  }
  return double(hits) / double(test.size());
}

Layer1Options SmallLayer1(const std::string& model) {
  Layer1Options o;
  o.kind = ParseLayer1Kind(model);
  o.ferns.num_ferns = 20;
  o.ferns.bits = 8;
  o.forest.num_trees = 3;
  o.forest.max_depth = 14;
  o.forest.candidate_features = 24;
  o.forest.candidate_thresholds = 4;
  o.jungle.candidate_features = 16;
  o.jungle.lsearch_iterations = 2;
  o.jungle.num_dags = 3;
  o.jungle.max_width = 128;
  o.jungle.max_depth = 14;
  o.pixels.train_pixels = 24;
  o.pixels.test_pixels = 64;
  o.cnn.channels = "8,16,16";
  o.cnn.hidden = 64;
  o.cnn.epochs = 8;
  o.cnn.batch = 16;
  o.cnn.learning_rate = 3e-3;
  return o;
}

Layer2Options SmallLayer2(int threads, int width = 32, int depth = 10) {
  Layer2Options o;
  o.jungle.max_width = width;
  o.jungle.max_depth = depth;
  o.jungle.candidate_features = 16;
  o.jungle.lsearch_iterations = 2;
  o.pixels.train_pixels = 32;
  o.pixels.test_pixels = 48;
  o.num_threads = threads;
  return o;
}

ReinitModel EmptyModel() {
  return ReinitModel(RotationBins::Default(), DefaultProtoPoses(), 32, 10.0f,
                     "{}");
}

const ReinitModel& Model() {
  static const ReinitModel model = [] {
    ReinitModel m = EmptyModel();
    m.layer1 = TrainLayer1(Data().train, 128, SmallLayer1("forest"));
    m.layer1->Compact();
    TrainLayer2(Data().train, 0, 127, SmallLayer2(0), &m);
    return m;
  }();
  return model;
}

class Layer1Models : public ::testing::TestWithParam<std::string> {};

TEST_P(Layer1Models, BeatsTheMajorityBinOnHeldOutRoIs) {
  const SmallSet& d = Data();
  const Layer1Classifier l1 =
      TrainLayer1(d.train, 128, SmallLayer1(GetParam()));
  const double top1 = Top1(l1, d.test);
  const double chance = MajorityShare(d.train.bins, d.test.bins);
  std::printf("%s: top-1 %.3f, majority bin %.3f, %zu bytes\n",
              GetParam().c_str(), top1, chance, l1.MemoryBytes());
  EXPECT_GT(top1, chance + 0.15);
}

INSTANTIATE_TEST_SUITE_P(Reinit, Layer1Models,
                         ::testing::Values("ferns", "forest", "jungle", "cnn"));

TEST(Reinitializer, ConvNetLayer1SavesLoadsAndChecksItsVersion) {
  const SmallSet& d = Data();
  Layer1Options o = SmallLayer1("cnn");
  o.cnn.epochs = 1;
  ReinitModel m = EmptyModel();
  m.layer1 = TrainLayer1(d.train, 128, o);
  const auto dir = MakeTempDirectory("reinit_cnn");
  m.Save(dir / "m.h5");
  const ReinitModel loaded = ReinitModel::Load(dir / "m.h5");
  ASSERT_TRUE(loaded.layer1.has_value());
  EXPECT_EQ(loaded.layer1->kind(), Layer1Kind::kConvNet);
  for (long i = 0; i < 20; ++i) {
    Rng r1(1), r2(1);
    EXPECT_EQ(m.layer1->Predict(d.test.rois[i], 100.0f, 10.0f, r1),
              loaded.layer1->Predict(d.test.rois[i], 100.0f, 10.0f, r2));
  }
  // Swapped into a model with layer 2: an error, unless replacing.
  EXPECT_THROW(ReinitModel::Merge({Model(), m}, {"full", "cnn"}), Error);
  const ReinitModel swapped =
      ReinitModel::Merge({Model(), m}, {"full", "cnn"}, true);
  EXPECT_EQ(swapped.layer1->kind(), Layer1Kind::kConvNet);
  EXPECT_EQ(swapped.layer2_done, Model().layer2_done);
  // Layer 1 and layer 2 must come from one training set; a recorded
  // "shard": [0, 1] (the whole set) is the same set as none.
  ReinitModel full = Model(), l1 = m;
  full.set_config_json(
      R"({"layer2": {"training_set": {"file": "t.h5", "seed": 1}}})");
  l1.set_config_json(
      R"({"layer1": {"training_set": {"file": "t.h5", "seed": 1, "shard": [0, 1]}}})");
  EXPECT_EQ(ReinitModel::Merge({full, l1}, {"full", "l1"}, true).layer1->kind(),
            Layer1Kind::kConvNet);
  l1.set_config_json(
      R"({"layer1": {"training_set": {"file": "t.h5", "seed": 2}}})");
  EXPECT_THROW(ReinitModel::Merge({full, l1}, {"full", "l1"}, true), Error);
  // One generator stream in two sizes (layer 1 on more samples of the same
  // configuration and seed) is one set; another setting or a real shard is
  // not.
  full.set_config_json(
      R"({"layer2": {"training_set": {"file": "t.h5", "seed": 1, "near_depth": 0.25, "count": 100}}})");
  l1.set_config_json(
      R"({"layer1": {"training_set": {"file": "big.h5", "seed": 1, "near_depth": 0.25, "count": 500, "used": 300}}})");
  EXPECT_EQ(ReinitModel::Merge({full, l1}, {"full", "l1"}, true).layer1->kind(),
            Layer1Kind::kConvNet);
  l1.set_config_json(
      R"({"layer1": {"training_set": {"file": "t.h5", "seed": 1, "near_depth": 1.0, "count": 100}}})");
  EXPECT_THROW(ReinitModel::Merge({full, l1}, {"full", "l1"}, true), Error);
  l1.set_config_json(
      R"({"layer1": {"training_set": {"file": "t.h5", "seed": 1, "near_depth": 0.25, "count": 100, "shard": [1, 2]}}})");
  EXPECT_THROW(ReinitModel::Merge({full, l1}, {"full", "l1"}, true), Error);
  // A network of a newer format version is refused, naming file and version.
  {
    H5::H5File f((dir / "m.h5").string(), H5F_ACC_RDWR);
    const int newer = 2;
    f.openGroup("/layer1/cnn")
        .openAttribute("version")
        .write(H5::PredType::NATIVE_INT, &newer);
  }
  try {
    ReinitModel::Load(dir / "m.h5");
    ADD_FAILURE() << "a version-2 network loaded";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find((dir / "m.h5").string()), std::string::npos) << msg;
    EXPECT_NE(msg.find("unsupported handtrack.convnet version 2"),
              std::string::npos)
        << msg;
  }
  std::filesystem::remove_all(dir);
}

TEST(Layer2, RefinesRotationLocatesTheWristAndClassifiesProtoPoses) {
  const SmallSet& d = Data();
  const ReinitModel& m = Model();
  std::vector<double> refined, centre, located, centroid;
  std::vector<int> proto_train(d.train.proto_poses), proto_test;
  long proto_hits = 0;
  for (long i = 0; i < d.test.size(); ++i) {
    const int bin = d.test.bins[i];
    if (!m.layer2[bin]) continue;
    const BinEstimate e =
        m.EstimateBin(bin, d.test.rois[i], d.test.cameras[i], i);
    const Eigen::Quaterniond truth = d.test.camera_rotations[i];
    refined.push_back(RotationAngle(e.BestRotation(), truth));
    const Eigen::Quaterniond bin_centre =
        FrameRotation(RotationFrame::kView, d.test.cameras[i]) * m.bins()[bin];
    centre.push_back(RotationAngle(bin_centre, truth));
    located.push_back((e.BestTranslation() - d.test.wrists[i]).norm());
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    int n = 0;
    for (int y = 0; y < 32; ++y) {
      for (int x = 0; x < 32; ++x) {
        const float z = d.test.rois[i](x, y);
        if (z >= d.test.z_bg) continue;
        c += d.test.cameras[i].BackProject(x, y, z);
        ++n;
      }
    }
    centroid.push_back((c / n - d.test.wrists[i]).norm());
    proto_hits += e.BestProtoPose() == d.test.proto_poses[i];
    proto_test.push_back(d.test.proto_poses[i]);
  }
  ASSERT_GT(refined.size(), 200u);
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  const double proto = double(proto_hits) / double(proto_test.size());
  const double proto_chance = MajorityShare(proto_train, proto_test);
  std::printf(
      "rotation %.1f deg (bin centre %.1f), wrist %.1f cm (RoI centroid "
      "%.1f), proto-pose %.3f (majority %.3f)\n",
      median(refined) * 180 / M_PI, median(centre) * 180 / M_PI,
      100 * median(located), 100 * median(centroid), proto, proto_chance);
  EXPECT_LT(median(refined), 0.85 * median(centre));
  EXPECT_LT(median(located), 0.7 * median(centroid));
  EXPECT_GT(proto, proto_chance + 0.1);
}

TEST(Reinitializer, SomeOfAHundredDrawsLandNearTheTruth) {
  const SmallSet& d = Data();
  const ReinitModel& m = Model();
  const Skeleton skeleton = BuildSkeleton(DefaultHandShape());
  const JointLimits limits = DefaultJointLimits();
  long good = 0;
  for (long i = 0; i < d.test.size(); ++i) {
    const PoseDistribution dist = m.Infer(d.test.rois[i], d.test.cameras[i], i);
    ASSERT_EQ(int(dist.bins.size()), m.sampling.top_bins);
    double mass = 0;
    for (const auto& b : dist.bins) mass += b.probability;
    EXPECT_NEAR(mass, 1.0, 1e-9);
    Rng rng(3, uint64_t(i));
    for (int k = 0; k < 100; ++k) {
      const Eigen::VectorXd theta = m.Sample(dist, skeleton, limits, rng);
      ASSERT_TRUE(PoseLayout::Hand().Validate(theta).empty());
      if (RotationAngle(PoseLayout::Rotation(theta),
                        d.test.camera_rotations[i]) < 30 * M_PI / 180 &&
          (PoseLayout::Translation(theta) - d.test.wrists[i]).norm() < 0.05) {
        ++good;
        break;
      }
    }
  }
  const double share = double(good) / double(d.test.size());
  std::printf("best of 100 within 30 deg / 5 cm: %.3f\n", share);
  EXPECT_GT(share, 0.6);
}

// Fig. 9 (a): each ablated part is drawn at random from its own range, and
// ablating a part loses what the learned part finds.
TEST(Reinitializer, AblatedPartsAreRandomAndWorseThanTheLearnedOnes) {
  const SmallSet& d = Data();
  const ReinitModel& m = Model();
  const Skeleton skeleton = BuildSkeleton(DefaultHandShape());
  const JointLimits limits = DefaultJointLimits();
  const RotationBins& bins = m.bins();
  ReinitAblation rotation, translation, layer1, proto;
  rotation.random_rotation = true;
  translation.random_translation = true;
  layer1.random_bins = true;
  proto.random_proto_pose = true;
  EXPECT_EQ(ReinitAblation().Name(), "");
  EXPECT_EQ(rotation.Name(), "R");
  ReinitAblation all = layer1;
  all.random_rotation = all.random_translation = all.random_proto_pose = true;
  EXPECT_EQ(all.Name(), "L1+R+T+P");

  double full_angle = 0, random_angle = 0, full_wrist = 0, random_wrist = 0;
  long true_bin_full = 0, true_bin_random = 0;
  std::vector<int> protos(m.proto_poses().size(), 0);
  const long n = std::min<long>(d.test.size(), 40);
  for (long i = 0; i < n; ++i) {
    const DepthImage& roi = d.test.rois[i];
    const CameraIntrinsics& camera = d.test.cameras[i];
    const PoseDistribution full = m.Infer(roi, camera, i);
    const PoseDistribution r = m.Infer(roi, camera, i, rotation);
    const PoseDistribution t = m.Infer(roi, camera, i, translation);
    const PoseDistribution l = m.Infer(roi, camera, i, layer1);
    const PoseDistribution p = m.Infer(roi, camera, i, proto);
    // L1: distinct bins with equal shares; the rest as the full one.
    std::set<int> distinct;
    for (const auto& b : l.bins) {
      distinct.insert(b.bin);
      EXPECT_DOUBLE_EQ(b.probability, 1.0 / double(l.bins.size()));
    }
    EXPECT_EQ(distinct.size(), l.bins.size());
    for (const auto& b : full.bins) true_bin_full += b.bin == d.test.bins[i];
    for (const auto& b : l.bins) true_bin_random += b.bin == d.test.bins[i];
    ASSERT_EQ(r.bins.size(), full.bins.size());
    for (size_t k = 0; k < full.bins.size(); ++k) {
      EXPECT_EQ(r.bins[k].bin, full.bins[k].bin);
    }
    Rng rng(5, uint64_t(i));
    for (int k = 0; k < 20; ++k) {
      int bin = -1;
      const Eigen::VectorXd a = m.Sample(full, skeleton, limits, rng);
      const Eigen::VectorXd b = m.Sample(r, skeleton, limits, rng, &bin);
      ASSERT_TRUE(PoseLayout::Hand().Validate(b).empty());
      // R: the rotation lies in the drawn bin's cell (in the view frame).
      const Eigen::Quaterniond in_frame =
          r.view.conjugate() * PoseLayout::Rotation(b);
      EXPECT_EQ(bins.Nearest(in_frame), bin);
      full_angle +=
          RotationAngle(PoseLayout::Rotation(a), d.test.camera_rotations[i]);
      random_angle +=
          RotationAngle(PoseLayout::Rotation(b), d.test.camera_rotations[i]);
      // T: the wrist is within the cube around the RoI's centroid.
      const Eigen::VectorXd c = m.Sample(t, skeleton, limits, rng);
      const Eigen::Vector3d offset = PoseLayout::Translation(c) - t.centroid;
      EXPECT_LE(offset.cwiseAbs().maxCoeff(), translation.translation_range);
      full_wrist += (PoseLayout::Translation(a) - d.test.wrists[i]).norm();
      random_wrist += (PoseLayout::Translation(c) - d.test.wrists[i]).norm();
      // P: proto-poses come out uniformly (counted below).
      int drawn = -1;
      m.Sample(p, skeleton, limits, rng, nullptr, &drawn);
      ASSERT_GE(drawn, 0);
      ASSERT_LT(drawn, int(protos.size()));
      ++protos[drawn];
    }
  }
  for (int count : protos) {
    EXPECT_GT(count, 0.6 * 20.0 * n / double(protos.size()));
  }
  std::printf(
      "rotation error %.1f / %.1f deg, wrist %.1f / %.1f cm, true bin among "
      "the top %ld / %ld (full / ablated)\n",
      full_angle / (20.0 * n) * 180 / M_PI,
      random_angle / (20.0 * n) * 180 / M_PI, 100 * full_wrist / (20.0 * n),
      100 * random_wrist / (20.0 * n), true_bin_full, true_bin_random);
  EXPECT_LT(full_angle, random_angle);
  EXPECT_LT(full_wrist, random_wrist);
  EXPECT_GT(true_bin_full, true_bin_random);
}

TEST(Reinitializer, SaveLoadGivesIdenticalInference) {
  const ReinitModel& m = Model();
  const auto dir = MakeTempDirectory("reinit_io");
  m.Save(dir / "m.h5");
  const ReinitModel loaded = ReinitModel::Load(dir / "m.h5");
  const SmallSet& d = Data();
  for (long i = 0; i < 40; ++i) {
    const PoseDistribution a = m.Infer(d.test.rois[i], d.test.cameras[i], i);
    // Loaded, and on two threads (the bins' estimates in parallel): the
    // same inference.
    const PoseDistribution b =
        loaded.Infer(d.test.rois[i], d.test.cameras[i], i, ReinitAblation(), 2);
    ASSERT_EQ(a.layer1, b.layer1);
    ASSERT_EQ(a.bins.size(), b.bins.size());
    for (size_t k = 0; k < a.bins.size(); ++k) {
      EXPECT_EQ(a.bins[k].bin, b.bins[k].bin);
      EXPECT_EQ(a.bins[k].proto_pose, b.bins[k].proto_pose);
      ASSERT_EQ(a.bins[k].rotations.size(), b.bins[k].rotations.size());
      for (size_t r = 0; r < a.bins[k].rotations.size(); ++r) {
        EXPECT_EQ(a.bins[k].rotations[r].value, b.bins[k].rotations[r].value);
      }
      EXPECT_EQ(a.bins[k].BestTranslation(), b.bins[k].BestTranslation());
    }
  }
  std::filesystem::remove_all(dir);
}

TEST(Reinitializer, SlicesMergeIntoTheWholeAndThreadsDoNotMatter) {
  const SmallSet& d = Data();
  ReinitModel whole = EmptyModel(), a = EmptyModel(), b = EmptyModel();
  // Small jungles: this is about identity, not quality.
  TrainLayer2(d.train, 0, 127, SmallLayer2(1, 8, 5), &whole);
  TrainLayer2(d.train, 0, 63, SmallLayer2(2, 8, 5), &a);
  TrainLayer2(d.train, 64, 127, SmallLayer2(2, 8, 5), &b);
  ReinitModel l1 = EmptyModel();
  l1.layer1 = Model().layer1;
  whole.layer1 = Model().layer1;
  const ReinitModel merged = ReinitModel::Merge({l1, a, b}, {"l1", "a", "b"});
  EXPECT_EQ(merged.Missing(), "the segmenter");
  for (long i = 0; i < 40; ++i) {
    const PoseDistribution x =
        whole.Infer(d.test.rois[i], d.test.cameras[i], i);
    const PoseDistribution y =
        merged.Infer(d.test.rois[i], d.test.cameras[i], i);
    for (size_t k = 0; k < x.bins.size(); ++k) {
      EXPECT_EQ(x.bins[k].BestRotation().coeffs(),
                y.bins[k].BestRotation().coeffs());
      EXPECT_EQ(x.bins[k].BestTranslation(), y.bins[k].BestTranslation());
      EXPECT_EQ(x.bins[k].proto_pose, y.bins[k].proto_pose);
    }
  }
  EXPECT_THROW(ReinitModel::Merge({a, a}, {"a", "a2"}), Error);
}

TEST(Reinitializer, RejectsDamagedAndForeignFiles) {
  const auto dir = MakeTempDirectory("reinit_bad");
  Model().Save(dir / "m.h5");
  auto expect_error = [](const std::filesystem::path& p,
                         const std::string& what) {
    try {
      ReinitModel::Load(p);
      ADD_FAILURE() << "no error for " << p;
    } catch (const Error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(p.string()), std::string::npos) << msg;
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
    }
  };
  // Truncated.
  {
    std::ifstream in(dir / "m.h5", std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    std::ofstream out(dir / "truncated.h5", std::ios::binary);
    out.write(bytes.data(), long(bytes.size() / 2));
  }
  expect_error(dir / "truncated.h5", "cannot read reinitializer");
  WriteTextFile(dir / "text.h5", "not a model\n");
  expect_error(dir / "text.h5", "not an HDF5 file");
  expect_error(dir / "absent.h5", "not found");
  // A forest file is not a reinitializer.
  SaveForest(Model().segmenter.value_or(
                 SegmenterForest{DecisionTree<DepthPairFeature, ClassHistogram>{
                     {{DepthPairFeature{}, 0.0f, -1, -1, ClassHistogram(2)}}}}),
             dir / "forest.h5");
  expect_error(dir / "forest.h5", "expected handtrack.reinitializer");
  // Files on which HDF5 1.10.8 itself crashes or allocates gigabytes
  // (fuzz/known/, docs/reliability.md): errors, not the end of the test.
  for (const auto& e :
       std::filesystem::directory_iterator(DataDir() / "fuzz/known")) {
    if (e.path().extension() == ".h5") {
      expect_error(e.path(), "cannot read reinitializer");
    }
  }
  std::filesystem::remove_all(dir);
}

TEST(MeanShift, FindsBothClustersWithTheirShares) {
  std::vector<Eigen::Vector3d> votes;
  Rng rng(5);
  for (int i = 0; i < 48; ++i) {
    const bool first = i % 4 != 0;  // 3/4 near a, 1/4 near b
    const Eigen::Vector3d c =
        first ? Eigen::Vector3d(0, 0, 1) : Eigen::Vector3d(0.3, 0, 1);
    votes.push_back(
        c + 0.005 * Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()));
  }
  const auto modes = MeanShiftModes<3>(votes, 0.03);
  ASSERT_EQ(modes.size(), 2u);
  EXPECT_NEAR(modes[0].value.x(), 0.0, 0.005);
  EXPECT_NEAR(modes[1].value.x(), 0.3, 0.005);
  EXPECT_NEAR(modes[0].weight, 0.75, 0.1);
  EXPECT_NEAR(modes[0].weight + modes[1].weight, 1.0, 1e-12);
}

TEST(RotationFrame, ViewFrameTurnsTheOpticalAxisOntoTheRoIRay) {
  const CameraIntrinsics camera = ResolveCamera("kinect_v2");
  const Box2d box{400, 50, 464, 114};
  const CameraIntrinsics roi = camera.Crop(box, 32, 32);
  const Eigen::Quaterniond v = FrameRotation(RotationFrame::kView, roi);
  const Eigen::Vector3d ray = camera.BackProject(431.5, 81.5, 1.0).normalized();
  EXPECT_LT((v * Eigen::Vector3d::UnitZ() - ray).norm(), 1e-9);
  EXPECT_EQ(FrameRotation(RotationFrame::kCamera, roi).coeffs(),
            Eigen::Quaterniond::Identity().coeffs());
}

}  // namespace
}  // namespace handtrack

namespace handtrack {
namespace {

// A hand turned by 90 degrees about the ray through the RoI centre renders
// as the RoI turned by 90 degrees: what AddTurnedCopies assumes.
TEST(TurnedCopies, MatchARenderOfTheTurnedHand) {
  const GeneratorInputs in = TestGeneratorInputs(1);
  auto renderer = CreateDepthRenderer(in.render);
  renderer->SetMesh(in.model.mesh);
  const CameraIntrinsics& camera = in.camera;
  // A box centred on the principal point: its ray is the optical axis.
  const int s = 48;
  const double half = 0.12 * camera.fx / 0.6;  // a 24 cm box at 0.6 m
  const Box2d box{camera.cx + 0.5 - half, camera.cy + 0.5 - half,
                  camera.cx + 0.5 + half, camera.cy + 0.5 + half};
  const RenderView view{camera, box, s, s};
  Eigen::VectorXd theta = PoseLayout::Hand().RestPose();
  const Eigen::Quaterniond q =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX())) *
      Eigen::Quaterniond(0.0, 1.0, 0.0, 0.0);
  PoseLayout::SetRotation(q, &theta);
  theta.segment<3>(PoseLayout::kTranslation) = Eigen::Vector3d(0.0, 0.05, 0.6);
  const Eigen::Quaterniond turn(
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  Eigen::VectorXd turned = theta;
  PoseLayout::SetRotation(turn * q, &turned);
  turned.segment<3>(PoseLayout::kTranslation) =
      turn * PoseLayout::Translation(theta);
  PoseBatch batch;
  for (const auto* t : {&theta, &turned}) {
    batch.Append(SkinningMatrices(
        in.model.skeleton,
        ForwardKinematics(in.model.skeleton, PoseLayout::Hand(), *t)));
  }
  std::vector<DepthImage> depths;
  std::vector<LabelImage> labels;
  renderer->Render(view, batch, &depths, &labels);

  ReinitData data;
  data.z_bg = 10.0f;
  data.rois.push_back(depths[0]);
  data.cameras.push_back(view.OutputCamera());
  data.camera_rotations.push_back(q);
  data.rotations.push_back(
      FrameRotation(RotationFrame::kView, data.cameras[0]).conjugate() * q);
  data.bins.push_back(RotationBins::Default().Nearest(data.rotations[0]));
  data.wrists.push_back(PoseLayout::Translation(theta));
  data.proto_poses.push_back(0);
  ReinitData one = data;
  one.FillQuarterTurnBins(RotationBins::Default());
  data.AddTurnedCopies(4, RotationBins::Default());
  ASSERT_EQ(data.size(), 4);
  // The turned bins without copies are the copies' bins.
  ASSERT_EQ(one.quarter_bins.size(), 4u);
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(one.quarter_bins[k], std::vector<int>{data.bins[k]});
    EXPECT_EQ(TurnQuarters(one.rois[0], k), data.rois[k]);
  }
  const DepthImage& copy = data.rois[1];  // the quarter turn
  long both = 0, either = 0, close = 0;
  for (int y = 0; y < s; ++y) {
    for (int x = 0; x < s; ++x) {
      const bool a = copy(x, y) < 10.0f, b = depths[1](x, y) < 10.0f;
      either += a || b;
      both += a && b;
      close += a && b && std::abs(copy(x, y) - depths[1](x, y)) < 0.003f;
    }
  }
  std::printf("turned copy vs render: overlap %.3f, within 3 mm %.3f\n",
              double(both) / either, double(close) / both);
  EXPECT_GT(double(both) / either, 0.95);
  EXPECT_GT(double(close) / both, 0.95);
  EXPECT_LT(RotationAngle(data.camera_rotations[1], turn * q), 1e-6);
  EXPECT_LT((data.wrists[1] - turn * PoseLayout::Translation(theta)).norm(),
            1e-9);
}

}  // namespace
}  // namespace handtrack

namespace handtrack {
namespace {

TEST(ShippedModel, LoadsCompleteAndInfers) {
  const auto path = DataDir() / "models/reinit/default.h5";
  const ReinitModel m = ReinitModel::Load(path);
  EXPECT_TRUE(m.Complete()) << m.Missing();
  EXPECT_EQ(m.bins().size(), 128);
  EXPECT_EQ(m.roi_size(), 64);
  EXPECT_EQ(m.proto_poses().size(), 6u);
  ASSERT_TRUE(m.layer1.has_value());
  // A generated RoI of the shipped camera and mesh size.
  GeneratorInputs in = TestGeneratorInputs();
  GeneratorOptions o;
  o.roi_size = 64;
  o.prior.far_depth = 1.5;
  TrainingSetInfo info;
  info.roi_size = 64;
  info.camera = in.camera;
  info.background_depth = 10.0f;
  ReinitData data;
  GenerateSamples(in, o, 0, 4,
                  [&](long, const std::vector<TrainingSample>& samples) {
                    for (const auto& s : samples) {
                      data.Add(info, RotationBins::Default(), s);
                    }
                  });
  for (long i = 0; i < data.size(); ++i) {
    const PoseDistribution d = m.Infer(data.rois[i], data.cameras[i], 1);
    EXPECT_EQ(int(d.bins.size()), m.sampling.top_bins);
    EXPECT_NEAR(std::accumulate(d.layer1.begin(), d.layer1.end(), 0.0), 1.0,
                1e-6);
    for (const auto& b : d.bins) EXPECT_TRUE(b.trained);
  }
}

}  // namespace
}  // namespace handtrack
