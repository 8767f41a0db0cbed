// The EGL/OpenGL backend against the CPU reference, on whatever EGL device
// the machine has (llvmpipe on CI): coverage, depth, labels and golden
// energies of random hand poses, as single RoI tiles, as one batched atlas
// of 100 tiles, and as a full 512x424 image.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <thread>
#include <vector>

#include "handtrack/geometry/rotation.h"
#include "handtrack/hand/kinematics.h"
#include "handtrack/mesh/mesh_builder.h"
#include "handtrack/mesh/test_hand.h"
#include "handtrack/render/cpu/cpu_renderer.h"
#include "handtrack/render/depth_renderer.h"
#include "handtrack/render/gl/gl_renderer.h"
#include "handtrack/util/random.h"

namespace handtrack {
namespace {

constexpr int kNumPoses = 100;
constexpr int kTileSize = 64;

CameraIntrinsics KinectLikeCamera() {
  CameraIntrinsics camera;  // defaults: 512x424, fx = fy = 365
  camera.name = "kinect_v2_like";
  return camera;
}

std::vector<SkinMatrix> PoseMatrices(const Eigen::VectorXd& theta) {
  const HandModel& model = CoarseTestHand();
  return SkinningMatrices(
      model.skeleton, ForwardKinematics(model.skeleton, model.layout(), theta));
}

// Sets the flexion of every articulated digit joint uniformly in [lo, hi].
void RandomFlexions(Rng& rng, double lo, double hi, Eigen::VectorXd* theta) {
  const HandModel& model = CoarseTestHand();
  for (int j = 0; j < model.skeleton.NumJoints(); ++j) {
    const JointDef& def = model.skeleton.joints[j];
    if (!def.articulated || def.digit < 0) continue;
    (*theta)[model.layout().JointOffset(j) + kDofFlexion] = rng.Uniform(lo, hi);
  }
}

// A random pose: uniform global rotation, the wrist 0.4-0.8 m in front of
// the camera and projecting well inside the image, flexions in [0, 1.2].
Eigen::VectorXd RandomPose(const CameraIntrinsics& camera, Rng& rng) {
  const HandModel& model = CoarseTestHand();
  Eigen::VectorXd theta = model.layout().RestPose();
  PoseLayout::SetRotation(UniformRandomRotation(rng), &theta);
  const double z = rng.Uniform(0.4, 0.8);
  const double u = rng.Uniform(0.25, 0.75) * camera.width;
  const double v = rng.Uniform(0.25, 0.75) * camera.height;
  theta.segment<3>(PoseLayout::kTranslation) = camera.BackProject(u, v, z);
  RandomFlexions(rng, 0.0, 1.2, &theta);
  return theta;
}

// A nearby pose: a few millimetres and hundredths of a radian away.
Eigen::VectorXd Perturbed(const Eigen::VectorXd& theta, double translation,
                          double angle, Rng& rng) {
  const HandModel& model = CoarseTestHand();
  Eigen::VectorXd out = theta;
  for (int k = 0; k < 3; ++k) {
    out[PoseLayout::kTranslation + k] += rng.Uniform(-translation, translation);
  }
  const Eigen::Vector3d axis =
      Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()).normalized();
  const Eigen::Quaterniond q =
      Eigen::Quaterniond(Eigen::AngleAxisd(rng.Uniform(-angle, angle), axis)) *
      PoseLayout::Rotation(theta).normalized();
  PoseLayout::SetRotation(q, &out);
  for (int j = 0; j < model.skeleton.NumJoints(); ++j) {
    const JointDef& def = model.skeleton.joints[j];
    if (!def.articulated || def.digit < 0) continue;
    out[model.layout().JointOffset(j) + kDofFlexion] +=
        rng.Uniform(-angle, angle);
  }
  return out;
}

// The square box around the projected bounding box of the skinned mesh,
// 5% larger on each side (the RoI tile of the tracker).
Box2d ProjectedBox(const CameraIntrinsics& camera,
                   const std::vector<SkinMatrix>& matrices) {
  const Eigen::Matrix3Xf x = LinearBlendSkin(CoarseTestHand().mesh, matrices);
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e30);
  Eigen::Vector2d hi = -lo;
  for (int i = 0; i < x.cols(); ++i) {
    const Eigen::Vector2d p = camera.Project(x.col(i).cast<double>());
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector2d centre = 0.5 * (lo + hi) + Eigen::Vector2d(0.5, 0.5);
  const double half = 0.55 * (hi - lo).maxCoeff();
  return {centre.x() - half, centre.y() - half, centre.x() + half,
          centre.y() + half};
}

// Pixel and energy statistics of the EGL backend against the CPU one,
// accumulated over images.
//
// Energies: the GPU reduction must equal the golden energy of the GPU's own
// render, and each pose's energy must match the CPU's to 0.5%. This holds
// because the CPU rasterizer snaps vertices to the same 1/256-pixel grid as
// GL; without the snap, pixel centres within ~0.002 px of the silhouette
// flip, and in a low-energy tile (E ~ 10) one flip costs tau = 0.1, i.e. 1%.
struct Agreement {
  long pixels = 0;
  long coverage_mismatch = 0;
  long both_covered = 0;
  long depth_within_1mm = 0;
  long labels_compared = 0;
  long labels_equal = 0;
  double max_depth_error = 0.0;  // over pixels both cover, metres
  double max_energy_rel_diff = 0.0;
  double max_reduction_error = 0.0;  // GPU energy vs golden of GPU render
  double cpu_energy_sum = 0.0;
  double egl_energy_sum = 0.0;

  void Add(const DepthImage& cpu, const DepthImage& egl,
           const LabelImage* cpu_labels, const LabelImage* egl_labels,
           float z_bg) {
    ASSERT_EQ(cpu.width(), egl.width());
    ASSERT_EQ(cpu.height(), egl.height());
    for (size_t i = 0; i < cpu.size(); ++i) {
      const bool a = cpu.data()[i] != z_bg, b = egl.data()[i] != z_bg;
      ++pixels;
      if (a != b) ++coverage_mismatch;
      if (!(a && b)) continue;
      ++both_covered;
      const double error = std::abs(double(cpu.data()[i]) - egl.data()[i]);
      max_depth_error = std::max(max_depth_error, error);
      if (error <= 1e-3) ++depth_within_1mm;
      if (cpu_labels && egl_labels) {
        ++labels_compared;
        if (cpu_labels->data()[i] == egl_labels->data()[i]) ++labels_equal;
      }
    }
  }

  void AddEnergy(const DepthImage& observed, const DepthImage& cpu_render,
                 const DepthImage& egl_render, float cpu, float egl,
                 float truncation) {
    const double golden = GoldenEnergy(observed, egl_render, truncation);
    max_reduction_error = std::max(
        max_reduction_error, std::abs(egl - golden) / std::max(golden, 1e-9));
    const double diff = std::abs(double(cpu) - egl);
    max_energy_rel_diff =
        std::max(max_energy_rel_diff, diff / std::max(double(cpu), 1e-9));
    cpu_energy_sum += cpu;
    egl_energy_sum += egl;
  }

  double CoverageMismatch() const { return double(coverage_mismatch) / pixels; }
  double DepthAgreement() const {
    return double(depth_within_1mm) / both_covered;
  }
  double LabelAgreement() const {
    return double(labels_equal) / labels_compared;
  }
  double EnergySumRelDiff() const {
    return std::abs(cpu_energy_sum - egl_energy_sum) / cpu_energy_sum;
  }

  void Report(const char* what) const {
    std::printf(
        "[%s] %ld pixels, %ld both covered: coverage mismatch %.4f%%, depth "
        "within 1 mm %.4f%% (max error %.3g mm)\n",
        what, pixels, both_covered, 100.0 * CoverageMismatch(),
        100.0 * DepthAgreement(), 1e3 * max_depth_error);
    if (labels_compared > 0) {
      std::printf("[%s] labels equal on %.4f%% of pixels both cover\n", what,
                  100.0 * LabelAgreement());
    }
    if (cpu_energy_sum > 0.0) {
      std::printf(
          "[%s] energies: max relative difference %.3f%%, of the sum "
          "%.4f%%, GPU reduction error %.2g\n",
          what, 100.0 * max_energy_rel_diff, 100.0 * EnergySumRelDiff(),
          max_reduction_error);
    }
  }

  void Expect(bool with_labels) const {
    EXPECT_GT(both_covered, 0);
    EXPECT_LT(CoverageMismatch(), 1e-3);
    EXPECT_GE(DepthAgreement(), 0.999);
    if (with_labels) {
      EXPECT_EQ(labels_compared, both_covered);
      EXPECT_GE(LabelAgreement(), 0.995);
    }
    EXPECT_LE(max_reduction_error, 1e-5);
    EXPECT_LE(max_energy_rel_diff, 5e-3);
    EXPECT_LE(EnergySumRelDiff(), 5e-3);
  }
};

class BackendAgreementTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const EglProbe probe = ProbeEgl();
    probe_description_ = new std::string(probe.description);
    if (!probe.available) return;
    std::printf("EGL %s platform: %s\n", probe.platform.c_str(),
                probe.description.c_str());
    RendererOptions options;
    cpu_ = CreateCpuRenderer(options).release();
    egl_ = CreateEglRenderer(options).release();
    cpu_->SetMesh(CoarseTestHand().mesh);
    egl_->SetMesh(CoarseTestHand().mesh);
  }
  static void TearDownTestSuite() {
    delete egl_;
    delete cpu_;
    delete probe_description_;
    egl_ = nullptr;
    cpu_ = nullptr;
    probe_description_ = nullptr;
  }
  void SetUp() override {
    // Without an EGL display (e.g. no libEGL vendor library) there is
    // nothing to compare. CI has Mesa's llvmpipe and sets
    // HANDTRACK_REQUIRE_EGL, so there a missing context fails instead.
    if (egl_ == nullptr) {
      if (std::getenv("HANDTRACK_REQUIRE_EGL")) {
        FAIL() << "HANDTRACK_REQUIRE_EGL is set but there is no EGL OpenGL "
                  "4.5 context: "
               << *probe_description_;
      }
      // Machines without EGL cannot compare backends; CI sets
      // HANDTRACK_REQUIRE_EGL (Mesa llvmpipe), so there this fails instead.
      GTEST_SKIP() << "no EGL OpenGL 4.5 context: " << *probe_description_;
    }
  }

  // Renders `batch` in `view` with both backends and accumulates their
  // agreement, including energies against `observed`.
  static void Compare(const RenderView& view, const PoseBatch& batch,
                      const DepthImage& observed, Agreement* agreement,
                      DepthRenderer* egl = egl_) {
    std::vector<DepthImage> cpu_depth, egl_depth;
    std::vector<LabelImage> cpu_labels, egl_labels;
    cpu_->Render(view, batch, &cpu_depth, &cpu_labels);
    egl->Render(view, batch, &egl_depth, &egl_labels);
    ASSERT_EQ(egl_depth.size(), size_t(batch.num_poses));
    ASSERT_EQ(egl_labels.size(), size_t(batch.num_poses));
    const float z_bg = cpu_->options().background_depth;
    for (int p = 0; p < batch.num_poses; ++p) {
      agreement->Add(cpu_depth[p], egl_depth[p], &cpu_labels[p], &egl_labels[p],
                     z_bg);
    }
    std::vector<float> cpu_energies, egl_energies;
    cpu_->Energies(view, batch, observed, &cpu_energies);
    egl->Energies(view, batch, observed, &egl_energies);
    ASSERT_EQ(egl_energies.size(), size_t(batch.num_poses));
    for (int p = 0; p < batch.num_poses; ++p) {
      agreement->AddEnergy(observed, cpu_depth[p], egl_depth[p],
                           cpu_energies[p], egl_energies[p],
                           cpu_->options().truncation);
    }
  }

  static DepthImage CpuRender(const RenderView& view,
                              const std::vector<SkinMatrix>& matrices) {
    PoseBatch batch;
    batch.Append(matrices);
    std::vector<DepthImage> depth;
    cpu_->Render(view, batch, &depth, nullptr);
    return depth[0];
  }

  static std::string* probe_description_;
  static DepthRenderer* cpu_;
  static DepthRenderer* egl_;
};

std::string* BackendAgreementTest::probe_description_ = nullptr;
DepthRenderer* BackendAgreementTest::cpu_ = nullptr;
DepthRenderer* BackendAgreementTest::egl_ = nullptr;

TEST_F(BackendAgreementTest, ProbeReportsSoftwareRendererAsNotHardware) {
  const EglProbe probe = ProbeEgl();
  ASSERT_TRUE(probe.available);
  EXPECT_TRUE(probe.platform == "device" || probe.platform == "surfaceless")
      << probe.platform;
  if (probe.description.find("llvmpipe") != std::string::npos) {
    EXPECT_FALSE(probe.hardware);
  }
  EXPECT_EQ(egl_->Name(), "egl");
}

// 100 random poses, each in its own RoI tile (its projected bounding box).
TEST_F(BackendAgreementTest, RandomPosesInTheirOwnTilesAgree) {
  const CameraIntrinsics camera = KinectLikeCamera();
  Rng rng(20240611, 1);
  Agreement agreement;
  for (int i = 0; i < kNumPoses; ++i) {
    const Eigen::VectorXd theta = RandomPose(camera, rng);
    const std::vector<SkinMatrix> matrices = PoseMatrices(theta);
    const RenderView view{camera, ProjectedBox(camera, matrices), kTileSize,
                          kTileSize};
    const DepthImage observed =
        CpuRender(view, PoseMatrices(Perturbed(theta, 0.01, 0.1, rng)));
    PoseBatch batch;
    batch.Append(matrices);
    Compare(view, batch, observed, &agreement);
  }
  agreement.Report("100 tiles, one pose each");
  agreement.Expect(true);
}

// 100 poses around one reference in the reference's tile, as one batch:
// one atlas, one draw. Poses reach outside the tile, so a cell's
// neighbours would show any leak across cell edges.
TEST_F(BackendAgreementTest, BatchOf100TilesAgreesAndStaysInItsCells) {
  const CameraIntrinsics camera = KinectLikeCamera();
  Rng rng(20240611, 2);
  const Eigen::VectorXd reference = RandomPose(camera, rng);
  const RenderView view{camera, ProjectedBox(camera, PoseMatrices(reference)),
                        kTileSize, kTileSize};
  PoseBatch batch;
  for (int p = 0; p < kNumPoses; ++p) {
    Eigen::VectorXd theta = Perturbed(reference, 0.03, 0.3, rng);
    RandomFlexions(rng, 0.0, 1.2, &theta);
    batch.Append(PoseMatrices(theta));
  }
  const DepthImage observed =
      CpuRender(view, PoseMatrices(Perturbed(reference, 0.005, 0.05, rng)));
  Agreement agreement;
  Compare(view, batch, observed, &agreement);
  agreement.Report("one batch of 100 tiles");
  agreement.Expect(true);

  // Timing of the batched path (informative; llvmpipe is not the target).
  std::vector<DepthImage> depths;
  std::vector<float> energies;
  egl_->Energies(view, batch, observed, &energies);
  constexpr int kRepeats = 5;
  auto time_ms = [&](auto&& fn) {
    const auto start = std::chrono::steady_clock::now();
    for (int r = 0; r < kRepeats; ++r) fn();
    return std::chrono::duration<double, std::milli>(
               std::chrono::steady_clock::now() - start)
               .count() /
           kRepeats;
  };
  const double egl_render =
      time_ms([&] { egl_->Render(view, batch, &depths, nullptr); });
  const double egl_energies =
      time_ms([&] { egl_->Energies(view, batch, observed, &energies); });
  const double cpu_energies =
      time_ms([&] { cpu_->Energies(view, batch, observed, &energies); });
  std::printf(
      "100 tiles of 64x64, %d triangles: egl Render %.2f ms, egl Energies "
      "%.2f ms, cpu Energies %.2f ms\n",
      CoarseTestHand().mesh.NumTriangles(), egl_render, egl_energies,
      cpu_energies);
}

// A batch larger than one row of cells and not a multiple of it, in a
// non-square view, renders each pose into its own image.
TEST_F(BackendAgreementTest, OddBatchAndNonSquareViewAgree) {
  const CameraIntrinsics camera = KinectLikeCamera();
  Rng rng(20240611, 3);
  const Eigen::VectorXd reference = RandomPose(camera, rng);
  const Box2d box = ProjectedBox(camera, PoseMatrices(reference));
  const RenderView view{camera, box, 48, 80};
  PoseBatch batch;
  for (int p = 0; p < 13; ++p) {
    batch.Append(PoseMatrices(Perturbed(reference, 0.02, 0.2, rng)));
  }
  Agreement agreement;
  const DepthImage observed = CpuRender(view, PoseMatrices(reference));
  Compare(view, batch, observed, &agreement);
  agreement.Report("13 tiles of 48x80");
  agreement.Expect(true);
}

TEST_F(BackendAgreementTest, FullImageAgrees) {
  const CameraIntrinsics camera = KinectLikeCamera();
  Rng rng(20240611, 4);
  const RenderView view = RenderView::FullImage(camera);
  Agreement agreement;
  for (int i = 0; i < 3; ++i) {
    const Eigen::VectorXd theta = RandomPose(camera, rng);
    const DepthImage observed =
        CpuRender(view, PoseMatrices(Perturbed(theta, 0.01, 0.1, rng)));
    PoseBatch batch;
    batch.Append(PoseMatrices(theta));
    Compare(view, batch, observed, &agreement);
  }
  agreement.Report("3 full 512x424 images");
  agreement.Expect(true);
}

TEST_F(BackendAgreementTest, BackFacesRenderWithoutCulling) {
  const CameraIntrinsics camera = KinectLikeCamera();
  Rng rng(20240611, 5);
  RendererOptions options;
  options.cull_back_faces = false;
  std::unique_ptr<DepthRenderer> cpu = CreateCpuRenderer(options);
  std::unique_ptr<DepthRenderer> egl = CreateEglRenderer(options);
  cpu->SetMesh(CoarseTestHand().mesh);
  egl->SetMesh(CoarseTestHand().mesh);
  const Eigen::VectorXd theta = RandomPose(camera, rng);
  const std::vector<SkinMatrix> matrices = PoseMatrices(theta);
  RenderView view{camera, ProjectedBox(camera, matrices), kTileSize, kTileSize};
  // Push the near plane into the hand so back faces show through the cut.
  const Eigen::Matrix3Xf x = LinearBlendSkin(CoarseTestHand().mesh, matrices);
  view.camera.min_depth = 0.5 * (x.row(2).minCoeff() + x.row(2).maxCoeff());
  PoseBatch batch;
  batch.Append(matrices);
  std::vector<DepthImage> cpu_depth, egl_depth;
  cpu->Render(view, batch, &cpu_depth, nullptr);
  egl->Render(view, batch, &egl_depth, nullptr);
  Agreement agreement;
  agreement.Add(cpu_depth[0], egl_depth[0], nullptr, nullptr,
                options.background_depth);
  agreement.Report("no culling, near plane through the hand");
  EXPECT_GT(agreement.both_covered, 0);
  EXPECT_LT(agreement.CoverageMismatch(), 1e-2);
  EXPECT_GE(agreement.DepthAgreement(), 0.999);
  for (size_t i = 0; i < egl_depth[0].size(); ++i) {
    const float z = egl_depth[0].data()[i];
    if (z != options.background_depth) {
      EXPECT_GE(z, view.camera.min_depth - 1e-5);
    }
  }
}

// With the atlas capped at 3 x 2 cells, a batch of 14 takes three draws;
// every pose must still land in its own image and energy slot. (Results are
// not bit-identical to an unsplit batch: a cell's offset in the atlas
// changes float round-off.)
TEST_F(BackendAgreementTest, BatchSplitIntoSeveralDrawsAgrees) {
  const CameraIntrinsics camera = KinectLikeCamera();
  Rng rng(20240611, 6);
  const Eigen::VectorXd reference = RandomPose(camera, rng);
  const RenderView view{camera, ProjectedBox(camera, PoseMatrices(reference)),
                        kTileSize, kTileSize};
  std::unique_ptr<DepthRenderer> split =
      internal::CreateEglRendererWithAtlasLimit(RendererOptions(),
                                                3 * kTileSize + 10);
  split->SetMesh(CoarseTestHand().mesh);
  PoseBatch batch;
  for (int p = 0; p < 14; ++p) {
    batch.Append(PoseMatrices(Perturbed(reference, 0.02, 0.3, rng)));
  }
  const DepthImage observed = CpuRender(view, PoseMatrices(reference));
  Agreement agreement;
  Compare(view, batch, observed, &agreement, split.get());
  agreement.Report("14 tiles in 3 draws");
  agreement.Expect(true);
}

// The renderer is single-threaded but not tied to a thread: calls made one
// at a time from another thread bind the context there and give the same
// images.
TEST_F(BackendAgreementTest, WorksFromAnotherThreadOneCallAtATime) {
  const CameraIntrinsics camera = KinectLikeCamera();
  Rng rng(20240611, 7);
  const std::vector<SkinMatrix> matrices =
      PoseMatrices(RandomPose(camera, rng));
  const RenderView view{camera, ProjectedBox(camera, matrices), kTileSize,
                        kTileSize};
  PoseBatch batch;
  batch.Append(matrices);
  std::vector<DepthImage> here, there;
  egl_->Render(view, batch, &here, nullptr);
  std::thread worker([&] { egl_->Render(view, batch, &there, nullptr); });
  worker.join();
  ASSERT_EQ(there.size(), 1u);
  EXPECT_EQ(here[0], there[0]);
}

TEST_F(BackendAgreementTest, RejectsBadInput) {
  const CameraIntrinsics camera = KinectLikeCamera();
  const RenderView view = RenderView::FullImage(camera);
  PoseBatch batch;
  batch.Append(PoseMatrices(CoarseTestHand().layout().RestPose()));
  DepthImage wrong_size(10, 10);
  std::vector<float> energies;
  EXPECT_THROW(egl_->Energies(view, batch, wrong_size, &energies), Error);
  std::vector<DepthImage> depths;
  std::unique_ptr<DepthRenderer> without_mesh =
      CreateEglRenderer(RendererOptions());
  EXPECT_THROW(without_mesh->Render(view, batch, &depths, nullptr), Error);
  batch.matrices.pop_back();
  EXPECT_THROW(egl_->Render(view, batch, &depths, nullptr), Error);
}

}  // namespace
}  // namespace handtrack
