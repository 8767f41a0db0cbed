#include "handtrack/render/cpu/cpu_renderer.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "handtrack/util/error.h"
#include "handtrack/util/parallel.h"

namespace handtrack {
namespace {

// Per-thread working memory, reused across poses and calls.
struct Scratch {
  std::vector<float> sx, sy, inv_z;  // projected vertices (inv_z < 0: culled)
  std::vector<float> depth;          // 1/z per pixel, 0 = empty
  std::vector<uint8_t> label;
  std::vector<Eigen::Matrix<float, 3, 4>> projection;  // K * M_j per joint
};

class CpuRenderer final : public DepthRenderer {
 public:
  explicit CpuRenderer(const RendererOptions& options)
      : DepthRenderer(options) {}

  std::string Name() const override { return "cpu"; }

  void SetMesh(const HandMesh& mesh) override {
    const int m = mesh.NumVertices();
    rest_.resize(3 * size_t(m));
    influence_count_.assign(m, 0);
    joints_.assign(size_t(m) * kMaxInfluences, 0);
    weights_.assign(size_t(m) * kMaxInfluences, 0.0f);
    max_joint_ = 0;
    for (int v = 0; v < m; ++v) {
      for (int k = 0; k < 3; ++k) rest_[3 * v + k] = mesh.rest_vertices(k, v);
      // Keep non-zero influences, largest first.
      std::array<std::pair<float, int>, kMaxInfluences> infl;
      for (int k = 0; k < kMaxInfluences; ++k) {
        infl[k] = {mesh.weights(k, v), mesh.joints(k, v)};
      }
      std::stable_sort(infl.begin(), infl.end(),
                       [](const auto& a, const auto& b) { return a.first > b.first; });
      int n = 0;
      for (const auto& [w, j] : infl) {
        if (w <= 0.0f) break;
        joints_[size_t(v) * kMaxInfluences + n] = j;
        weights_[size_t(v) * kMaxInfluences + n] = w;
        max_joint_ = std::max(max_joint_, j);
        ++n;
      }
      HT_CHECK(n > 0, "cpu renderer: vertex ", v, " has no skin weight");
      influence_count_[v] = static_cast<uint8_t>(n);
    }
    triangles_.resize(3 * mesh.triangles.size());
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
      for (int k = 0; k < 3; ++k) triangles_[3 * t + k] = mesh.triangles[t][k];
    }
    triangle_labels_ = mesh.triangle_labels;
    if (triangle_labels_.size() != mesh.triangles.size()) {
      triangle_labels_.assign(mesh.triangles.size(), 0);
    }
    num_vertices_ = m;
  }

  void Render(const RenderView& view, const PoseBatch& batch,
              std::vector<DepthImage>* depths,
              std::vector<LabelImage>* labels) override {
    CheckInputs(view, batch);
    const CameraIntrinsics camera = view.OutputCamera();
    depths->assign(batch.num_poses, DepthImage());
    if (labels) labels->assign(batch.num_poses, LabelImage());
    PrepareScratch(view);
    const float z_bg = options_.background_depth;
    ParallelFor(0, batch.num_poses, options_.num_threads, [&](long p, int t) {
      Scratch& s = scratch_[t];
      RenderOne(camera, batch.Pose(int(p)), labels != nullptr, s);
      DepthImage& out = (*depths)[p];
      out = DepthImage(view.width, view.height);
      float* z = out.data();
      for (size_t i = 0; i < s.depth.size(); ++i) {
        z[i] = s.depth[i] > 0.0f ? 1.0f / s.depth[i] : z_bg;
      }
      if (labels) {
        LabelImage& l = (*labels)[p];
        l = LabelImage(view.width, view.height);
        std::copy(s.label.begin(), s.label.end(), l.data());
      }
    });
  }

  void Energies(const RenderView& view, const PoseBatch& batch,
                const DepthImage& observed,
                std::vector<float>* energies) override {
    CheckInputs(view, batch);
    HT_CHECK(observed.width() == view.width && observed.height() == view.height,
             "energies: observed image is ", observed.width(), "x",
             observed.height(), " but the view is ", view.width, "x",
             view.height);
    const CameraIntrinsics camera = view.OutputCamera();
    energies->assign(batch.num_poses, 0.0f);
    PrepareScratch(view);
    const float z_bg = options_.background_depth;
    const float tau = options_.truncation;
    ParallelFor(0, batch.num_poses, options_.num_threads, [&](long p, int t) {
      Scratch& s = scratch_[t];
      RenderOne(camera, batch.Pose(int(p)), false, s);
      const float* z = observed.data();
      double e = 0.0;
      for (size_t i = 0; i < s.depth.size(); ++i) {
        const float r = s.depth[i] > 0.0f ? 1.0f / s.depth[i] : z_bg;
        e += std::min(std::abs(z[i] - r), tau);
      }
      (*energies)[p] = static_cast<float>(e);
    });
  }

 private:
  void CheckInputs(const RenderView& view, const PoseBatch& batch) const {
    HT_CHECK(num_vertices_ > 0, "cpu renderer: SetMesh was not called");
    const std::string problem = view.Validate();
    HT_CHECK(problem.empty(), "render view: ", problem);
    HT_CHECK(batch.num_joints > max_joint_, "pose batch has ", batch.num_joints,
             " joints but the mesh uses joint ", max_joint_);
    HT_CHECK(batch.matrices.size() ==
                 size_t(batch.num_poses) * size_t(batch.num_joints),
             "pose batch holds ", batch.matrices.size(), " matrices for ",
             batch.num_poses, " poses of ", batch.num_joints, " joints");
  }

  void PrepareScratch(const RenderView& view) {
    scratch_.resize(NumThreads(options_.num_threads));
    const size_t pixels = size_t(view.width) * view.height;
    for (Scratch& s : scratch_) {
      s.sx.resize(num_vertices_);
      s.sy.resize(num_vertices_);
      s.inv_z.resize(num_vertices_);
      s.depth.resize(pixels);
      s.label.resize(pixels);
    }
    width_ = view.width;
    height_ = view.height;
  }

  void RenderOne(const CameraIntrinsics& camera, const SkinMatrix* matrices,
                 bool want_labels, Scratch& s) const {
    // Fold the intrinsics into the skinning matrices: K M_j maps a rest
    // vertex to homogeneous pixel coordinates (u z, v z, z).
    Eigen::Matrix3f k = Eigen::Matrix3f::Identity();
    k(0, 0) = float(camera.fx);
    k(1, 1) = float(camera.fy);
    k(0, 2) = float(camera.cx);
    k(1, 2) = float(camera.cy);
    s.projection.resize(max_joint_ + 1);
    for (int j = 0; j <= max_joint_; ++j) s.projection[j] = k * matrices[j];

    constexpr float kMinZ = 1e-6f;
    for (int v = 0; v < num_vertices_; ++v) {
      const size_t base = size_t(v) * kMaxInfluences;
      Eigen::Matrix<float, 3, 4> m =
          weights_[base] * s.projection[joints_[base]];
      for (int i = 1; i < influence_count_[v]; ++i) {
        m += weights_[base + i] * s.projection[joints_[base + i]];
      }
      const Eigen::Vector3f p =
          m.leftCols<3>() * Eigen::Map<const Eigen::Vector3f>(&rest_[3 * v]) +
          m.col(3);
      if (p.z() <= kMinZ) {
        s.inv_z[v] = -1.0f;
        continue;
      }
      const float w = 1.0f / p.z();
      s.inv_z[v] = w;
      s.sx[v] = p.x() * w;
      s.sy[v] = p.y() * w;
    }

    std::fill(s.depth.begin(), s.depth.end(), 0.0f);
    if (want_labels) std::fill(s.label.begin(), s.label.end(), uint8_t(0));
    const float near_w = float(1.0 / camera.min_depth);
    const float far_w = float(1.0 / camera.max_depth);
    const bool cull = options_.cull_back_faces;
    const int num_triangles = static_cast<int>(triangles_.size() / 3);
    const float max_x = float(width_ - 1), max_y = float(height_ - 1);

    for (int t = 0; t < num_triangles; ++t) {
      const int i0 = triangles_[3 * t], i1 = triangles_[3 * t + 1],
                i2 = triangles_[3 * t + 2];
      const float w0 = s.inv_z[i0], w1 = s.inv_z[i1], w2 = s.inv_z[i2];
      if (w0 < 0.0f || w1 < 0.0f || w2 < 0.0f) continue;
      const float x0 = s.sx[i0], y0 = s.sy[i0];
      const float x1 = s.sx[i1], y1 = s.sy[i1];
      const float x2 = s.sx[i2], y2 = s.sy[i2];
      // Sample points are pixel centres at integer coordinates.
      const float fx_min = std::max(0.0f, std::ceil(std::min({x0, x1, x2})));
      const float fx_max = std::min(max_x, std::floor(std::max({x0, x1, x2})));
      if (fx_min > fx_max) continue;
      const float fy_min = std::max(0.0f, std::ceil(std::min({y0, y1, y2})));
      const float fy_max = std::min(max_y, std::floor(std::max({y0, y1, y2})));
      if (fy_min > fy_max) continue;
      float area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0);
      // Front faces have negative area in y-down pixel coordinates.
      if (cull ? !(area < 0.0f) : area == 0.0f) continue;
      const float inv_area = 1.0f / area;
      // Edge functions E_ab(p) = (xb - xa)(py - ya) - (yb - ya)(px - xa),
      // normalized so that they are barycentric coordinates.
      const float a12 = -(y2 - y1) * inv_area, b12 = (x2 - x1) * inv_area;
      const float a20 = -(y0 - y2) * inv_area, b20 = (x0 - x2) * inv_area;
      const float a01 = -(y1 - y0) * inv_area, b01 = (x1 - x0) * inv_area;
      const int xa = int(fx_min), xb = int(fx_max);
      const int ya = int(fy_min), yb = int(fy_max);
      const uint8_t label = triangle_labels_[t];
      for (int y = ya; y <= yb; ++y) {
        const float py = float(y);
        float l0 = a12 * (fx_min - x1) + b12 * (py - y1);
        float l1 = a20 * (fx_min - x2) + b20 * (py - y2);
        float l2 = a01 * (fx_min - x0) + b01 * (py - y0);
        float* row = s.depth.data() + size_t(y) * width_;
        for (int x = xa; x <= xb; ++x, l0 += a12, l1 += a20, l2 += a01) {
          if (l0 < 0.0f || l1 < 0.0f || l2 < 0.0f) continue;
          const float w = l0 * w0 + l1 * w1 + l2 * w2;
          if (w > near_w || w < far_w || w <= row[x]) continue;
          row[x] = w;
          if (want_labels) s.label[size_t(y) * width_ + x] = label;
        }
      }
    }
  }

  // Mesh in structure-of-arrays form.
  std::vector<float> rest_;
  std::vector<uint8_t> influence_count_;
  std::vector<int> joints_;
  std::vector<float> weights_;
  std::vector<int> triangles_;
  std::vector<uint8_t> triangle_labels_;
  int num_vertices_ = 0;
  int max_joint_ = 0;
  int width_ = 0, height_ = 0;
  std::vector<Scratch> scratch_;
};

}  // namespace

std::unique_ptr<DepthRenderer> CreateCpuRenderer(
    const RendererOptions& options) {
  const std::string problem = options.Validate();
  HT_CHECK(problem.empty(), "renderer options: ", problem);
  return std::make_unique<CpuRenderer>(options);
}

}  // namespace handtrack
