#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "handtrack/geometry/camera.h"
#include "handtrack/hand/hand_model.h"
#include "handtrack/image/image.h"

namespace handtrack {

// ICP-style data terms of a posed hand against a depth tile, for the
// refinement after the swarm (FitterOptions::refine = kIcp, issue 16;
// docs/fitter.md). They follow htrack (Tagliasacchi et al. 2015): the
// golden energy's truncated depth differences say nothing about a finger
// that misses its data entirely, while these pull every observed point
// towards the nearest model surface and every model point into the
// observed silhouette, so their basin is as wide as the distances.
struct SurfaceTermOptions {
  // Observed points used (the tile's hand pixels, subsampled evenly).
  int data_points = 256;
  // Camera-facing model vertices in the silhouette term (subsampled evenly;
  // the forearm's are left out: the RoI cuts the arm's data at r2).
  int model_points = 256;
  // Residuals are Huber-weighted: beyond this distance (metres) their cost
  // grows linearly, so that stray data does not dominate.
  double huber = 0.01;
  // Multiplies the silhouette term's residuals (the data term's are 1).
  double silhouette_weight = 1.0;

  std::string Validate() const;

  template <typename Self, typename Visitor>
  static void Fields(Self& self, Visitor& v) {
    v("data_points", self.data_points);
    v("model_points", self.model_points);
    v("huber", self.huber);
    v("silhouette_weight", self.silhouette_weight);
  }
};

// The Huber residual of a distance d >= 0 with threshold delta: r with
// r^2 / 2 = d^2 / 2 for d <= delta, delta (d - delta / 2) beyond.
double HuberResidual(double d, double delta);

// The Euclidean-ish (chamfer 1, sqrt 2) distance in pixels from every pixel
// to the nearest pixel where `inside` is true (0 there); a large value
// everywhere when none is.
Image<float> DistanceToMask(const Image<uint8_t>& inside);

// A joint's skinning matrix (as SkinMatrix), in double.
using SkinMatrixD = Eigen::Matrix<double, 3, 4>;

// The skinning matrices of a pose and their derivatives with respect to
// coordinates x of it (the pose being pose_of(x): for the refinement, its
// translation, rotation increment and joint angles).
struct SkinningJacobian {
  int dim = 0;                        // coordinates
  std::vector<SkinMatrixD> matrices;  // M_j at x, per joint
  // Per joint j: (k, dM_j / dx_k) for every coordinate k that moves it.
  std::vector<std::vector<std::pair<int, SkinMatrixD>>> derivatives;
};

// The derivatives by central differences (`step`) of the forward
// kinematics alone: 2 x dim kinematic chains of 20-odd joints, nothing
// skinned or rendered. A joint that a coordinate does not move (its
// matrices at x +- step are bit-identical: another digit's angle) gets no
// entry, so the chain rule skips it.
SkinningJacobian DifferentiateSkinning(
    const HandModel& model,
    const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& pose_of,
    const Eigen::VectorXd& x, double step = 1e-6);

class SurfaceTerms {
 public:
  // `observed`: the RoI tile (pixels < z_bg are data); `camera`: the
  // tile's own intrinsics (RenderView::OutputCamera()).
  SurfaceTerms(const HandModel& model, const DepthImage& observed,
               const CameraIntrinsics& camera, float z_bg,
               const SurfaceTermOptions& options);

  // Fixes the correspondences at `pose`: each data point's nearest point
  // on the camera-facing surface (on the triangles around its nearest
  // camera-facing vertex; kept as barycentric coordinates, so it moves
  // with the skin), and the camera-facing vertices of the silhouette
  // term. Call again to re-associate (the ICP loop).
  void Correspond(const Eigen::VectorXd& pose);

  int NumDataPoints() const { return int(data_.cols()); }
  int NumModelPoints() const { return int(silhouette_vertices_.size()); }
  // 3 per data point (point-to-point, Huber-scaled), then one per model
  // point (its projection's distance to the observed silhouette, in
  // metres at its depth, weighted and Huber-scaled).
  int NumResiduals() const { return 3 * NumDataPoints() + NumModelPoints(); }
  Eigen::VectorXd Residuals(const Eigen::VectorXd& pose) const;
  // Their Jacobian (NumResiduals() x skinning.dim) at the pose whose
  // skinning matrices and derivatives `skinning` holds, by the chain rule
  // through the skinning, the barycentric surface points, the Huber
  // scaling, the projection and the distance transform's bilinear
  // interpolation (piecewise smooth: one-sided at pixel and threshold
  // boundaries).
  Eigen::MatrixXd Jacobian(const SkinningJacobian& skinning) const;

  const Eigen::Matrix3Xd& data() const { return data_; }

 private:
  const HandModel& model_;
  CameraIntrinsics camera_;
  SurfaceTermOptions options_;
  Eigen::Matrix3Xd data_;  // observed points, camera frame
  Image<float> distance_;  // to the observed silhouette, pixels
  struct SurfacePoint {
    Eigen::Vector3i vertices = Eigen::Vector3i::Zero();
    Eigen::Vector3d weights = Eigen::Vector3d(1, 0, 0);  // barycentric
  };
  std::vector<SurfacePoint> nearest_;  // per data point
  std::vector<std::vector<int>> vertex_triangles_;
  // The vertices the residuals read, each skinned once per evaluation;
  // nearest_ and silhouette_slots_ index into it.
  std::vector<int> used_;
  std::vector<int> silhouette_slots_;
  std::vector<int> silhouette_vertices_;
  bool outward_ = true;  // the triangles' winding gives outward normals
};

}  // namespace handtrack
