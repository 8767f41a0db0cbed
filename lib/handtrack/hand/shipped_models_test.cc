// The meshes committed under models/hands/ are valid, complete and what the
// builder makes today from the shipped shapes.
#include <gtest/gtest.h>

#include <filesystem>

#include "handtrack/hand/kinematics.h"
#include "handtrack/hand/mesh_io.h"
#include "handtrack/mesh/mesh_builder.h"

namespace handtrack {
namespace {
namespace fs = std::filesystem;

const fs::path kModels = fs::path(HANDTRACK_SOURCE_DIR) / "models" / "hands";

class ShippedModelTest : public ::testing::TestWithParam<const char*> {};

TEST_P(ShippedModelTest, IsClosedSkinnedAndHasAForearm) {
  const HandModel model =
      LoadHandMesh(kModels / (std::string(GetParam()) + ".glb"));
  const HandMesh& mesh = model.mesh;
  EXPECT_EQ(CountNonManifoldEdges(mesh), 0);
  EXPECT_GT(SignedVolume(mesh), 0.0);
  EXPECT_GE(mesh.NumTriangles(), 1900);
  for (int v = 0; v < mesh.NumVertices(); ++v) {
    ASSERT_NEAR(mesh.weights.col(v).sum(), 1.0f, 1e-5f) << v;
  }
  // Forearm reaches at least 15 cm from the wrist.
  const Eigen::Vector3f wrist =
      model.skeleton.RestPosition(FindJoint("wrist")).cast<float>();
  float reach = 0.0f;
  for (int v = 0; v < mesh.NumVertices(); ++v) {
    if (mesh.vertex_labels[v] == kLabelForearm) {
      reach = std::max(reach, wrist.y() - mesh.rest_vertices(1, v));
    }
  }
  EXPECT_GE(reach, 0.15f);
  const auto frames = ForwardKinematics(model.skeleton, model.layout(),
                                        model.layout().RestPose());
  const Eigen::Matrix3Xf bind =
      LinearBlendSkin(mesh, SkinningMatrices(model.skeleton, frames));
  EXPECT_LT((bind - mesh.rest_vertices).cwiseAbs().maxCoeff(), 1e-6f);
}

INSTANTIATE_TEST_SUITE_P(AllShapes, ShippedModelTest,
                         ::testing::Values("adult_large", "adult_medium",
                                           "adult_small", "slender", "child",
                                           "adult_medium_hd"));

TEST(ShippedModels, DefaultMeshIsWhatTheBuilderMakes) {
  const HandModel shipped = LoadHandMesh(kModels / "adult_medium.glb");
  const HandModel built =
      BuildHandModel(DefaultHandShape(), MeshBuildOptions());
  ASSERT_EQ(shipped.mesh.NumVertices(), built.mesh.NumVertices())
      << "rebuild models/hands with handtrack-mesh --all";
  ASSERT_EQ(shipped.mesh.triangles, built.mesh.triangles);
  EXPECT_LT((shipped.mesh.rest_vertices - built.mesh.rest_vertices)
                .cwiseAbs()
                .maxCoeff(),
            1e-6f);
  EXPECT_EQ(shipped.mesh.vertex_labels, built.mesh.vertex_labels);
}

}  // namespace
}  // namespace handtrack
