#include "handtrack/mesh/mesh_builder.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <mutex>
#include <numeric>

#include "handtrack/hand/mesh_simplify.h"
#include "handtrack/util/error.h"
#include "handtrack/util/parallel.h"

namespace handtrack {
namespace {

using Eigen::Vector3d;

// Tapered capsule ("round cone") from a (radius ra) to b (radius rb), with
// an optional anisotropic squash of x (for the flat forearm).
struct Capsule {
  Vector3d a, b;
  double ra = 0.0, rb = 0.0;
  double x_squash = 1.0;  // x is multiplied by this before evaluation
  int joint = 0;
  int label = 0;
  int group = 0;  // 0 = palm, 1 = forearm, 2 + d = digit d

  double Distance(Vector3d p) const {
    p.x() *= x_squash;
    // Signed distance to a round cone (exact for x_squash == 1).
    const Vector3d ba = b - a;
    const double l2 = ba.squaredNorm();
    const double rr = ra - rb;
    const double a2 = l2 - rr * rr;
    const double il2 = 1.0 / l2;
    const Vector3d pa = p - a;
    const double y = pa.dot(ba);
    const double z = y - l2;
    const double x2 = (pa * l2 - ba * y).squaredNorm();
    const double y2 = y * y * l2;
    const double z2 = z * z * l2;
    const double k = (rr > 0 ? 1.0 : (rr < 0 ? -1.0 : 0.0)) * rr * rr * x2;
    const double sz = z > 0 ? 1.0 : (z < 0 ? -1.0 : 0.0);
    const double sy = y > 0 ? 1.0 : (y < 0 ? -1.0 : 0.0);
    if (sz * a2 * z2 > k) return std::sqrt(x2 + z2) * il2 - rb;
    if (sy * a2 * y2 < k) return std::sqrt(x2 + y2) * il2 - ra;
    return (std::sqrt(x2 * a2 * il2) + y * rr) * il2 - ra;
  }
  void Extend(Eigen::AlignedBox3d* box) const {
    const double r = std::max(ra, rb) / std::min(1.0, x_squash);
    box->extend(a + Vector3d::Constant(r));
    box->extend(a - Vector3d::Constant(r));
    box->extend(b + Vector3d::Constant(r));
    box->extend(b - Vector3d::Constant(r));
  }
};

double SmoothMin(double a, double b, double k) {
  if (k <= 0) return std::min(a, b);
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k * 0.25;
}

struct ImplicitHand {
  std::vector<Capsule> capsules;
  double blend_palm = 0, blend_digit = 0, blend_forearm = 0;
  static constexpr double kBlendWithinDigit = 0.002;

  double Distance(const Vector3d& p) const {
    double palm = 1e9, forearm = 1e9;
    double digit[5] = {1e9, 1e9, 1e9, 1e9, 1e9};
    for (const Capsule& c : capsules) {
      const double d = c.Distance(p);
      if (c.group == 0) {
        palm = SmoothMin(palm, d, blend_palm);
      } else if (c.group == 1) {
        forearm = std::min(forearm, d);
      } else {
        double& g = digit[c.group - 2];
        g = SmoothMin(g, d, kBlendWithinDigit);
      }
    }
    double result = palm;
    for (double d : digit) result = SmoothMin(result, d, blend_digit);
    return SmoothMin(result, forearm, blend_forearm);
  }
};

ImplicitHand MakeImplicitHand(const HandShape& shape,
                              const Skeleton& skeleton) {
  ImplicitHand hand;
  hand.blend_palm = shape.blend_palm;
  hand.blend_digit = shape.blend_digit;
  hand.blend_forearm = shape.blend_forearm;
  const int wrist = FindJoint("wrist");
  const int forearm = FindJoint("forearm");
  const double half_wrist_t = 0.5 * shape.palm_thickness_wrist;
  const double half_knuckle_t = 0.5 * shape.palm_thickness_knuckles;

  // Forearm: flattened tapered capsule from just above the wrist to its end.
  {
    Capsule c;
    const double r_near = 0.5 * shape.forearm_thickness_wrist;
    const double r_far = 0.5 * shape.forearm_thickness_far;
    const double squash =
        0.5 * (shape.forearm_thickness_wrist / shape.forearm_width_wrist +
               shape.forearm_thickness_far / shape.forearm_width_far);
    c.a = Vector3d(0, -0.3 * r_near, 0);
    c.b = Vector3d(0, -shape.forearm_length + r_far, 0);
    c.ra = r_near;
    c.rb = r_far;
    c.x_squash = squash;
    c.joint = forearm;
    c.label = kLabelForearm;
    c.group = 1;
    hand.capsules.push_back(c);
  }
  // Wrist: a capsule across the carpus.
  {
    Capsule c;
    const double half = 0.5 * shape.wrist_width - half_wrist_t;
    c.a = Vector3d(-std::max(half, 0.0), 0.25 * half_wrist_t, 0);
    c.b = Vector3d(std::max(half, 0.0), 0.25 * half_wrist_t, 0);
    c.ra = c.rb = half_wrist_t;
    c.joint = wrist;
    c.label = kLabelPalm;
    c.group = 0;
    hand.capsules.push_back(c);
  }
  for (int j = 0; j < skeleton.NumJoints(); ++j) {
    const JointDef& def = skeleton.joints[j];
    if (def.digit < 0 || def.segment > 2) continue;
    const DigitShape& digit = shape.digits[def.digit];
    const Vector3d a = skeleton.RestPosition(j);
    const int child = j + 1;  // digit joints are consecutive
    const Vector3d b = skeleton.RestPosition(child);
    Capsule seg;
    seg.a = a;
    seg.b = b;
    seg.ra = digit.radii[def.segment];
    seg.rb = digit.radii[def.segment + 1];
    seg.joint = j;
    seg.label = def.part_label;
    seg.group = 2 + def.digit;
    hand.capsules.push_back(seg);
    if (def.segment == 0 && def.digit > 0) {
      // Metacarpal: from the carpus to the knuckle, inside the palm.
      Capsule meta;
      meta.a = Vector3d(0.55 * a.x(), 0.3 * half_wrist_t, 0);
      meta.b = a;
      meta.ra = half_wrist_t;
      meta.rb = half_knuckle_t;
      meta.joint = wrist;
      meta.label = kLabelPalm;
      meta.group = 0;
      hand.capsules.push_back(meta);
    }
  }
  return hand;
}

// Samples the implicit surface into a narrow-band level set, evaluating the
// full field only where a coarse pass says the surface may be near.
openvdb::FloatGrid::Ptr SampleLevelSet(const ImplicitHand& hand,
                                       const MeshBuildOptions& options,
                                       long* num_voxels) {
  Eigen::AlignedBox3d box;
  for (const Capsule& c : hand.capsules) c.Extend(&box);
  const double v = options.voxel_size;
  const double band = options.band_voxels * v;
  const int coarse = 4;  // fine voxels per coarse cell edge
  const double cell = coarse * v;
  const Eigen::Vector3i lo =
      ((box.min().array() - band - cell) / v).floor().cast<int>();
  const Eigen::Vector3i hi =
      ((box.max().array() + band + cell) / v).ceil().cast<int>();
  const Eigen::Vector3i cells = (hi - lo) / coarse + Eigen::Vector3i::Ones();
  // The field is at most ~1.5-Lipschitz (squashed forearm); a coarse cell is
  // skipped when its centre is farther than its half-diagonal plus the band.
  const double reach = 1.5 * (0.5 * std::sqrt(3.0) * cell + band);

  struct Sample {
    openvdb::Coord ijk;
    float value;
  };
  const int threads = NumThreads(options.num_threads);
  std::vector<std::vector<Sample>> per_thread(threads);
  const long num_cells_yz = long(cells.y()) * cells.z();
  ParallelFor(0, cells.x(), options.num_threads, [&](long cx, int t) {
    auto& out = per_thread[t];
    for (long cyz = 0; cyz < num_cells_yz; ++cyz) {
      const int cy = static_cast<int>(cyz / cells.z());
      const int cz = static_cast<int>(cyz % cells.z());
      const Eigen::Vector3i base =
          lo + coarse * Eigen::Vector3i(int(cx), cy, cz);
      const Vector3d centre =
          (base.cast<double>() + Vector3d::Constant(0.5 * (coarse - 1))) * v;
      if (std::abs(hand.Distance(centre)) > reach) continue;
      for (int i = 0; i < coarse; ++i)
        for (int j = 0; j < coarse; ++j)
          for (int k = 0; k < coarse; ++k) {
            const Eigen::Vector3i ijk = base + Eigen::Vector3i(i, j, k);
            const double d = hand.Distance(ijk.cast<double>() * v);
            if (std::abs(d) < band) {
              out.push_back({openvdb::Coord(ijk.x(), ijk.y(), ijk.z()),
                             static_cast<float>(d)});
            }
          }
    }
  });
  auto grid = openvdb::FloatGrid::create(static_cast<float>(band));
  grid->setTransform(openvdb::math::Transform::createLinearTransform(v));
  grid->setGridClass(openvdb::GRID_LEVEL_SET);
  auto accessor = grid->getAccessor();
  long count = 0;
  for (const auto& samples : per_thread) {
    for (const Sample& s : samples) accessor.setValue(s.ijk, s.value);
    count += static_cast<long>(samples.size());
  }
  openvdb::tools::signedFloodFill(grid->tree());
  *num_voxels = count;
  return grid;
}

}  // namespace

std::string MeshBuildOptions::Validate() const {
  // Finer than 0.1 mm only costs memory; coarser than 1 cm loses fingers.
  if (!(voxel_size >= 1e-4 && voxel_size <= 0.01)) {
    return StrCat("voxel_size must be in [0.0001, 0.01] m, got ", voxel_size);
  }
  if (!(adaptivity >= 0 && adaptivity <= 1))
    return "adaptivity must be in [0, 1]";
  if (target_triangles < 0) return "target_triangles must be >= 0";
  if (band_voxels < 2) return "band_voxels must be at least 2";
  if (!(weight_falloff > 0)) return "weight_falloff must be positive";
  if (num_threads < 0) return "num_threads must be >= 0";
  return "";
}

std::string MeshBuildSummary::BriefReport() const {
  return StrCat(num_vertices, " vertices, ", num_triangles, " triangles, ",
                num_voxels, " voxels, ", seconds, " s");
}

HandModel BuildHandModel(const HandShape& shape_in,
                         const MeshBuildOptions& options,
                         MeshBuildSummary* summary) {
  const auto start = std::chrono::steady_clock::now();
  const std::string problem = options.Validate();
  HT_CHECK(problem.empty(), "mesh build options: ", problem);
  HandModel model;
  model.name = shape_in.name;
  model.skeleton = BuildSkeleton(shape_in);
  const HandShape shape = shape_in.Scaled();
  const ImplicitHand hand = MakeImplicitHand(shape, model.skeleton);

  openvdb::initialize();
  long num_voxels = 0;
  const openvdb::FloatGrid::Ptr grid =
      SampleLevelSet(hand, options, &num_voxels);
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> tris;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(*grid, points, tris, quads, 0.0,
                               options.adaptivity, true);
  HT_CHECK(!points.empty(), "hand shape '", shape.name,
           "': polygonization produced no surface");

  HandMesh& mesh = model.mesh;
  mesh.rest_vertices.resize(3, static_cast<long>(points.size()));
  for (size_t i = 0; i < points.size(); ++i) {
    mesh.rest_vertices.col(i) << points[i][0], points[i][1], points[i][2];
  }
  mesh.triangles.reserve(tris.size() + 2 * quads.size());
  for (const auto& t : tris) {
    mesh.triangles.emplace_back(int(t[0]), int(t[1]), int(t[2]));
  }
  for (const auto& q : quads) {
    // Split along the shorter diagonal.
    const auto p = [&](unsigned i) {
      return mesh.rest_vertices.col(i).cast<double>();
    };
    if ((p(q[0]) - p(q[2])).squaredNorm() <=
        (p(q[1]) - p(q[3])).squaredNorm()) {
      mesh.triangles.emplace_back(int(q[0]), int(q[1]), int(q[2]));
      mesh.triangles.emplace_back(int(q[0]), int(q[2]), int(q[3]));
    } else {
      mesh.triangles.emplace_back(int(q[0]), int(q[1]), int(q[3]));
      mesh.triangles.emplace_back(int(q[1]), int(q[2]), int(q[3]));
    }
  }
  if (SignedVolume(mesh) < 0) {
    for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
  }
  if (options.target_triangles > 0 &&
      mesh.NumTriangles() > options.target_triangles) {
    mesh = SimplifyMesh(mesh, options.target_triangles);
  }

  // Skin weights and labels from the distance to each joint's primitives.
  const int m = mesh.NumVertices();
  const int num_joints = model.skeleton.NumJoints();
  mesh.joints.setZero(kMaxInfluences, m);
  mesh.weights.setZero(kMaxInfluences, m);
  mesh.vertex_labels.assign(m, kLabelBackground);
  ParallelFor(
      0, m, options.num_threads,
      [&](long v, int) {
        const Vector3d p = mesh.rest_vertices.col(v).cast<double>();
        std::vector<double> dist(num_joints, 1e9);
        double best = 1e9;
        int best_label = kLabelPalm;
        for (const Capsule& c : hand.capsules) {
          const double d = c.Distance(p);
          dist[c.joint] = std::min(dist[c.joint], d);
          if (d < best) {
            best = d;
            best_label = c.label;
          }
        }
        std::vector<int> order(num_joints);
        std::iota(order.begin(), order.end(), 0);
        std::stable_sort(order.begin(), order.end(),
                         [&](int a, int b) { return dist[a] < dist[b]; });
        double sum = 0.0;
        double w[kMaxInfluences] = {};
        for (int k = 0; k < kMaxInfluences; ++k) {
          w[k] = std::exp(-(dist[order[k]] - best) / options.weight_falloff);
          if (w[k] < 1e-3) w[k] = 0.0;
          sum += w[k];
        }
        for (int k = 0; k < kMaxInfluences; ++k) {
          mesh.joints(k, v) = w[k] > 0 ? order[k] : 0;
          mesh.weights(k, v) = static_cast<float>(w[k] / sum);
        }
        mesh.vertex_labels[v] = static_cast<uint8_t>(best_label);
      },
      256);
  mesh.ComputeTriangleLabels();
  model.Validate("hand shape '" + shape.name + "'");

  if (summary) {
    summary->num_vertices = mesh.NumVertices();
    summary->num_triangles = mesh.NumTriangles();
    summary->num_voxels = num_voxels;
    summary->seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
            .count();
  }
  return model;
}

}  // namespace handtrack
