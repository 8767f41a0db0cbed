#include <gtest/gtest.h>

#include "handtrack/hand/kinematics.h"
#include "handtrack/mesh/mesh_builder.h"
#include "handtrack/mesh/test_hand.h"
#include "handtrack/render/cpu/cpu_renderer.h"
#include "handtrack/render/depth_renderer.h"

namespace handtrack {
namespace {

TEST(GoldenEnergy, ZeroForIdenticalAndTauWhereOneIsBackground) {
  DepthImage a(8, 8, kDefaultBackgroundDepth);
  for (int x = 0; x < 8; ++x) a(x, 3) = 0.5f + 0.01f * x;
  EXPECT_EQ(GoldenEnergy(a, a, 0.1f), 0.0);
  const DepthImage empty(8, 8, kDefaultBackgroundDepth);
  EXPECT_NEAR(GoldenEnergy(a, empty, 0.1f), 8 * 0.1, 1e-6);
  EXPECT_NEAR(GoldenEnergy(empty, a, 0.05f), 8 * 0.05, 1e-6);
  DepthImage b = a;
  b(2, 3) += 0.03f;  // below tau: counts its difference
  EXPECT_NEAR(GoldenEnergy(a, b, 0.1f), 0.03, 1e-6);
  EXPECT_THROW(GoldenEnergy(a, DepthImage(4, 4), 0.1f), Error);
}

TEST(GoldenEnergy, RendererEnergiesMatchReferenceOnHand) {
  const HandModel& model = CoarseTestHand();
  RendererOptions options;
  auto renderer = CreateCpuRenderer(options);
  renderer->SetMesh(model.mesh);
  PoseBatch batch;
  for (int i = 0; i < 5; ++i) {
    Eigen::VectorXd theta = model.layout().RestPose();
    theta.segment<3>(PoseLayout::kTranslation) =
        Eigen::Vector3d(0.01 * i, 0, 0.5 + 0.01 * i);
    batch.Append(SkinningMatrices(
        model.skeleton,
        ForwardKinematics(model.skeleton, model.layout(), theta)));
  }
  const RenderView view{CameraIntrinsics(), {180, 100, 308, 228}, 64, 64};
  std::vector<DepthImage> depths;
  renderer->Render(view, batch, &depths, nullptr);
  std::vector<float> energies;
  renderer->Energies(view, batch, depths[0], &energies);
  EXPECT_EQ(energies[0], 0.0f);
  for (int i = 1; i < 5; ++i) {
    EXPECT_NEAR(energies[i], GoldenEnergy(depths[0], depths[i], 0.1f),
                1e-4 * energies[i]);
    EXPECT_GT(energies[i], energies[i - 1]);
  }
  // Against an empty observation every covered pixel costs exactly tau.
  const DepthImage empty(64, 64, options.background_depth);
  renderer->Energies(view, batch, empty, &energies);
  long covered = 0;
  for (float z : depths[0].pixels()) covered += z != options.background_depth;
  EXPECT_GT(covered, 500);
  EXPECT_NEAR(energies[0], covered * 0.1, 1e-3);
}

}  // namespace
}  // namespace handtrack
