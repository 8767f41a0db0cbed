#include "handtrack/hand/mesh_simplify.h"

#include <meshoptimizer.h>

#include <algorithm>
#include <array>
#include <map>

#include "handtrack/util/error.h"

namespace handtrack {

HandMesh SimplifyMesh(const HandMesh& mesh, int target_triangles) {
  HT_CHECK(target_triangles > 0, "mesh simplification: target of ",
           target_triangles, " triangles");
  if (mesh.NumTriangles() <= target_triangles) return mesh;
  const size_t num_vertices = size_t(mesh.NumVertices());
  std::vector<unsigned> indices;
  indices.reserve(3 * mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      HT_CHECK(t[k] >= 0 && size_t(t[k]) < num_vertices,
               "mesh simplification: vertex index ", t[k], " of ",
               num_vertices);
      indices.push_back(unsigned(t[k]));
    }
  }
  std::vector<unsigned> simplified(indices.size());
  size_t count =
      meshopt_simplify(simplified.data(), indices.data(), indices.size(),
                       mesh.rest_vertices.data(), num_vertices,
                       3 * sizeof(float), size_t(target_triangles) * 3,
                       /*target_error=*/1.0f, /*options=*/0, nullptr);
  simplified.resize(count);
  // Edge collapse occasionally leaves a "fin": two triangles on the same
  // three vertices, facing each other, whose edges are then used four times.
  // They enclose nothing; dropping both keeps the surface manifold.
  std::map<std::array<unsigned, 3>, int> uses;
  auto key = [&](size_t t) {
    std::array<unsigned, 3> k = {simplified[3 * t], simplified[3 * t + 1],
                                 simplified[3 * t + 2]};
    std::sort(k.begin(), k.end());
    return k;
  };
  for (size_t t = 0; t < count / 3; ++t) uses[key(t)]++;
  size_t kept_indices = 0;
  for (size_t t = 0; t < count / 3; ++t) {
    if (uses[key(t)] > 1) continue;
    for (int k = 0; k < 3; ++k) {
      simplified[kept_indices++] = simplified[3 * t + k];
    }
  }
  simplified.resize(kept_indices);
  count = kept_indices;
  meshopt_optimizeVertexCache(simplified.data(), simplified.data(), count,
                              num_vertices);
  // Vertices in order of first use (as meshopt_optimizeVertexFetch orders
  // them), every attribute stream moved by the same table.
  std::vector<unsigned> remap(num_vertices);
  const size_t kept = meshopt_optimizeVertexFetchRemap(
      remap.data(), simplified.data(), count, num_vertices);
  meshopt_remapIndexBuffer(simplified.data(), simplified.data(), count,
                           remap.data());

  // Vertex labels of a mesh that has triangle labels only: each vertex's
  // first triangle's.
  std::vector<uint8_t> vertex_labels = mesh.vertex_labels;
  const bool from_triangles =
      vertex_labels.empty() && !mesh.triangle_labels.empty();
  if (from_triangles) {
    HT_CHECK(mesh.triangle_labels.size() == mesh.triangles.size(),
             "mesh simplification: ", mesh.triangle_labels.size(),
             " triangle labels for ", mesh.triangles.size(), " triangles");
    vertex_labels.assign(num_vertices, 0);
    std::vector<bool> seen(num_vertices, false);
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
      for (int k = 0; k < 3; ++k) {
        const int v = mesh.triangles[t][k];
        if (!seen[v]) vertex_labels[v] = mesh.triangle_labels[t];
        seen[v] = true;
      }
    }
  }
  const bool has_weights = mesh.weights.cols() == long(num_vertices) &&
                           mesh.joints.cols() == long(num_vertices);
  HandMesh out;
  out.rest_vertices.resize(3, long(kept));
  if (has_weights) {
    out.joints.resize(kMaxInfluences, long(kept));
    out.weights.resize(kMaxInfluences, long(kept));
  }
  std::vector<uint8_t> out_vertex_labels(vertex_labels.empty() ? 0 : kept);
  for (size_t v = 0; v < num_vertices; ++v) {
    const unsigned to = remap[v];
    if (to == ~0u) continue;
    out.rest_vertices.col(to) = mesh.rest_vertices.col(long(v));
    if (has_weights) {
      out.joints.col(to) = mesh.joints.col(long(v));
      out.weights.col(to) = mesh.weights.col(long(v));
    }
    if (!vertex_labels.empty()) out_vertex_labels[to] = vertex_labels[v];
  }
  out.triangles.resize(count / 3);
  for (size_t t = 0; t < count / 3; ++t) {
    out.triangles[t] =
        Eigen::Vector3i(int(simplified[3 * t]), int(simplified[3 * t + 1]),
                        int(simplified[3 * t + 2]));
  }
  if (!out_vertex_labels.empty()) {
    out.vertex_labels = std::move(out_vertex_labels);
    if (!mesh.triangle_labels.empty() || !mesh.vertex_labels.empty()) {
      out.ComputeTriangleLabels();
    }
    if (from_triangles) out.vertex_labels.clear();
  }
  return out;
}

MeshLevels BuildMeshLevels(const HandMesh& mesh, int levels) {
  HT_CHECK(levels >= 1, "mesh levels of detail: ", levels, " levels");
  constexpr int kMinTriangles = 64;
  MeshLevels out;
  out.meshes.push_back(mesh);
  for (int l = 1; l < levels; ++l) {
    const int target = mesh.NumTriangles() >> l;
    if (target < kMinTriangles) break;
    out.meshes.push_back(SimplifyMesh(mesh, target));
  }
  for (const HandMesh& m : out.meshes) {
    out.median_edge.push_back(MedianEdgeLength(m));
  }
  return out;
}

double MedianEdgeLength(const HandMesh& mesh) {
  std::vector<float> lengths;
  lengths.reserve(3 * mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      lengths.push_back((mesh.rest_vertices.col(t[k]) -
                         mesh.rest_vertices.col(t[(k + 1) % 3]))
                            .norm());
    }
  }
  if (lengths.empty()) return 0.0;
  auto mid = lengths.begin() + long(lengths.size() / 2);
  std::nth_element(lengths.begin(), mid, lengths.end());
  return double(*mid);
}

}  // namespace handtrack
