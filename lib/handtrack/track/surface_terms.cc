#include "handtrack/track/surface_terms.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "handtrack/geometry/triangle.h"
#include "handtrack/hand/kinematics.h"
#include "handtrack/image/depth_image.h"
#include "handtrack/util/error.h"

namespace handtrack {
namespace {

// Vertex k of `mesh` skinned by `matrices` (LinearBlendSkin's sum).
Eigen::Vector3d SkinVertex(const HandMesh& mesh,
                           const std::vector<SkinMatrix>& matrices, int k) {
  const Eigen::Vector4f v = mesh.rest_vertices.col(k).homogeneous();
  Eigen::Vector3f out = Eigen::Vector3f::Zero();
  for (int i = 0; i < kMaxInfluences; ++i) {
    const float w = mesh.weights(i, k);
    if (w > 0) out += w * (matrices[size_t(mesh.joints(i, k))] * v);
  }
  return out.cast<double>();
}

std::vector<SkinMatrix> Matrices(const HandModel& model,
                                 const Eigen::VectorXd& pose) {
  return SkinningMatrices(
      model.skeleton, ForwardKinematics(model.skeleton, model.layout(), pose));
}

// Area-weighted vertex normals of the posed vertices (unnormalized).
Eigen::Matrix3Xf VertexNormals(const HandMesh& mesh,
                               const Eigen::Matrix3Xf& posed) {
  Eigen::Matrix3Xf normals = Eigen::Matrix3Xf::Zero(3, posed.cols());
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3f n = (posed.col(t[1]) - posed.col(t[0]))
                                  .cross(posed.col(t[2]) - posed.col(t[0]));
    for (int i = 0; i < 3; ++i) normals.col(t[i]) += n;
  }
  return normals;
}

// Bilinear sample of `image` at (u, v); outside it, the nearest border
// value plus the distance to the border. With `gradient`, also its
// derivatives by u and v.
double SampleDistance(const Image<float>& image, double u, double v,
                      Eigen::Vector2d* gradient = nullptr) {
  const double cu = std::clamp(u, 0.0, double(image.width() - 1));
  const double cv = std::clamp(v, 0.0, double(image.height() - 1));
  const double outside = std::hypot(u - cu, v - cv);
  const int x0 = std::min(int(cu), image.width() - 2);
  const int y0 = std::min(int(cv), image.height() - 2);
  const double fx = cu - x0, fy = cv - y0;
  const double i00 = image(x0, y0), i10 = image(x0 + 1, y0);
  const double i01 = image(x0, y0 + 1), i11 = image(x0 + 1, y0 + 1);
  const double top = (1 - fx) * i00 + fx * i10;
  const double bottom = (1 - fx) * i01 + fx * i11;
  if (gradient != nullptr) {
    // Inside, the interpolation's slopes; along a clamped axis, the
    // distance to the border's.
    *gradient = Eigen::Vector2d::Zero();
    if (cu == u) {
      (*gradient)[0] = (1 - fy) * (i10 - i00) + fy * (i11 - i01);
    } else {
      (*gradient)[0] = (u - cu) / outside;
    }
    if (cv == v) {
      (*gradient)[1] = bottom - top;
    } else {
      (*gradient)[1] = (v - cv) / outside;
    }
  }
  return (1 - fy) * top + fy * bottom + outside;
}

}  // namespace

std::string SurfaceTermOptions::Validate() const {
  if (data_points < 1 || model_points < 0) {
    return "surface terms: data_points must be >= 1 and model_points >= 0";
  }
  if (!(huber > 0)) return "surface terms: huber must be > 0";
  if (!(silhouette_weight >= 0)) {
    return "surface terms: silhouette_weight must be >= 0";
  }
  return "";
}

double HuberResidual(double d, double delta) {
  return d <= delta ? d : std::sqrt(delta * (2 * d - delta));
}

SkinningJacobian DifferentiateSkinning(
    const HandModel& model,
    const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& pose_of,
    const Eigen::VectorXd& x, double step) {
  HT_CHECK(step > 0, "DifferentiateSkinning: step must be > 0");
  const Skeleton& skeleton = model.skeleton;
  const int joints = skeleton.NumJoints();
  std::vector<Eigen::Affine3d> rest_inverse(static_cast<size_t>(joints));
  for (int j = 0; j < joints; ++j) {
    rest_inverse[size_t(j)] =
        skeleton.model_from_joint_rest[size_t(j)].inverse();
  }
  auto matrices = [&](const Eigen::VectorXd& y) {
    const std::vector<Eigen::Affine3d> frames =
        ForwardKinematics(skeleton, model.layout(), pose_of(y));
    std::vector<SkinMatrixD> m(static_cast<size_t>(joints));
    for (size_t j = 0; j < m.size(); ++j) {
      m[j] = (frames[j] * rest_inverse[j]).matrix().topRows<3>();
    }
    return m;
  };
  SkinningJacobian out;
  out.dim = int(x.size());
  out.matrices = matrices(x);
  out.derivatives.resize(size_t(joints));
  for (int k = 0; k < out.dim; ++k) {
    Eigen::VectorXd y = x;
    y[k] = x[k] + step;
    const std::vector<SkinMatrixD> up = matrices(y);
    y[k] = x[k] - step;
    const std::vector<SkinMatrixD> down = matrices(y);
    for (size_t j = 0; j < up.size(); ++j) {
      if (up[j] != down[j]) {
        out.derivatives[j].emplace_back(k, (up[j] - down[j]) / (2 * step));
      }
    }
  }
  return out;
}

Image<float> DistanceToMask(const Image<uint8_t>& inside) {
  const int w = inside.width(), h = inside.height();
  const float far = float(w + h) * 4;
  Image<float> d(w, h, far);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (inside(x, y)) d(x, y) = 0;
    }
  }
  const float diagonal = float(M_SQRT2);
  auto relax = [&](int x, int y, int dx, int dy, float cost) {
    const int nx = x + dx, ny = y + dy;
    if (nx < 0 || ny < 0 || nx >= w || ny >= h) return;
    d(x, y) = std::min(d(x, y), d(nx, ny) + cost);
  };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      relax(x, y, -1, 0, 1);
      relax(x, y, 0, -1, 1);
      relax(x, y, -1, -1, diagonal);
      relax(x, y, 1, -1, diagonal);
    }
  }
  for (int y = h - 1; y >= 0; --y) {
    for (int x = w - 1; x >= 0; --x) {
      relax(x, y, 1, 0, 1);
      relax(x, y, 0, 1, 1);
      relax(x, y, 1, 1, diagonal);
      relax(x, y, -1, 1, diagonal);
    }
  }
  return d;
}

SurfaceTerms::SurfaceTerms(const HandModel& model, const DepthImage& observed,
                           const CameraIntrinsics& camera, float z_bg,
                           const SurfaceTermOptions& options)
    : model_(model), camera_(camera), options_(options) {
  const std::string problem = options.Validate();
  HT_CHECK(problem.empty(), problem);
  HT_CHECK(observed.width() >= 2 && observed.height() >= 2,
           "surface terms: the tile must be at least 2x2");
  HT_CHECK(
      observed.width() == camera.width && observed.height() == camera.height,
      "surface terms: the tile is ", observed.width(), "x", observed.height(),
      ", its camera ", camera.width, "x", camera.height);
  const Eigen::Matrix3Xd all = BackProjectValid(observed, camera, z_bg);
  const long n = all.cols();
  const long keep = std::min<long>(n, options.data_points);
  data_.resize(3, keep);
  // Evenly spread over the pixels in scan order.
  for (long i = 0; i < keep; ++i) data_.col(i) = all.col((i * n) / keep);
  Image<uint8_t> inside(observed.width(), observed.height(), 0);
  for (int y = 0; y < observed.height(); ++y) {
    for (int x = 0; x < observed.width(); ++x) {
      inside(x, y) = observed(x, y) < z_bg;
    }
  }
  distance_ = DistanceToMask(inside);
  // The winding: outward normals give the closed rest mesh a positive
  // volume.
  const Eigen::Matrix3Xf& rest = model.mesh.rest_vertices;
  double volume = 0;
  for (const Eigen::Vector3i& t : model.mesh.triangles) {
    volume += rest.col(t[0]).cast<double>().dot(
        rest.col(t[1]).cast<double>().cross(rest.col(t[2]).cast<double>()));
  }
  outward_ = volume >= 0;
  vertex_triangles_.resize(size_t(model.mesh.NumVertices()));
  for (int t = 0; t < model.mesh.NumTriangles(); ++t) {
    for (int i = 0; i < 3; ++i) {
      vertex_triangles_[size_t(model.mesh.triangles[size_t(t)][i])].push_back(
          t);
    }
  }
}

void SurfaceTerms::Correspond(const Eigen::VectorXd& pose) {
  const HandMesh& mesh = model_.mesh;
  const Eigen::Matrix3Xf posed = LinearBlendSkin(mesh, Matrices(model_, pose));
  const Eigen::Matrix3Xf normals = VertexNormals(mesh, posed);
  const float sign = outward_ ? 1.0f : -1.0f;
  std::vector<int> facing;
  for (int k = 0; k < mesh.NumVertices(); ++k) {
    if (sign * normals.col(k).dot(posed.col(k)) < 0) facing.push_back(k);
  }
  nearest_.assign(size_t(data_.cols()), SurfacePoint());
  if (facing.empty()) {
    for (int k = 0; k < mesh.NumVertices(); ++k) facing.push_back(k);
  }
  Eigen::Matrix3Xf candidates(3, Eigen::Index(facing.size()));
  for (size_t i = 0; i < facing.size(); ++i) {
    candidates.col(Eigen::Index(i)) = posed.col(facing[i]);
  }
  for (Eigen::Index i = 0; i < data_.cols(); ++i) {
    const Eigen::Vector3f p = data_.col(i).cast<float>();
    Eigen::Index best = 0;
    (candidates.colwise() - p).colwise().squaredNorm().minCoeff(&best);
    const int k = facing[size_t(best)];
    SurfacePoint& nearest = nearest_[size_t(i)];
    nearest.vertices.setConstant(k);
    double best_distance = (posed.col(k) - p).squaredNorm();
    for (int t : vertex_triangles_[size_t(k)]) {
      const Eigen::Vector3i& tri = mesh.triangles[size_t(t)];
      const Eigen::Vector3d w = ClosestOnTriangle(
          data_.col(i), posed.col(tri[0]).cast<double>(),
          posed.col(tri[1]).cast<double>(), posed.col(tri[2]).cast<double>());
      const Eigen::Vector3d q = w[0] * posed.col(tri[0]).cast<double>() +
                                w[1] * posed.col(tri[1]).cast<double>() +
                                w[2] * posed.col(tri[2]).cast<double>();
      const double distance = (q - data_.col(i)).squaredNorm();
      if (distance < best_distance) {
        best_distance = distance;
        nearest.vertices = tri;
        nearest.weights = w;
      }
    }
  }
  // The silhouette term's vertices: camera-facing, not the forearm's.
  std::vector<int> hand;
  for (int k : facing) {
    if (mesh.vertex_labels.empty() ||
        mesh.vertex_labels[size_t(k)] != kLabelForearm) {
      hand.push_back(k);
    }
  }
  const long n = long(hand.size());
  const long keep = std::min<long>(n, options_.model_points);
  silhouette_vertices_.resize(size_t(keep));
  for (long i = 0; i < keep; ++i) {
    silhouette_vertices_[size_t(i)] = hand[size_t((i * n) / keep)];
  }
  // Each vertex the residuals need, once.
  std::vector<int> slot(size_t(mesh.NumVertices()), -1);
  used_.clear();
  auto slot_of = [&](int k) {
    if (slot[size_t(k)] < 0) {
      slot[size_t(k)] = int(used_.size());
      used_.push_back(k);
    }
    return slot[size_t(k)];
  };
  for (SurfacePoint& q : nearest_) {
    int any = 0;  // a vertex with weight (zero-weight ones are not read)
    while (any < 2 && q.weights[any] == 0) ++any;
    for (int k = 0; k < 3; ++k) {
      q.vertices[k] = slot_of(q.vertices[q.weights[k] != 0 ? k : any]);
    }
  }
  silhouette_slots_.clear();
  for (int k : silhouette_vertices_) silhouette_slots_.push_back(slot_of(k));
}

Eigen::VectorXd SurfaceTerms::Residuals(const Eigen::VectorXd& pose) const {
  HT_CHECK(nearest_.size() == size_t(data_.cols()),
           "surface terms: Correspond() first");
  const std::vector<SkinMatrix> matrices = Matrices(model_, pose);
  Eigen::Matrix3Xd skinned(3, Eigen::Index(used_.size()));
  for (size_t k = 0; k < used_.size(); ++k) {
    skinned.col(Eigen::Index(k)) = SkinVertex(model_.mesh, matrices, used_[k]);
  }
  Eigen::VectorXd r(NumResiduals());
  const double delta = options_.huber;
  for (Eigen::Index i = 0; i < data_.cols(); ++i) {
    const SurfacePoint& q = nearest_[size_t(i)];
    Eigen::Vector3d e = -data_.col(i);
    for (int k = 0; k < 3; ++k) {
      if (q.weights[k] != 0) e += q.weights[k] * skinned.col(q.vertices[k]);
    }
    const double d = e.norm();
    r.segment<3>(3 * i) =
        d > 0 ? Eigen::Vector3d(e * (HuberResidual(d, delta) / d))
              : Eigen::Vector3d::Zero();
  }
  const double w = options_.silhouette_weight;
  for (size_t s = 0; s < silhouette_slots_.size(); ++s) {
    const Eigen::Vector3d v = skinned.col(silhouette_slots_[s]);
    double d = 0;
    if (v.z() > 1e-6) {
      const Eigen::Vector2d uv = camera_.Project(v);
      d = SampleDistance(distance_, uv.x(), uv.y()) * v.z() / camera_.fx;
    }
    r[3 * data_.cols() + Eigen::Index(s)] = w * HuberResidual(d, delta);
  }
  return r;
}

Eigen::MatrixXd SurfaceTerms::Jacobian(const SkinningJacobian& skinning) const {
  HT_CHECK(nearest_.size() == size_t(data_.cols()),
           "surface terms: Correspond() first");
  const HandMesh& mesh = model_.mesh;
  HT_CHECK(skinning.matrices.size() == size_t(model_.skeleton.NumJoints()) &&
               skinning.derivatives.size() == skinning.matrices.size(),
           "surface terms: the skinning Jacobian has ",
           skinning.matrices.size(), " joints, the hand ",
           model_.skeleton.NumJoints());
  const int dim = skinning.dim;
  // Each used vertex and its derivatives (3 rows per slot).
  const Eigen::Index slots = Eigen::Index(used_.size());
  using RowMajor =
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  Eigen::Matrix3Xd skinned = Eigen::Matrix3Xd::Zero(3, slots);
  // Row-major: a slot's 3 x dim block is contiguous.
  RowMajor moved = RowMajor::Zero(3 * slots, dim);
  for (Eigen::Index k = 0; k < slots; ++k) {
    const int vertex = used_[size_t(k)];
    const Eigen::Vector4d rest =
        mesh.rest_vertices.col(vertex).cast<double>().homogeneous();
    for (int i = 0; i < kMaxInfluences; ++i) {
      const double w = mesh.weights(i, vertex);
      if (!(w > 0)) continue;
      const size_t j = size_t(mesh.joints(i, vertex));
      skinned.col(k) += w * (skinning.matrices[j] * rest);
      for (const auto& [c, d] : skinning.derivatives[j]) {
        moved.block<3, 1>(3 * k, c) += w * (d * rest);
      }
    }
  }
  RowMajor jacobian = RowMajor::Zero(NumResiduals(), dim);
  const double delta = options_.huber;
  RowMajor de(3, dim);
  for (Eigen::Index i = 0; i < data_.cols(); ++i) {
    const SurfacePoint& q = nearest_[size_t(i)];
    Eigen::Vector3d e = -data_.col(i);
    de.setZero();
    for (int k = 0; k < 3; ++k) {
      if (q.weights[k] == 0) continue;
      e += q.weights[k] * skinned.col(q.vertices[k]);
      de += q.weights[k] * moved.middleRows<3>(3 * q.vertices[k]);
    }
    const double d = e.norm();
    if (d <= delta) {
      jacobian.middleRows<3>(3 * i) = de;  // r = e
    } else {
      // r = s(d) e with s = h(d) / d: dr = s de + s'(d) e e' de / d.
      const double h = HuberResidual(d, delta);
      const double s = h / d;
      const double ds = (delta / h * d - h) / (d * d);
      const Eigen::Matrix3d dr =
          s * Eigen::Matrix3d::Identity() + (ds / d) * e * e.transpose();
      jacobian.middleRows<3>(3 * i) = dr * de;
    }
  }
  const double w = options_.silhouette_weight;
  for (size_t s = 0; s < silhouette_slots_.size(); ++s) {
    const int slot = silhouette_slots_[s];
    const Eigen::Vector3d v = skinned.col(slot);
    if (!(v.z() > 1e-6)) continue;  // the residual is 0 there
    const Eigen::Vector2d uv = camera_.Project(v);
    Eigen::Vector2d slope;
    const double sampled = SampleDistance(distance_, uv.x(), uv.y(), &slope);
    const double z = v.z();
    // g = D(u, v) z / fx, with u = fx x / z + cx and v = fy y / z + cy.
    const double g = sampled * z / camera_.fx;
    Eigen::RowVector3d dg;
    dg << slope[0] * camera_.fx / z, slope[1] * camera_.fy / z,
        -(slope[0] * camera_.fx * v.x() + slope[1] * camera_.fy * v.y()) /
            (z * z);
    dg *= z / camera_.fx;
    dg[2] += sampled / camera_.fx;
    const double huber = g <= delta ? 1.0 : delta / HuberResidual(g, delta);
    jacobian.row(3 * data_.cols() + Eigen::Index(s)) =
        (w * huber) * dg * moved.middleRows<3>(3 * slot);
  }
  return Eigen::MatrixXd(jacobian);
}

}  // namespace handtrack
