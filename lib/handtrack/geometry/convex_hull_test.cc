#include "handtrack/geometry/convex_hull.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <map>

#include "handtrack/util/random.h"

namespace handtrack {
namespace {

double Volume(const HullMesh& h) {
  double v = 0;
  for (const auto& t : h.triangles) {
    v += h.vertices[t[0]].dot(h.vertices[t[1]].cross(h.vertices[t[2]])) / 6;
  }
  return v;
}

// Every directed edge once, and its reverse once: closed and oriented.
bool ClosedAndOriented(const HullMesh& h) {
  std::map<std::pair<int, int>, int> edges;
  for (const auto& t : h.triangles) {
    for (int k = 0; k < 3; ++k) ++edges[{t[k], t[(k + 1) % 3]}];
  }
  for (const auto& [e, count] : edges) {
    if (count != 1 || edges.count({e.second, e.first}) == 0) return false;
  }
  return true;
}

TEST(ConvexHull, CubeWithPointsOnItsFacesAndInside) {
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 8; ++i) {
    points.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  }
  Rng rng(3);
  for (int i = 0; i < 50; ++i) {  // inside, and on the faces
    Eigen::Vector3d p(rng.Uniform(0, 1), rng.Uniform(0, 1), rng.Uniform(0, 1));
    points.push_back(p);
    p[i % 3] = double(i % 2);
    points.push_back(p);
  }
  const HullMesh h = ConvexHull(points);
  EXPECT_EQ(h.vertices.size(), 8u);
  EXPECT_EQ(h.triangles.size(), 12u);
  EXPECT_NEAR(Volume(h), 1.0, 1e-12);
  EXPECT_TRUE(ClosedAndOriented(h));
}

TEST(ConvexHull, SpherePointsContainEveryInputPoint) {
  std::vector<Eigen::Vector3d> points;
  const int n = 400;
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {  // Fibonacci sphere of radius 2 at (1,2,3)
    const double z = 1.0 - 2.0 * (i + 0.5) / n, r = std::sqrt(1 - z * z);
    points.push_back(Eigen::Vector3d(1, 2, 3) +
                     2.0 * Eigen::Vector3d(r * std::cos(golden * i),
                                           r * std::sin(golden * i), z));
  }
  Rng rng(4);
  for (int i = 0; i < 100; ++i) {
    points.push_back(Eigen::Vector3d(1, 2, 3) +
                     Eigen::Vector3d(rng.Uniform(-1, 1), rng.Uniform(-1, 1),
                                     rng.Uniform(-1, 1)));
  }
  const HullMesh h = ConvexHull(points);
  EXPECT_EQ(h.vertices.size(), size_t(n));           // interior points dropped
  EXPECT_EQ(h.triangles.size(), size_t(2 * n - 4));  // Euler, all on hull
  EXPECT_TRUE(ClosedAndOriented(h));
  const double sphere = 4.0 / 3.0 * M_PI * 8.0;
  EXPECT_GT(Volume(h), 0.97 * sphere);
  EXPECT_LT(Volume(h), sphere);
  for (const auto& t : h.triangles) {
    const Eigen::Vector3d nrm = (h.vertices[t[1]] - h.vertices[t[0]])
                                    .cross(h.vertices[t[2]] - h.vertices[t[0]])
                                    .normalized();
    for (const auto& p : points) {
      ASSERT_LE(nrm.dot(p - h.vertices[t[0]]), 1e-9);
    }
  }
}

TEST(ConvexHull, RejectsFlatInput) {
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 10; ++i) points.emplace_back(i, i * i, 0.0);
  EXPECT_THROW(ConvexHull(points), std::exception);
  EXPECT_THROW(ConvexHull({Eigen::Vector3d::Zero()}), std::exception);
}

}  // namespace
}  // namespace handtrack
