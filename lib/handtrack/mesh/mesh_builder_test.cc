#include "handtrack/mesh/mesh_builder.h"

#include <gtest/gtest.h>

#include "handtrack/hand/kinematics.h"
#include "handtrack/hand/shape_sampler.h"
#include "handtrack/mesh/test_hand.h"

namespace handtrack {
namespace {

TEST(MeshBuilder, IsClosedOutwardAndSkinned) {
  const HandModel& model = CoarseTestHand();
  const HandMesh& mesh = model.mesh;
  EXPECT_GT(mesh.NumTriangles(), 1000);
  EXPECT_EQ(CountNonManifoldEdges(mesh), 0);
  EXPECT_GT(SignedVolume(mesh), 0.0);
  for (int v = 0; v < mesh.NumVertices(); ++v) {
    EXPECT_NEAR(mesh.weights.col(v).sum(), 1.0f, 1e-5f);
    EXPECT_GE(mesh.weights.col(v).minCoeff(), 0.0f);
  }
}

TEST(MeshBuilder, HasForearmOfAtLeast15cmAndEveryPart) {
  const HandMesh& mesh = CoarseTestHand().mesh;
  const float min_y = mesh.rest_vertices.row(1).minCoeff();
  EXPECT_LT(min_y, -0.15f);
  std::vector<int> counts(NumPartLabels(), 0);
  for (uint8_t l : mesh.triangle_labels) counts[l]++;
  EXPECT_EQ(counts[kLabelBackground], 0);
  for (int l = 1; l < NumPartLabels(); ++l) {
    EXPECT_GT(counts[l], 5) << PartLabelName(l);
  }
}

TEST(MeshBuilder, BindPoseReproducesRestMesh) {
  const HandModel& model = CoarseTestHand();
  const auto frames = ForwardKinematics(model.skeleton, model.layout(),
                                        model.layout().RestPose());
  const Eigen::Matrix3Xf skinned =
      LinearBlendSkin(model.mesh, SkinningMatrices(model.skeleton, frames));
  EXPECT_LT((skinned - model.mesh.rest_vertices).cwiseAbs().maxCoeff(), 1e-6f);
}

TEST(MeshBuilder, FlexedFingertipVerticesFollowTheirBone) {
  const HandModel& model = CoarseTestHand();
  Eigen::VectorXd theta = model.layout().RestPose();
  const int pip = FindJoint("index_pip");
  theta[model.layout().JointOffset(pip) + kDofFlexion] = M_PI / 2;
  const auto frames = ForwardKinematics(model.skeleton, model.layout(), theta);
  const Eigen::Matrix3Xf skinned =
      LinearBlendSkin(model.mesh, SkinningMatrices(model.skeleton, frames));
  const int tip_label = kLabelFirstDigitSegment + 3 * 1 + 2;  // index distal
  const Eigen::Vector3d tip = frames[FindJoint("index_tip")].translation();
  int checked = 0;
  for (int v = 0; v < model.mesh.NumVertices(); ++v) {
    if (model.mesh.vertex_labels[v] != tip_label) continue;
    // Distal-segment vertices stay within the fingertip radius of the bone.
    const Eigen::Vector3d dip = frames[FindJoint("index_dip")].translation();
    const Eigen::Vector3d p = skinned.col(v).cast<double>();
    const Eigen::Vector3d axis = (tip - dip).normalized();
    const double along =
        std::clamp((p - dip).dot(axis), 0.0, (tip - dip).norm());
    EXPECT_LT((p - (dip + along * axis)).norm(), 0.013);
    ++checked;
  }
  EXPECT_GT(checked, 10);
}

// Random hands (hand/shape_sampler.h) build closed, outward meshes with
// every part: the smallest and the largest scale of 40 draws, 2 mm voxels.
TEST(MeshBuilder, RandomShapesBuildClosedHands) {
  HandShape smallest, largest;
  smallest.scale = 10;
  largest.scale = 0;
  for (uint64_t seed = 0; seed < 40; ++seed) {
    const HandShape s =
        SampleHandShape(DefaultHandShape(), ShapeDistribution{}, seed);
    if (s.scale < smallest.scale) smallest = s;
    if (s.scale > largest.scale) largest = s;
  }
  MeshBuildOptions options;
  options.voxel_size = 0.002;
  for (const HandShape& shape : {smallest, largest}) {
    const HandModel model = BuildHandModel(shape, options);
    EXPECT_EQ(CountNonManifoldEdges(model.mesh), 0) << shape.name;
    EXPECT_GT(SignedVolume(model.mesh), 0.0) << shape.name;
    std::vector<int> counts(NumPartLabels(), 0);
    for (uint8_t l : model.mesh.triangle_labels) counts[l]++;
    for (int l = 1; l < NumPartLabels(); ++l) {
      EXPECT_GT(counts[l], 5) << shape.name << " " << PartLabelName(l);
    }
  }
}

}  // namespace
}  // namespace handtrack

namespace handtrack {
namespace {

TEST(MeshBuilder, SimplifiedMeshesStayClosedAtEveryDetail) {
  for (int target : {0, 1000, 5000, 20000}) {
    MeshBuildOptions options;
    options.voxel_size = 0.002;
    options.target_triangles = target;
    const HandModel model = BuildHandModel(DefaultHandShape(), options);
    EXPECT_EQ(CountNonManifoldEdges(model.mesh), 0) << target;
    if (target > 0 && target < 20000) {
      EXPECT_NEAR(model.mesh.NumTriangles(), target, 0.01 * target);
    }
  }
}

}  // namespace
}  // namespace handtrack

namespace handtrack {
namespace {

TEST(MeshBuilder, SameMeshWhateverTheThreadCount) {
  MeshBuildOptions options;
  options.voxel_size = 0.002;
  options.num_threads = 1;
  const HandModel one = BuildHandModel(DefaultHandShape(), options);
  options.num_threads = 2;
  const HandModel two = BuildHandModel(DefaultHandShape(), options);
  EXPECT_EQ(one.mesh.rest_vertices, two.mesh.rest_vertices);
  EXPECT_EQ(one.mesh.triangles, two.mesh.triangles);
  EXPECT_EQ(one.mesh.weights, two.mesh.weights);
  EXPECT_EQ(one.mesh.vertex_labels, two.mesh.vertex_labels);
}

}  // namespace
}  // namespace handtrack
