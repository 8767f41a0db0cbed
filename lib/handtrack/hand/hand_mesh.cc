#include "handtrack/hand/hand_mesh.h"

#include <cmath>
#include <map>
#include <utility>

#include "handtrack/util/error.h"

namespace handtrack {

void HandMesh::Validate(int num_joints, const std::string& source) const {
  const int m = NumVertices();
  HT_CHECK(m > 0, source, ": mesh has no vertices");
  HT_CHECK(!triangles.empty(), source, ": mesh has no triangles");
  HT_CHECK(joints.cols() == m && weights.cols() == m, source, ": skin has ",
           weights.cols(), " weight columns for ", m, " vertices");
  HT_CHECK(vertex_labels.size() == size_t(m), source, ": vertex label count ",
           vertex_labels.size(), " != ", m);
  HT_CHECK(triangle_labels.size() == triangles.size(), source,
           ": triangle label count ", triangle_labels.size(),
           " != ", triangles.size());
  for (size_t t = 0; t < triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      HT_CHECK(triangles[t][k] >= 0 && triangles[t][k] < m, source,
               ": triangle ", t, " has vertex index ", triangles[t][k],
               " out of range [0, ", m, ")");
    }
  }
  for (int v = 0; v < m; ++v) {
    float sum = 0.0f;
    for (int k = 0; k < kMaxInfluences; ++k) {
      const float w = weights(k, v);
      HT_CHECK(std::isfinite(w) && w >= 0.0f, source, ": vertex ", v,
               " has invalid skin weight ", w);
      if (w > 0.0f) {
        HT_CHECK(joints(k, v) >= 0 && joints(k, v) < num_joints, source,
                 ": vertex ", v, " is weighted to joint ", joints(k, v),
                 " but the skeleton has ", num_joints, " joints");
      }
      sum += w;
    }
    HT_CHECK(std::abs(sum - 1.0f) < 1e-3f, source, ": skin weights of vertex ",
             v, " sum to ", sum,
             ", expected 1 (files storing weights as normalized integers "
             "are misread by assimp; store them as floats)");
  }
}

void HandMesh::ComputeTriangleLabels() {
  triangle_labels.resize(triangles.size());
  for (size_t t = 0; t < triangles.size(); ++t) {
    const uint8_t a = vertex_labels[triangles[t][0]];
    const uint8_t b = vertex_labels[triangles[t][1]];
    const uint8_t c = vertex_labels[triangles[t][2]];
    triangle_labels[t] = (b == c && a != b) ? b : a;
  }
}

long CountNonManifoldEdges(const HandMesh& mesh) {
  std::map<std::pair<int, int>, int> directed;
  for (const auto& tri : mesh.triangles) {
    for (int k = 0; k < 3; ++k) directed[{tri[k], tri[(k + 1) % 3]}]++;
  }
  long bad = 0;
  for (const auto& [edge, count] : directed) {
    const auto it = directed.find({edge.second, edge.first});
    const int reverse = it == directed.end() ? 0 : it->second;
    if (count != 1 || reverse != 1) ++bad;
  }
  return bad;
}

double SignedVolume(const HandMesh& mesh) {
  double volume = 0.0;
  for (const auto& tri : mesh.triangles) {
    const Eigen::Vector3d a = mesh.rest_vertices.col(tri[0]).cast<double>();
    const Eigen::Vector3d b = mesh.rest_vertices.col(tri[1]).cast<double>();
    const Eigen::Vector3d c = mesh.rest_vertices.col(tri[2]).cast<double>();
    volume += a.dot(b.cross(c)) / 6.0;
  }
  return volume;
}

}  // namespace handtrack
