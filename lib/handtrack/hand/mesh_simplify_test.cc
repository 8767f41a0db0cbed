#include "handtrack/hand/mesh_simplify.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>

#include "handtrack/hand/mesh_io.h"
#include "handtrack/util/error.h"

namespace handtrack {
namespace {

const std::filesystem::path kHand =
    std::filesystem::path(HANDTRACK_SOURCE_DIR) / "models" / "hands" /
    "adult_medium.glb";

// Rest positions as keys, to find a simplified vertex in the full mesh.
std::map<std::array<float, 3>, int> ByPosition(const HandMesh& mesh) {
  std::map<std::array<float, 3>, int> out;
  for (int v = 0; v < mesh.NumVertices(); ++v) {
    out[{mesh.rest_vertices(0, v), mesh.rest_vertices(1, v),
         mesh.rest_vertices(2, v)}] = v;
  }
  return out;
}

TEST(SimplifyMesh, KeepsVerticesAndTheirSkinAndStaysClosed) {
  const HandModel model = LoadHandMesh(kHand);
  const HandMesh& full = model.mesh;
  const HandMesh coarse = SimplifyMesh(full, 500);
  EXPECT_LE(coarse.NumTriangles(), 500);
  EXPECT_GE(coarse.NumTriangles(), 400);
  EXPECT_LT(coarse.NumVertices(), full.NumVertices() / 3);
  EXPECT_NO_THROW(coarse.Validate(model.skeleton.NumJoints(), "coarse"));
  EXPECT_EQ(CountNonManifoldEdges(coarse), 0);
  // Collapses remove volume only where the surface curves: within 5 %.
  EXPECT_NEAR(SignedVolume(coarse), SignedVolume(full),
              0.05 * SignedVolume(full));
  // Every vertex is one of the full mesh's, with its influences and label.
  const auto index = ByPosition(full);
  for (int v = 0; v < coarse.NumVertices(); ++v) {
    const auto it =
        index.find({coarse.rest_vertices(0, v), coarse.rest_vertices(1, v),
                    coarse.rest_vertices(2, v)});
    ASSERT_NE(it, index.end()) << "vertex " << v << " moved";
    EXPECT_EQ(coarse.joints.col(v), full.joints.col(it->second)) << v;
    EXPECT_EQ(coarse.weights.col(v), full.weights.col(it->second)) << v;
    EXPECT_EQ(coarse.vertex_labels[v], full.vertex_labels[it->second]) << v;
  }
  // Triangle labels follow the vertex labels (majority of three).
  ASSERT_EQ(coarse.triangle_labels.size(), coarse.triangles.size());
  for (int t = 0; t < coarse.NumTriangles(); ++t) {
    const auto& tri = coarse.triangles[t];
    const uint8_t a = coarse.vertex_labels[tri[0]],
                  b = coarse.vertex_labels[tri[1]],
                  c = coarse.vertex_labels[tri[2]];
    EXPECT_EQ(coarse.triangle_labels[t], (b == c && a != b) ? b : a) << t;
  }
  // A target above the triangle count changes nothing.
  const HandMesh same = SimplifyMesh(full, full.NumTriangles());
  EXPECT_EQ(same.rest_vertices, full.rest_vertices);
  EXPECT_EQ(same.triangles, full.triangles);
}

TEST(SimplifyMesh, TriangleLabelsAloneBecomeVertexLabelsAndBack) {
  HandMesh mesh = LoadHandMesh(kHand).mesh;
  mesh.vertex_labels.clear();
  const HandMesh coarse = SimplifyMesh(mesh, 500);
  EXPECT_TRUE(coarse.vertex_labels.empty());
  ASSERT_EQ(coarse.triangle_labels.size(), coarse.triangles.size());
  // Labels survive: every part of the hand keeps triangles.
  std::map<uint8_t, int> before, after;
  for (uint8_t l : mesh.triangle_labels) before[l]++;
  for (uint8_t l : coarse.triangle_labels) after[l]++;
  for (const auto& [label, n] : before)
    EXPECT_GT(after[label], 0) << int(label);
}

TEST(MeshLevels, HalveTheTrianglesAndLengthenTheEdges) {
  const HandMesh full = LoadHandMesh(kHand).mesh;
  const MeshLevels levels = BuildMeshLevels(full, 4);
  ASSERT_EQ(levels.NumLevels(), 4);
  EXPECT_EQ(levels.meshes[0].triangles, full.triangles);
  for (int l = 1; l < 4; ++l) {
    EXPECT_LE(levels.meshes[l].NumTriangles(), full.NumTriangles() >> l) << l;
    EXPECT_GE(levels.meshes[l].NumTriangles(), 0.8 * (full.NumTriangles() >> l))
        << l;
    // Half the triangles over the same area: edges about sqrt(2) longer.
    EXPECT_GT(levels.median_edge[l], 1.2 * levels.median_edge[l - 1]) << l;
    EXPECT_LT(levels.median_edge[l], 1.8 * levels.median_edge[l - 1]) << l;
  }
  // Never below 64 triangles.
  EXPECT_LE(BuildMeshLevels(full, 12).NumLevels(), 5);
  EXPECT_THROW(BuildMeshLevels(full, 0), Error);
  EXPECT_THROW(SimplifyMesh(full, 0), Error);
}

TEST(MeshLevels, AFinerRatioGivesLevelsInBetweenWithGrowingErrors) {
  const HandMesh full = LoadHandMesh(kHand).mesh;
  const double ratio = std::sqrt(2.0);
  const MeshLevels levels = BuildMeshLevels(full, 5, ratio);
  ASSERT_EQ(levels.NumLevels(), 5);
  for (int l = 1; l < 5; ++l) {
    const double target = full.NumTriangles() / std::pow(ratio, l);
    EXPECT_LE(levels.meshes[l].NumTriangles(), target + 1e-6) << l;
    EXPECT_GE(levels.meshes[l].NumTriangles(), 0.8 * target) << l;
    EXPECT_LT(levels.meshes[l].NumTriangles(),
              levels.meshes[l - 1].NumTriangles())
        << l;
    EXPECT_GE(levels.error[l], levels.error[l - 1]) << l;
  }
  // Every other level is a halving, like ratio 2's levels.
  const MeshLevels halves = BuildMeshLevels(full, 3);
  EXPECT_EQ(levels.meshes[2].NumTriangles(), halves.meshes[1].NumTriangles());
  EXPECT_THROW(BuildMeshLevels(full, 3, 1.0), Error);
}

TEST(MeshLevels, FittingToTheFullSurfaceUndoesTheShrinking) {
  const HandMesh full = LoadHandMesh(kHand).mesh;
  const HandMesh kept = SimplifyMesh(full, 500);
  HandMesh fitted = kept;
  FitToSurface(full, &fitted);
  // Kept vertices lie on the full surface, so the coarse one cuts inside:
  // the volume shrinks by a few percent. Fitted, it is within 2 %, and the
  // full surface's largest distance from it falls.
  const double v = SignedVolume(full);
  EXPECT_LT(SignedVolume(kept), 0.98 * v);
  EXPECT_NEAR(SignedVolume(fitted), v, 0.02 * v);
  EXPECT_LT(std::abs(SignedVolume(fitted) - v),
            0.5 * std::abs(SignedVolume(kept) - v));
  EXPECT_LT(SurfaceDeviation(full, fitted), 0.9 * SurfaceDeviation(full, kept));
  EXPECT_EQ(SurfaceDeviation(full, full), 0.0);
  EXPECT_EQ(CountNonManifoldEdges(fitted), 0);
  EXPECT_EQ(fitted.weights, kept.weights);
}

TEST(MeshLevels, MedianEdgeOfAKnownTriangle) {
  HandMesh mesh;
  mesh.rest_vertices.resize(3, 3);
  mesh.rest_vertices << 0, 3, 0, 0, 0, 4, 0, 0, 0;  // edges 3, 5, 4
  mesh.triangles = {Eigen::Vector3i(0, 1, 2)};
  EXPECT_FLOAT_EQ(MedianEdgeLength(mesh), 4.0);
  EXPECT_EQ(MedianEdgeLength(HandMesh()), 0.0);
}

}  // namespace
}  // namespace handtrack
