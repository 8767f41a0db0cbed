#include "handtrack/mesh/sphere_mesh_hand.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "handtrack/geometry/convex_hull.h"
#include "handtrack/geometry/rotation.h"
#include "handtrack/util/error.h"

namespace handtrack {

namespace {

// Per digit (thumb, index, middle, ring, little): Buchholz et al. (1992)
// segment lengths as fractions of hand length, metacarpal first. The
// fingers' first joint in HandJointDefs() is the MCP, so their metacarpal
// places the MCP; the thumb's first joint is its CMC.
constexpr double kMetacarpal[5] = {0.251, 0.374, 0.373, 0.336, 0.295};
constexpr double kPhalanges[5][3] = {{0.196, 0.158, 0.0},
                                     {0.265, 0.143, 0.097},
                                     {0.277, 0.170, 0.108},
                                     {0.259, 0.165, 0.107},
                                     {0.206, 0.117, 0.093}};
// Finger CMC positions (x in hand breadths, y in hand lengths) and MCP x
// (hand breadths); MCP z (metres at the reference breadth, dorsal < 0):
// the transverse arch.
constexpr double kCmcX[5] = {0.26, 0.16, 0.05, -0.06, -0.16};
constexpr double kCmcY[5] = {0.10, 0.06, 0.065, 0.06, 0.05};
constexpr double kMcpX[5] = {0.0, 0.34, 0.11, -0.11, -0.32};
constexpr double kMcpZ[5] = {0.0, -0.001, -0.004, -0.003, 0.0};
// Radii (metres at the reference breadth) at the digit's first joint, the
// next two and the tip.
constexpr double kRadii[5][4] = {{0.0160, 0.0115, 0.0100, 0.0085},
                                 {0.0100, 0.0090, 0.0078, 0.0068},
                                 {0.0102, 0.0092, 0.0080, 0.0070},
                                 {0.0096, 0.0086, 0.0075, 0.0066},
                                 {0.0086, 0.0077, 0.0068, 0.0060}};
constexpr double kReferenceBreadth = 0.085;

struct Sphere {
  Eigen::Vector3d centre;
  double radius;
};

// Points on a sphere (Fibonacci lattice), more on larger spheres.
void SamplePoints(const Sphere& s, int points_per_cm,
                  std::vector<Eigen::Vector3d>* out) {
  const double area_ratio = (s.radius / 0.01) * (s.radius / 0.01);
  const int n = std::clamp(int(points_per_cm * area_ratio), 24, 2000);
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n, r = std::sqrt(1.0 - z * z);
    out->push_back(s.centre +
                   s.radius * Eigen::Vector3d(r * std::cos(golden * i),
                                              r * std::sin(golden * i), z));
  }
}

class MeshAssembler {
 public:
  explicit MeshAssembler(int points_per_cm) : points_per_cm_(points_per_cm) {}

  // The hull of `spheres`, skinned rigidly to `joint`, labelled `label`.
  void AddPart(const std::vector<Sphere>& spheres, int joint, int label) {
    std::vector<Eigen::Vector3d> points;
    for (const Sphere& s : spheres) SamplePoints(s, points_per_cm_, &points);
    const HullMesh hull = ConvexHull(points);
    const int first = int(vertices_.size());
    for (const auto& v : hull.vertices) {
      vertices_.push_back(v);
      joints_.push_back(joint);
      labels_.push_back(uint8_t(label));
    }
    for (const auto& t : hull.triangles) {
      triangles_.push_back(t + Eigen::Vector3i::Constant(first));
    }
  }

  HandMesh Mesh() const {
    HandMesh mesh;
    const int m = int(vertices_.size());
    mesh.rest_vertices.resize(3, m);
    mesh.joints.setZero(kMaxInfluences, m);
    mesh.weights.setZero(kMaxInfluences, m);
    for (int v = 0; v < m; ++v) {
      mesh.rest_vertices.col(v) = vertices_[v].cast<float>();
      mesh.joints(0, v) = joints_[v];
      mesh.weights(0, v) = 1.0f;
    }
    mesh.triangles = triangles_;
    mesh.vertex_labels = labels_;
    mesh.ComputeTriangleLabels();
    return mesh;
  }

 private:
  int points_per_cm_;
  std::vector<Eigen::Vector3d> vertices_;
  std::vector<int> joints_;
  std::vector<uint8_t> labels_;
  std::vector<Eigen::Vector3i> triangles_;
};

}  // namespace

std::string SphereMeshHandParams::Validate() const {
  if (!(hand_length >= 0.10 && hand_length <= 0.25)) {
    return StrCat("hand_length must be in [0.10, 0.25] m, got ", hand_length);
  }
  if (!(hand_breadth >= 0.04 && hand_breadth <= 0.12)) {
    return StrCat("hand_breadth must be in [0.04, 0.12] m, got ", hand_breadth);
  }
  if (!(radius_scale >= 0.5 && radius_scale <= 2.0)) {
    return StrCat("radius_scale must be in [0.5, 2], got ", radius_scale);
  }
  if (sphere_points < 16 || sphere_points > 2000) {
    return StrCat("sphere_points must be in [16, 2000], got ", sphere_points);
  }
  return "";
}

HandModel BuildSphereMeshHand(const SphereMeshHandParams& p) {
  const std::string problem = p.Validate();
  HT_CHECK(problem.empty(), "sphere-mesh hand '", p.name, "': ", problem);
  const double hl = p.hand_length, hb = p.hand_breadth;
  const double rs = p.radius_scale * hb / kReferenceBreadth;

  HandModel model;
  model.name = p.name;
  Skeleton& sk = model.skeleton;
  sk.joints = HandJointDefs();
  sk.model_from_joint_rest.assign(sk.joints.size(),
                                  Eigen::Isometry3d::Identity());
  // Per digit: the first joint's frame, then straight along its y axis.
  std::array<std::array<int, 4>, 5> joint_of{};
  for (int j = 0; j < sk.NumJoints(); ++j) {
    const JointDef& def = sk.joints[j];
    if (def.digit < 0) continue;
    const int d = def.digit;
    joint_of[d][def.segment] = j;
    Eigen::Isometry3d frame = Eigen::Isometry3d::Identity();
    if (def.segment == 0 && d == 0) {
      // Thumb CMC: palmar of the index CMC, turned toward the palm and
      // pronated (flexion, abduction, twist in degrees).
      frame.translation() = Eigen::Vector3d(kCmcX[0] * hb, kCmcY[0] * hl,
                                            0.012 * hb / kReferenceBreadth);
      frame.linear() =
          JointRotation(20 * M_PI / 180, -38 * M_PI / 180, -65 * M_PI / 180);
    } else if (def.segment == 0) {
      // Finger MCP: the metacarpal from the CMC; the finger points along
      // half the metacarpal's fan angle.
      const Eigen::Vector2d cmc(kCmcX[d] * hb, kCmcY[d] * hl);
      const double length = kMetacarpal[d] * hl;
      const double dx = kMcpX[d] * hb - cmc.x();
      const double dy = std::sqrt(length * length - dx * dx);
      frame.translation() = Eigen::Vector3d(cmc.x() + dx, cmc.y() + dy,
                                            kMcpZ[d] * hb / kReferenceBreadth);
      frame.linear() = JointRotation(0, -0.5 * std::atan2(dx, dy), 0);
    } else {
      const Eigen::Isometry3d& parent = sk.model_from_joint_rest[def.parent];
      const double length =
          d == 0 ? (def.segment == 1 ? kMetacarpal[0]
                                     : kPhalanges[0][def.segment - 2])
                 : kPhalanges[d][def.segment - 1];
      frame.linear() = parent.linear();
      frame.translation() =
          parent.translation() + parent.linear().col(1) * length * hl;
    }
    sk.model_from_joint_rest[j] = frame;
  }
  sk.Validate();

  MeshAssembler mesh(p.sphere_points);
  auto joint_sphere = [&](int d, int s) {
    const Eigen::Isometry3d& f = sk.model_from_joint_rest[joint_of[d][s]];
    const double r = kRadii[d][s] * rs;
    // The tip sphere sits inside the tip, so the skin ends at the tip
    // keypoint.
    Eigen::Vector3d c = f.translation();
    if (s == 3) c -= f.linear().col(1) * r;
    return Sphere{c, r};
  };
  for (int d = 0; d < 5; ++d) {
    for (int s = 0; s < 3; ++s) {
      const int j = joint_of[d][s];
      mesh.AddPart({joint_sphere(d, s), joint_sphere(d, s + 1)}, j,
                   sk.joints[j].part_label);
    }
  }
  // Palm: the wrist and the four knuckles; thenar web: thumb CMC, index
  // knuckle and the wrist's radial side.
  const int wrist = FindJoint("wrist"), forearm = FindJoint("forearm");
  const Sphere wrist_radial{Eigen::Vector3d(0.19 * hb, 0, 0), 0.0150 * rs};
  const Sphere wrist_ulnar{Eigen::Vector3d(-0.19 * hb, 0, 0), 0.0150 * rs};
  std::vector<Sphere> palm = {wrist_radial, wrist_ulnar};
  for (int d = 1; d < 5; ++d) {
    Sphere knuckle = joint_sphere(d, 0);
    knuckle.radius += 0.001 * rs;
    palm.push_back(knuckle);
  }
  mesh.AddPart(palm, wrist, kLabelPalm);
  Sphere thumb_base = joint_sphere(0, 0);
  thumb_base.radius *= 0.9;
  mesh.AddPart({thumb_base, palm[2], wrist_radial}, wrist, kLabelPalm);
  // Forearm: wrist to elbow, 1.45 hand lengths (an adult's 0.26-0.28 m),
  // widening to 0.08 x 0.056 m at the reference breadth. (At 1.2 hand lengths
  // its rounded end, fully in view, drew the RoI away from a curled hand.)
  const double far = -1.45 * hl;
  mesh.AddPart({{Eigen::Vector3d(0.17 * hb, -0.005, 0), 0.0150 * rs},
                {Eigen::Vector3d(-0.17 * hb, -0.005, 0), 0.0150 * rs},
                {Eigen::Vector3d(0.12 * hb, far, 0), 0.0280 * rs},
                {Eigen::Vector3d(-0.12 * hb, far, 0), 0.0280 * rs}},
               forearm, kLabelForearm);
  model.mesh = mesh.Mesh();
  model.Validate(p.name);
  return model;
}

}  // namespace handtrack
