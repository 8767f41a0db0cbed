#pragma once

#include <Eigen/Core>
#include <vector>

namespace handtrack {

// A closed triangle mesh: the convex hull of a point set.
struct HullMesh {
  std::vector<Eigen::Vector3d> vertices;   // the input points on the hull
  std::vector<Eigen::Vector3i> triangles;  // counter-clockwise from outside
};

// The convex hull of `points` (incremental construction: a starting
// tetrahedron, then each point replaces the faces it sees by a fan over
// their horizon). Points within a relative tolerance of the hull are
// dropped, so the result is a closed, consistently oriented triangle mesh
// whose vertices are a subset of the input. Throws when the points do not
// span three dimensions (fewer than four, or all within the tolerance of a
// plane).
HullMesh ConvexHull(const std::vector<Eigen::Vector3d>& points);

}  // namespace handtrack
