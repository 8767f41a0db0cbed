#include "handtrack/hand/mesh_simplify.h"

#include <meshoptimizer.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>

#include "handtrack/geometry/triangle.h"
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

MeshLevels BuildMeshLevels(const HandMesh& mesh, int levels, double ratio) {
  HT_CHECK(levels >= 1, "mesh levels of detail: ", levels, " levels");
  HT_CHECK(ratio > 1.0, "mesh levels of detail: ratio ", ratio, " must be > 1");
  constexpr int kMinTriangles = 64;
  MeshLevels out;
  out.meshes.push_back(mesh);
  out.error.push_back(0.0);
  for (int l = 1; l < levels; ++l) {
    const int target =
        // floor(N / ratio^l), with slack for ratio^l's round-off (sqrt(2)^2
        // is a little above 2); for ratio 2 exactly N >> l.
        int(std::floor(mesh.NumTriangles() / std::pow(ratio, double(l)) +
                       1e-9));
    if (target < kMinTriangles) break;
    out.meshes.push_back(SimplifyMesh(mesh, target));
    FitToSurface(mesh, &out.meshes.back());
    out.error.push_back(SurfaceDeviation(mesh, out.meshes.back()));
  }
  for (const HandMesh& m : out.meshes) {
    out.median_edge.push_back(MedianEdgeLength(m));
  }
  return out;
}

int ChooseMeshLevel(const MeshLevels& levels, double pixel_size, double scale,
                    double max_error_pixels) {
  int level = 0;
  while (level + 1 < levels.NumLevels() &&
         levels.error[level + 1] * scale <= max_error_pixels * pixel_size) {
    ++level;
  }
  return level;
}

namespace {

// For each rest-pose vertex of `from`, the nearest point of `to`'s surface:
// its triangle and barycentric coordinates. Triangles' bounding spheres
// (centroid, radius) rule them out for a vertex already closer to another.
struct Nearest {
  int triangle;
  Eigen::Vector3d weights;
  Eigen::Vector3d point;
};
std::vector<Nearest> NearestOnSurface(const HandMesh& from,
                                      const HandMesh& to) {
  HT_CHECK(!to.triangles.empty(), "surface distance: no triangles");
  const int n = to.NumTriangles();
  std::vector<Eigen::Vector3d> centre(n);
  std::vector<double> radius(n);
  for (int t = 0; t < n; ++t) {
    const auto& tri = to.triangles[t];
    centre[t] = (to.rest_vertices.col(tri[0]) + to.rest_vertices.col(tri[1]) +
                 to.rest_vertices.col(tri[2]))
                    .cast<double>() /
                3.0;
    radius[t] = 0.0;
    for (int k = 0; k < 3; ++k) {
      radius[t] = std::max(
          radius[t],
          (to.rest_vertices.col(tri[k]).cast<double>() - centre[t]).norm());
    }
  }
  std::vector<Nearest> out(from.NumVertices());
  for (int v = 0; v < from.NumVertices(); ++v) {
    const Eigen::Vector3d p = from.rest_vertices.col(v).cast<double>();
    double best = std::numeric_limits<double>::infinity();
    for (int t = 0; t < n; ++t) {
      if ((p - centre[t]).norm() - radius[t] >= best) continue;
      const auto& tri = to.triangles[t];
      const Eigen::Vector3d a = to.rest_vertices.col(tri[0]).cast<double>();
      const Eigen::Vector3d b = to.rest_vertices.col(tri[1]).cast<double>();
      const Eigen::Vector3d c = to.rest_vertices.col(tri[2]).cast<double>();
      const Eigen::Vector3d w = ClosestOnTriangle(p, a, b, c);
      const Eigen::Vector3d q = w[0] * a + w[1] * b + w[2] * c;
      const double d = (p - q).norm();
      if (d < best) {
        best = d;
        out[v] = {t, w, q};
      }
    }
  }
  return out;
}

}  // namespace

double SurfaceDeviation(const HandMesh& from, const HandMesh& to) {
  const std::vector<Nearest> nearest = NearestOnSurface(from, to);
  double worst = 0.0;
  for (int v = 0; v < from.NumVertices(); ++v) {
    worst = std::max(
        worst,
        (from.rest_vertices.col(v).cast<double>() - nearest[v].point).norm());
  }
  return worst;
}

void FitToSurface(const HandMesh& full, HandMesh* coarse) {
  const std::vector<Nearest> nearest = NearestOnSurface(full, *coarse);
  const int m = coarse->NumVertices();
  // Outward unit face normals and area-weighted vertex normals.
  std::vector<Eigen::Vector3d> face(coarse->triangles.size());
  std::vector<Eigen::Vector3d> normal(m, Eigen::Vector3d::Zero());
  for (size_t t = 0; t < coarse->triangles.size(); ++t) {
    const auto& tri = coarse->triangles[t];
    const Eigen::Vector3d a = coarse->rest_vertices.col(tri[0]).cast<double>();
    const Eigen::Vector3d n =
        (coarse->rest_vertices.col(tri[1]).cast<double>() - a)
            .cross(coarse->rest_vertices.col(tri[2]).cast<double>() - a);
    face[t] = n.normalized();
    for (int k = 0; k < 3; ++k) normal[tri[k]] += n;
  }
  std::vector<double> sum(m, 0.0), weight(m, 0.0);
  for (int v = 0; v < full.NumVertices(); ++v) {
    const Nearest& q = nearest[v];
    const double d = (full.rest_vertices.col(v).cast<double>() - q.point)
                         .dot(face[q.triangle]);
    const auto& tri = coarse->triangles[q.triangle];
    for (int k = 0; k < 3; ++k) {
      sum[tri[k]] += q.weights[k] * d;
      weight[tri[k]] += q.weights[k];
    }
  }
  for (int v = 0; v < m; ++v) {
    if (weight[v] <= 0.0 || normal[v].squaredNorm() == 0.0) continue;
    coarse->rest_vertices.col(v) +=
        (sum[v] / weight[v] * normal[v].normalized()).cast<float>();
  }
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
