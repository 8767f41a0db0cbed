#include "handtrack/render/cpu/cpu_renderer.h"

#include <gtest/gtest.h>

#include "handtrack/geometry/rotation.h"
#include "handtrack/hand/kinematics.h"
#include "handtrack/mesh/mesh_builder.h"
#include "handtrack/mesh/test_hand.h"
#include "handtrack/util/random.h"

namespace handtrack {
namespace {

// A two-triangle square of side 2a at depth z, facing the camera, rigidly
// bound to joint 0.
HandMesh Square(float a, bool facing_camera) {
  HandMesh mesh;
  mesh.rest_vertices.resize(3, 4);
  mesh.rest_vertices << -a, a, a, -a,  //
      -a, -a, a, a,                    //
      0, 0, 0, 0;
  // Seen from the camera (looking along +z, y down) these wind clockwise
  // on screen, i.e. the outward normal is -z: front-facing.
  mesh.triangles = {{0, 2, 1}, {0, 3, 2}};
  if (!facing_camera) {
    for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
  }
  mesh.joints.setZero(kMaxInfluences, 4);
  mesh.weights.setZero(kMaxInfluences, 4);
  mesh.weights.row(0).setOnes();
  mesh.vertex_labels.assign(4, 7);
  mesh.ComputeTriangleLabels();
  return mesh;
}

// 64 x 48 pixels, f = 100, the principal point at the centre: the square
// of side 0.2 at depth 1 covers pixel centres 22..41 x 14..33.
CameraIntrinsics SmallCamera() {
  CameraIntrinsics camera;
  camera.width = 64;
  camera.height = 48;
  camera.fx = camera.fy = 100;
  camera.cx = 31.5;
  camera.cy = 23.5;
  return camera;
}

PoseBatch RigidBatch(const Eigen::Affine3d& camera_from_model) {
  PoseBatch batch;
  batch.Append({camera_from_model.matrix().topRows<3>().cast<float>()});
  return batch;
}

TEST(CpuRenderer, FlatSquareHasExactDepthAndCoverage) {
  RendererOptions options;
  options.num_threads = 1;
  auto renderer = CreateCpuRenderer(options);
  renderer->SetMesh(Square(0.1f, true));
  const CameraIntrinsics camera = SmallCamera();
  Eigen::Affine3d pose = Eigen::Affine3d::Identity();
  pose.translation() = Eigen::Vector3d(0, 0, 1.0);
  std::vector<DepthImage> depths;
  std::vector<LabelImage> labels;
  renderer->Render(RenderView::FullImage(camera), RigidBatch(pose), &depths,
                   &labels);
  // The square spans u in cx +- 10 px: pixel centres 22..41 are inside.
  int covered = 0;
  for (int y = 0; y < 48; ++y) {
    for (int x = 0; x < 64; ++x) {
      const bool inside = x >= 22 && x <= 41 && y >= 14 && y <= 33;
      if (inside) {
        EXPECT_NEAR(depths[0](x, y), 1.0f, 1e-6f);
        EXPECT_EQ(labels[0](x, y), 7);
        ++covered;
      } else {
        EXPECT_EQ(depths[0](x, y), options.background_depth);
        EXPECT_EQ(labels[0](x, y), 0);
      }
    }
  }
  EXPECT_EQ(covered, 20 * 20);
}

// The flat square of the test above, its corners each blended from a
// different number of joints (4, 1, 3, 2 influences, so that the renderer's
// grouping by count reorders them; corners 1 and 3 name the same joints in
// their slots but use one and two of them). Each rest corner is placed so
// that sum_k w_k M_k v lands on the square at depth 1.
TEST(CpuRenderer, BlendsOneToFourInfluencesPerVertex) {
  const std::vector<Eigen::Vector3d> joint_offsets = {{0.0, 0.0, 1.0},
                                                      {0.03, -0.02, 0.7},
                                                      {-0.05, 0.01, 1.6},
                                                      {0.02, 0.04, 0.3}};
  const std::vector<std::vector<std::pair<int, float>>> influences = {
      {{3, 0.4f}, {2, 0.3f}, {1, 0.2f}, {0, 0.1f}},
      {{1, 1.0f}},
      {{2, 0.5f}, {1, 0.3f}, {3, 0.2f}},
      {{1, 0.6f}, {0, 0.4f}}};
  HandMesh mesh = Square(0.1f, true);
  mesh.weights.setZero();
  for (int v = 0; v < 4; ++v) {
    Eigen::Vector3d target = mesh.rest_vertices.col(v).cast<double>();
    target.z() = 1.0;
    Eigen::Vector3d moved = Eigen::Vector3d::Zero();
    for (size_t k = 0; k < influences[v].size(); ++k) {
      const auto [joint, weight] = influences[v][k];
      mesh.joints(int(k), v) = joint;
      mesh.weights(int(k), v) = weight;
      moved += double(weight) * joint_offsets[joint];
    }
    mesh.rest_vertices.col(v) = (target - moved).cast<float>();
  }
  PoseBatch batch;
  std::vector<SkinMatrix> matrices;
  for (const Eigen::Vector3d& t : joint_offsets) {
    SkinMatrix m = SkinMatrix::Zero();
    m.leftCols<3>().setIdentity();
    m.col(3) = t.cast<float>();
    matrices.push_back(m);
  }
  batch.Append(matrices);
  RendererOptions options;
  options.num_threads = 1;
  const CameraIntrinsics camera = SmallCamera();
  for (CpuSimd simd : SupportedCpuSimd()) {
    SCOPED_TRACE(CpuSimdName(simd));
    auto renderer = CreateCpuRenderer(options, simd);
    renderer->SetMesh(mesh);
    std::vector<DepthImage> depths;
    renderer->Render(RenderView::FullImage(camera), batch, &depths, nullptr);
    int covered = 0;
    for (int y = 0; y < 48; ++y) {
      for (int x = 0; x < 64; ++x) {
        const bool inside = x >= 22 && x <= 41 && y >= 14 && y <= 33;
        if (inside) {
          EXPECT_NEAR(depths[0](x, y), 1.0f, 1e-5f) << x << ", " << y;
          ++covered;
        } else {
          EXPECT_EQ(depths[0](x, y), options.background_depth)
              << x << ", " << y;
        }
      }
    }
    EXPECT_EQ(covered, 20 * 20);
  }
}

TEST(CpuRenderer, TiltedSquareDepthIsPerspectiveCorrect) {
  auto renderer = CreateCpuRenderer({});
  renderer->SetMesh(Square(0.2f, true));
  CameraIntrinsics camera;
  Eigen::Affine3d pose = Eigen::Affine3d::Identity();
  pose.translation() = Eigen::Vector3d(0.05, 0.02, 0.8);
  pose.rotate(Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitY()));
  std::vector<DepthImage> depths;
  renderer->Render(RenderView::FullImage(camera), RigidBatch(pose), &depths,
                   nullptr);
  // Ray-plane intersection at each covered pixel centre.
  const Eigen::Vector3d n = pose.linear() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d c = pose.translation();
  int checked = 0;
  for (int y = 0; y < camera.height; y += 7) {
    for (int x = 0; x < camera.width; x += 7) {
      const float z = depths[0](x, y);
      if (z == kDefaultBackgroundDepth) continue;
      const Eigen::Vector3d ray = camera.BackProject(x, y, 1.0);
      const double expected = n.dot(c) / n.dot(ray);
      EXPECT_NEAR(z, expected, 1e-5 * expected);
      ++checked;
    }
  }
  EXPECT_GT(checked, 100);
}

TEST(CpuRenderer, CullsBackFacesUnlessDisabled) {
  CameraIntrinsics camera;
  Eigen::Affine3d pose = Eigen::Affine3d::Identity();
  pose.translation() = Eigen::Vector3d(0, 0, 1.0);
  std::vector<DepthImage> depths;
  auto culling = CreateCpuRenderer({});
  culling->SetMesh(Square(0.1f, false));
  culling->Render(RenderView::FullImage(camera), RigidBatch(pose), &depths,
                  nullptr);
  EXPECT_EQ(depths[0](256, 212), kDefaultBackgroundDepth);
  RendererOptions options;
  options.cull_back_faces = false;
  auto both = CreateCpuRenderer(options);
  both->SetMesh(Square(0.1f, false));
  both->Render(RenderView::FullImage(camera), RigidBatch(pose), &depths,
               nullptr);
  EXPECT_NEAR(depths[0](256, 212), 1.0f, 1e-6f);
}

TEST(CpuRenderer, NearAndFarPlanesDiscardFragments) {
  CameraIntrinsics camera;
  camera.min_depth = 0.5;
  camera.max_depth = 2.0;
  auto renderer = CreateCpuRenderer({});
  renderer->SetMesh(Square(0.1f, true));
  std::vector<DepthImage> depths;
  for (double z : {0.3, 3.0}) {
    Eigen::Affine3d pose = Eigen::Affine3d::Identity();
    pose.translation() = Eigen::Vector3d(0, 0, z);
    renderer->Render(RenderView::FullImage(camera), RigidBatch(pose), &depths,
                     nullptr);
    EXPECT_EQ(depths[0](256, 212), kDefaultBackgroundDepth) << z;
  }
}

class HandRenderTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { model_ = &CoarseTestHand(); }

  // A hand 0.5-0.7 m in front of the camera, randomly rotated and flexed.
  std::vector<SkinMatrix> RandomPose(Rng& rng) const {
    Eigen::VectorXd theta = model_->layout().RestPose();
    PoseLayout::SetRotation(UniformRandomRotation(rng), &theta);
    theta.segment<3>(PoseLayout::kTranslation) =
        Eigen::Vector3d(rng.Uniform(-0.2, 0.2), rng.Uniform(-0.15, 0.15),
                        rng.Uniform(0.5, 0.7));
    for (int j = 0; j < model_->skeleton.NumJoints(); ++j) {
      const int offset = model_->layout().JointOffset(j);
      if (offset >= 0) theta[offset + kDofFlexion] = rng.Uniform(0.0, 1.2);
    }
    return SkinningMatrices(
        model_->skeleton,
        ForwardKinematics(model_->skeleton, model_->layout(), theta));
  }

  static const HandModel* model_;
  CameraIntrinsics camera_;
};
const HandModel* HandRenderTest::model_ = nullptr;

TEST_F(HandRenderTest, OffCentreRoiMatchesCropOfFullRender) {
  RendererOptions options;
  auto renderer = CreateCpuRenderer(options);
  renderer->SetMesh(model_->mesh);
  Rng rng(11);
  long mismatched = 0, compared = 0;
  for (int trial = 0; trial < 10; ++trial) {
    PoseBatch batch;
    batch.Append(RandomPose(rng));
    std::vector<DepthImage> full, tile;
    std::vector<LabelImage> full_labels, tile_labels;
    renderer->Render(RenderView::FullImage(camera_), batch, &full,
                     &full_labels);
    // A 64 x 64 box at an integer offset around the wrist, which sits
    // anywhere in the image.
    const Eigen::Vector2d wrist = camera_.Project(
        batch.Pose(0)[FindJoint("wrist")].col(3).cast<double>());
    const int x0 = int(std::floor(wrist.x())) - 32;
    const int y0 = int(std::floor(wrist.y())) - 32;
    long covered = 0;
    const RenderView view{
        camera_, {double(x0), double(y0), x0 + 64.0, y0 + 64.0}, 64, 64};
    renderer->Render(view, batch, &tile, &tile_labels);
    for (int y = 0; y < 64; ++y) {
      for (int x = 0; x < 64; ++x) {
        const float a = full[0](x0 + x, y0 + y), b = tile[0](x, y);
        ++compared;
        covered += b != kDefaultBackgroundDepth;
        if ((a == kDefaultBackgroundDepth) != (b == kDefaultBackgroundDepth) ||
            std::abs(a - b) > 1e-5f ||
            full_labels[0](x0 + x, y0 + y) != tile_labels[0](x, y)) {
          ++mismatched;
        }
      }
    }
    EXPECT_GT(covered, 64 * 64 / 5);
  }
  EXPECT_LE(mismatched, compared / 1000);
}

TEST_F(HandRenderTest, SameOutputWhateverTheThreadCount) {
  Rng rng(3);
  PoseBatch batch;
  for (int i = 0; i < 16; ++i) batch.Append(RandomPose(rng));
  const RenderView view{camera_, {150, 100, 350, 300}, 64, 64};
  std::vector<std::vector<DepthImage>> results;
  std::vector<std::vector<float>> energies;
  for (int threads : {1, 2, 3}) {
    RendererOptions options;
    options.num_threads = threads;
    auto renderer = CreateCpuRenderer(options);
    renderer->SetMesh(model_->mesh);
    results.emplace_back();
    renderer->Render(view, batch, &results.back(), nullptr);
    energies.emplace_back();
    renderer->Energies(view, batch, results[0][0], &energies.back());
  }
  EXPECT_EQ(results[0], results[1]);
  EXPECT_EQ(results[0], results[2]);
  EXPECT_EQ(energies[0], energies[1]);
  EXPECT_EQ(energies[0], energies[2]);
}

// Every instruction-set path of this CPU renders the same bits: depth,
// labels and energies, at tile and full-image sizes, with fragments on
// triangle edges and near the camera planes.
TEST_F(HandRenderTest, EveryInstructionSetRendersTheSameBits) {
  const std::vector<CpuSimd> paths = SupportedCpuSimd();
  ASSERT_FALSE(paths.empty());
  EXPECT_EQ(paths.front(), CpuSimd::kBaseline);
  EXPECT_EQ(ResolveCpuSimd(CpuSimd::kAuto), paths.back());
  std::printf("paths:");
  for (CpuSimd p : paths) std::printf(" %s", CpuSimdName(p).c_str());
  std::printf("\n");
  Rng rng(21);
  PoseBatch batch;
  for (int i = 0; i < 24; ++i) batch.Append(RandomPose(rng));
  const std::vector<RenderView> views = {
      {camera_, {150, 100, 350, 300}, 64, 64},
      {camera_, {120.5, 80.25, 380.5, 340.25}, 128, 128},
      RenderView::FullImage(camera_)};
  for (const RenderView& view : views) {
    std::vector<DepthImage> reference, depths;
    std::vector<LabelImage> reference_labels, labels;
    std::vector<float> reference_energies, energies;
    for (CpuSimd path : paths) {
      RendererOptions options;
      options.num_threads = 2;
      auto renderer = CreateCpuRenderer(options, path);
      renderer->SetMesh(model_->mesh);
      renderer->Render(view, batch, &depths, &labels);
      // Scored against another pose's render, so that energies are large.
      renderer->Energies(view, batch, depths[1], &energies);
      if (path == CpuSimd::kBaseline) {
        reference = depths;
        reference_labels = labels;
        reference_energies = energies;
        continue;
      }
      // Bit for bit: == on the floats, not a tolerance.
      EXPECT_EQ(depths, reference) << CpuSimdName(path) << " " << view.width;
      EXPECT_EQ(labels, reference_labels) << CpuSimdName(path);
      EXPECT_EQ(energies, reference_energies) << CpuSimdName(path);
    }
    EXPECT_GT(reference_energies[0], 1.0f);
  }
}

// Matrices made on demand, on the rendering threads (the CPU backend) or
// as a batch first (the default): the batch's energies either way.
TEST_F(HandRenderTest, EnergiesOfMatricesMadeOnDemandAreTheBatchs) {
  Rng rng(22);
  PoseBatch batch;
  for (int i = 0; i < 17; ++i) batch.Append(RandomPose(rng));
  const RenderView view{camera_, {150, 100, 350, 300}, 64, 64};
  RendererOptions options;
  options.num_threads = 2;
  auto renderer = CreateCpuRenderer(options);
  renderer->SetMesh(model_->mesh);
  std::vector<DepthImage> depths;
  renderer->Render(view, batch, &depths, nullptr);
  std::vector<float> expected, on_demand, by_default;
  renderer->Energies(view, batch, depths[3], &expected);
  const auto matrices = [&](int p, SkinMatrix* out) {
    std::copy(batch.Pose(p), batch.Pose(p) + batch.num_joints, out);
  };
  renderer->EnergiesOf(view, batch.num_poses, batch.num_joints, matrices,
                       depths[3], &on_demand);
  renderer->DepthRenderer::EnergiesOf(view, batch.num_poses, batch.num_joints,
                                      matrices, depths[3], &by_default);
  EXPECT_EQ(on_demand, expected);
  EXPECT_EQ(by_default, expected);
  EXPECT_EQ(expected[3], 0.0f);
  EXPECT_GT(expected[0], 1.0f);
  // Too few joints for the mesh: rejected before anything is rendered.
  EXPECT_THROW(
      renderer->EnergiesOf(view, 2, 1, matrices, depths[3], &on_demand), Error);
}

TEST_F(HandRenderTest, LabelsCoverEveryVisiblePartOfAnOpenHand) {
  auto renderer = CreateCpuRenderer({});
  renderer->SetMesh(model_->mesh);
  // Palm facing the camera: model +z (palmar) toward -z of the camera.
  Eigen::VectorXd theta = model_->layout().RestPose();
  PoseLayout::SetRotation(
      Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())),
      &theta);
  theta.segment<3>(PoseLayout::kTranslation) = Eigen::Vector3d(0, 0.05, 0.5);
  PoseBatch batch;
  batch.Append(SkinningMatrices(
      model_->skeleton,
      ForwardKinematics(model_->skeleton, model_->layout(), theta)));
  std::vector<DepthImage> depths;
  std::vector<LabelImage> labels;
  renderer->Render(RenderView::FullImage(camera_), batch, &depths, &labels);
  std::vector<int> counts(NumPartLabels(), 0);
  for (int i = 0; i < int(labels[0].size()); ++i) {
    const uint8_t l = labels[0].data()[i];
    counts[l]++;
    EXPECT_EQ(l == 0, depths[0].data()[i] == kDefaultBackgroundDepth);
  }
  for (int l = 1; l < NumPartLabels(); ++l) {
    EXPECT_GT(counts[l], 3) << PartLabelName(l);
  }
}

TEST_F(HandRenderTest, RejectsMismatchedInputs) {
  auto renderer = CreateCpuRenderer({});
  std::vector<DepthImage> depths;
  Rng rng(1);
  PoseBatch batch;
  batch.Append(RandomPose(rng));
  const RenderView view{camera_, {0, 0, 64, 64}, 64, 64};
  EXPECT_THROW(renderer->Render(view, batch, &depths, nullptr), Error);
  renderer->SetMesh(model_->mesh);
  std::vector<float> energies;
  EXPECT_THROW(renderer->Energies(view, batch, DepthImage(32, 32), &energies),
               Error);
  RenderView bad = view;
  bad.width = 0;
  EXPECT_THROW(renderer->Render(bad, batch, &depths, nullptr), Error);
}

}  // namespace
}  // namespace handtrack
