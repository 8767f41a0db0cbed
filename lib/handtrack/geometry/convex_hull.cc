#include "handtrack/geometry/convex_hull.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdint>
#include <unordered_map>

#include "handtrack/util/error.h"

namespace handtrack {

namespace {

struct Face {
  int v[3];
  Eigen::Vector3d normal;  // unit, outward
  double offset = 0.0;     // normal . x = offset on the plane
  bool alive = true;
};

uint64_t EdgeKey(int a, int b) {
  return (uint64_t(uint32_t(a)) << 32) | uint64_t(uint32_t(b));
}

}  // namespace

HullMesh ConvexHull(const std::vector<Eigen::Vector3d>& points) {
  const int n = int(points.size());
  HT_CHECK(n >= 4, "convex hull: need at least 4 points, got ", n);
  Eigen::Vector3d lo = points[0], hi = points[0];
  for (const auto& p : points) {
    HT_CHECK(p.allFinite(), "convex hull: a point is not finite");
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double eps = 1e-9 * std::max((hi - lo).maxCoeff(), 1e-300);

  // The starting tetrahedron: two far-apart points, the point farthest
  // from their line and the one farthest from their plane.
  int i0 = 0;
  for (int i = 1; i < n; ++i) {
    if (points[i].x() < points[i0].x()) i0 = i;
  }
  auto farthest = [&](auto&& distance) {
    int best = -1;
    double best_d = eps;
    for (int i = 0; i < n; ++i) {
      const double d = distance(points[i]);
      if (d > best_d) best = i, best_d = d;
    }
    return best;
  };
  const int i1 = farthest(
      [&](const Eigen::Vector3d& p) { return (p - points[i0]).norm(); });
  HT_CHECK(i1 >= 0, "convex hull: all points coincide");
  const Eigen::Vector3d axis = (points[i1] - points[i0]).normalized();
  const int i2 = farthest([&](const Eigen::Vector3d& p) {
    return (p - points[i0]).cross(axis).norm();
  });
  HT_CHECK(i2 >= 0, "convex hull: all points lie on a line");
  const Eigen::Vector3d plane_n =
      (points[i1] - points[i0]).cross(points[i2] - points[i0]).normalized();
  const int i3 = farthest([&](const Eigen::Vector3d& p) {
    return std::abs(plane_n.dot(p - points[i0]));
  });
  HT_CHECK(i3 >= 0, "convex hull: all points lie in a plane");
  const Eigen::Vector3d inside =
      (points[i0] + points[i1] + points[i2] + points[i3]) / 4.0;

  std::vector<Face> faces;
  std::unordered_map<uint64_t, int> edge_face;  // directed edge -> face
  auto add_face = [&](int a, int b, int c) {
    Face f;
    f.v[0] = a, f.v[1] = b, f.v[2] = c;
    f.normal =
        (points[b] - points[a]).cross(points[c] - points[a]).normalized();
    f.offset = f.normal.dot(points[a]);
    const int id = int(faces.size());
    faces.push_back(f);
    for (int k = 0; k < 3; ++k)
      edge_face[EdgeKey(f.v[k], f.v[(k + 1) % 3])] = id;
  };
  auto add_outward = [&](int a, int b, int c) {
    const Eigen::Vector3d nrm =
        (points[b] - points[a]).cross(points[c] - points[a]);
    if (nrm.dot(points[a] - inside) < 0) std::swap(b, c);
    add_face(a, b, c);
  };
  add_outward(i0, i1, i2);
  add_outward(i0, i1, i3);
  add_outward(i0, i2, i3);
  add_outward(i1, i2, i3);

  std::vector<int> visible;
  std::vector<std::pair<int, int>> horizon;
  for (int p = 0; p < n; ++p) {
    if (p == i0 || p == i1 || p == i2 || p == i3) continue;
    visible.clear();
    for (int f = 0; f < int(faces.size()); ++f) {
      if (faces[f].alive &&
          faces[f].normal.dot(points[p]) - faces[f].offset > eps) {
        visible.push_back(f);
      }
    }
    if (visible.empty()) continue;  // inside (or on) the hull
    for (int f : visible) faces[f].alive = false;
    horizon.clear();
    for (int f : visible) {
      for (int k = 0; k < 3; ++k) {
        const int a = faces[f].v[k], b = faces[f].v[(k + 1) % 3];
        const auto across = edge_face.find(EdgeKey(b, a));
        HT_CHECK(across != edge_face.end(), "convex hull: open edge");
        if (faces[across->second].alive) horizon.emplace_back(a, b);
      }
    }
    for (int f : visible) {
      for (int k = 0; k < 3; ++k) {
        const auto e =
            edge_face.find(EdgeKey(faces[f].v[k], faces[f].v[(k + 1) % 3]));
        if (e != edge_face.end() && e->second == f) edge_face.erase(e);
      }
    }
    for (const auto& [a, b] : horizon) add_face(a, b, p);
  }

  HullMesh hull;
  std::vector<int> index(n, -1);
  for (const Face& f : faces) {
    if (!f.alive) continue;
    Eigen::Vector3i t;
    for (int k = 0; k < 3; ++k) {
      int& id = index[f.v[k]];
      if (id < 0) {
        id = int(hull.vertices.size());
        hull.vertices.push_back(points[f.v[k]]);
      }
      t[k] = id;
    }
    hull.triangles.push_back(t);
  }
  return hull;
}

}  // namespace handtrack
