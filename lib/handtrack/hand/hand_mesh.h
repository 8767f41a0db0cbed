#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

namespace handtrack {

// Influences per vertex in linear blend skinning.
inline constexpr int kMaxInfluences = 4;

// A skinned triangle mesh in its rest pose (model frame, metres). Triangles
// wind counter-clockwise seen from outside.
struct HandMesh {
  Eigen::Matrix3Xf rest_vertices;  // 3 x M
  std::vector<Eigen::Vector3i> triangles;
  // Per vertex up to kMaxInfluences (joint, weight) pairs; unused slots have
  // weight 0 and joint 0. Weights of a vertex sum to 1.
  Eigen::Matrix<int32_t, kMaxInfluences, Eigen::Dynamic> joints;
  Eigen::Matrix<float, kMaxInfluences, Eigen::Dynamic> weights;
  std::vector<uint8_t> vertex_labels;    // part label per vertex
  std::vector<uint8_t> triangle_labels;  // part label per triangle

  int NumVertices() const { return static_cast<int>(rest_vertices.cols()); }
  int NumTriangles() const { return static_cast<int>(triangles.size()); }

  // Throws naming `source` and the first problem: indices out of range,
  // weights negative or not summing to 1 (within 1e-3), label arrays of the
  // wrong size.
  void Validate(int num_joints, const std::string& source) const;

  // Derives triangle labels from vertex labels (majority of the three, the
  // first vertex's on a three-way tie).
  void ComputeTriangleLabels();
};

// Edges used by other than exactly two triangles, or used twice in the same
// direction (0 for a closed, consistently oriented surface).
long CountNonManifoldEdges(const HandMesh& mesh);

// Signed volume enclosed by the mesh (positive when outward-facing).
double SignedVolume(const HandMesh& mesh);

}  // namespace handtrack
