#include "handtrack/render/cpu/cpu_renderer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

#include "handtrack/util/error.h"
#include "handtrack/util/parallel.h"

namespace handtrack {
namespace {

// Four floats in one SSE register (GCC / Clang vector extension).
typedef float Vec4 __attribute__((vector_size(16)));
typedef int32_t Vec4i __attribute__((vector_size(16)));

inline Vec4 Abs(Vec4 v) { return (Vec4)((Vec4i)v & 0x7fffffff); }

// floor() for |x| < 2^30 without a libm call.
inline int FloorToInt(float x) {
  const int i = static_cast<int>(x);
  return i - (float(i) > x);
}

// Barycentric coordinates closer to 0 than this may have the wrong sign in
// float; such pixels are decided by ExactlyInside.
constexpr float kEdgeEpsilon = 1e-4f;

// Whether pixel centre (px, py) is covered by the triangle, in exact
// arithmetic: the coordinates are multiples of 1/256 below 2^15, so every
// product fits a double's mantissa. A centre exactly on an edge belongs to
// the triangle only if that is a top or left edge (the rule of hardware
// rasterizers; with y down, "top" means the interior lies below the edge),
// so a centre on an edge shared by two triangles is covered once.
inline bool ExactlyInside(double x0, double y0, double x1, double y1, double x2,
                          double y2, float area, double px, double py) {
  const double sign = area < 0.0f ? -1.0 : 1.0;
  auto covered = [&](double xa, double ya, double xb, double yb) {
    const double e = sign * ((xb - xa) * (py - ya) - (yb - ya) * (px - xa));
    if (e != 0.0) return e > 0.0;
    // Interior normal of the edge.
    const double nx = -sign * (yb - ya), ny = sign * (xb - xa);
    return nx > 0.0 || (nx == 0.0 && ny > 0.0);
  };
  return covered(x1, y1, x2, y2) && covered(x2, y2, x0, y0) &&
         covered(x0, y0, x1, y1);
}

// Any lane set.
inline bool Any(Vec4i mask) {
#if defined(__SSE__)
  return __builtin_ia32_movmskps((Vec4)mask) != 0;
#else
  return (mask[0] | mask[1] | mask[2] | mask[3]) != 0;
#endif
}

// Narrows [lo, hi] to where a * (x - x0) + c >= 0 (r = 1 / a, or 0 when
// a = 0); false when that is empty.
inline bool ClipSpan(float a, float c, float r, float x0, float* lo,
                     float* hi) {
  if (a > 0.0f) {
    *lo = std::max(*lo, x0 - c * r);
  } else if (a < 0.0f) {
    *hi = std::min(*hi, x0 - c * r);
  } else if (c < 0.0f) {
    return false;
  }
  return *lo <= *hi + 1.0f;
}

inline int min(int a, int b, int c) { return std::min(a, std::min(b, c)); }
inline int max(int a, int b, int c) { return std::max(a, std::max(b, c)); }

// Golden energy of a rendered 1/z buffer (0 = empty) against observed depth.
// Four float lanes, each summing at most a quarter of the pixels, then
// added in double: the order is fixed, so results do not depend on threads.
float TileEnergy(const float* observed, const float* inv_depth, size_t n,
                 float z_bg, float tau) {
  Vec4 sum = {0.0f, 0.0f, 0.0f, 0.0f};
  size_t i = 0;
  for (; i + 4 <= n; i += 4) {
    Vec4 w, z;
    std::memcpy(&w, inv_depth + i, sizeof(w));
    std::memcpy(&z, observed + i, sizeof(z));
    const Vec4i covered = w > 0.0f;
    const Vec4 depth = covered ? 1.0f / (covered ? w : 1.0f) : Vec4{} + z_bg;
    const Vec4 d = (Vec4)((Vec4i)(z - depth) & 0x7fffffff);  // |z - r|
    sum += d < tau ? d : Vec4{} + tau;
  }
  double e = double(sum[0]) + double(sum[1]) + double(sum[2]) + double(sum[3]);
  for (; i < n; ++i) {
    const float r = inv_depth[i] > 0.0f ? 1.0f / inv_depth[i] : z_bg;
    e += std::min(std::abs(observed[i] - r), tau);
  }
  return static_cast<float>(e);
}

// A triangle whose bounding box holds pixel centres, and that range.
struct Candidate {
  int triangle;
  float area;  // signed, pixels^2
  int16_t x_min, x_max, y_min, y_max;
};

// Per-thread working memory, reused across poses and calls.
struct Scratch {
  std::vector<float> sx, sy, inv_z;  // projected vertices (inv_z < 0: culled)
  // Per vertex, the first pixel centre at or right of / below it (ceil) and
  // the last at or left of / above it (floor), so a triangle's sample range
  // is a few integer min/max operations.
  struct SampleRange {
    int16_t x_ceil, x_floor, y_ceil, y_floor;
  };
  std::vector<SampleRange> range;
  std::vector<Candidate> candidates;
  std::vector<float> depth;  // 1/z per pixel, 0 = empty
  std::vector<uint8_t> label;
  // K * M_j per joint, as four columns (x, y, z, translation) of 4 floats.
  std::vector<Vec4> projection;
};

class CpuRenderer final : public DepthRenderer {
 public:
  explicit CpuRenderer(const RendererOptions& options)
      : DepthRenderer(options) {}

  std::string Name() const override { return "cpu"; }

  void SetMesh(const HandMesh& mesh) override {
    const int m = mesh.NumVertices();
    rest_.resize(3 * size_t(m));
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
      std::stable_sort(
          infl.begin(), infl.end(),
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
    }
    triangles_.resize(3 * mesh.triangles.size());
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
      for (int k = 0; k < 3; ++k) {
        const int index = mesh.triangles[t][k];
        HT_CHECK(index >= 0 && index < m, "cpu renderer: triangle ", t,
                 " uses vertex ", index, " of ", m);
        triangles_[3 * t + k] = index;
      }
    }
    HT_CHECK(mesh.triangle_labels.empty() ||
                 mesh.triangle_labels.size() == mesh.triangles.size(),
             "cpu renderer: ", mesh.triangle_labels.size(),
             " triangle labels for ", mesh.triangles.size(), " triangles");
    triangle_labels_ = mesh.triangle_labels;
    triangle_labels_.resize(mesh.triangles.size(), 0);  // none: all 0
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
      for (size_t i = 0; i < out.size(); ++i) {
        z[i] = s.depth[i] > 0.0f ? 1.0f / s.depth[i] : z_bg;
      }
      if (labels) {
        LabelImage& l = (*labels)[p];
        l = LabelImage(view.width, view.height);
        std::copy(s.label.begin(), s.label.begin() + l.size(), l.data());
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
      (*energies)[p] = TileEnergy(observed.data(), s.depth.data(),
                                  observed.size(), z_bg, tau);
    });
  }

 private:
  void CheckInputs(const RenderView& view, const PoseBatch& batch) const {
    HT_CHECK(num_vertices_ > 0, "cpu renderer: SetMesh was not called");
    const std::string problem = view.Validate();
    HT_CHECK(problem.empty(), "render view: ", problem);
    HT_CHECK(view.width <= 32767 && view.height <= 32767,
             "cpu renderer: images are limited to 32767 pixels a side");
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
      s.range.resize(num_vertices_);
      s.candidates.resize(triangles_.size() / 3);
      s.depth.resize(pixels + 4);  // padding for 4-wide row access
      s.label.resize(pixels + 4);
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
    s.projection.resize(4 * size_t(max_joint_ + 1));
    for (int j = 0; j <= max_joint_; ++j) {
      const Eigen::Matrix<float, 3, 4> p = k * matrices[j];
      for (int c = 0; c < 4; ++c) {
        s.projection[4 * j + c] = Vec4{p(0, c), p(1, c), p(2, c), 0.0f};
      }
    }

    constexpr float kMinZ = 1e-6f;
    // Projected coordinates are clamped outside any image (at most 32767
    // pixels a side) so that they fit the 16-bit sample ranges.
    constexpr float kClamp = 32000.0f;
    constexpr int16_t kFar = 32700;
    for (int v = 0; v < num_vertices_; ++v) {
      // Transform by each influence and blend: sum_k w_k (K M_k) v. All
      // slots are processed (unused ones have weight 0): a fixed trip count
      // costs less than the mispredicted branches of a variable one.
      const size_t base = size_t(v) * kMaxInfluences;
      const float vx = rest_[3 * v], vy = rest_[3 * v + 1],
                  vz = rest_[3 * v + 2];
      Vec4 acc = {0.0f, 0.0f, 0.0f, 0.0f};
      for (int i = 0; i < kMaxInfluences; ++i) {
        const Vec4* c = &s.projection[4 * size_t(joints_[base + i])];
        acc += weights_[base + i] * (vx * c[0] + vy * c[1] + vz * c[2] + c[3]);
      }
      const Eigen::Vector3f p(acc[0], acc[1], acc[2]);
      if (p.z() <= kMinZ) {
        // Behind the camera: an empty range drops its triangles.
        s.inv_z[v] = -1.0f;
        s.range[v] = {kFar, -kFar, kFar, -kFar};  // empty
        continue;
      }
      const float w = 1.0f / p.z();
      s.inv_z[v] = w;
      // Snap to the 1/256-pixel grid of hardware rasterizers (8 bits of
      // subpixel precision), so both backends cover the same pixels. In
      // 1/256 units, floor and ceil of the pixel coordinate are shifts.
      const int qx =
          FloorToInt(std::clamp(p.x() * w, -kClamp, kClamp) * 256.0f + 0.5f);
      const int qy =
          FloorToInt(std::clamp(p.y() * w, -kClamp, kClamp) * 256.0f + 0.5f);
      s.sx[v] = float(qx) * (1.0f / 256.0f);
      s.sy[v] = float(qy) * (1.0f / 256.0f);
      s.range[v] = {int16_t((qx + 255) >> 8), int16_t(qx >> 8),
                    int16_t((qy + 255) >> 8), int16_t(qy >> 8)};
    }

    std::fill(s.depth.begin(), s.depth.end(), 0.0f);
    if (want_labels) std::fill(s.label.begin(), s.label.end(), uint8_t(0));
    const float near_w = float(1.0 / camera.min_depth);
    const float far_w = float(1.0 / camera.max_depth);
    const bool cull = options_.cull_back_faces;
    const int num_triangles = static_cast<int>(triangles_.size() / 3);
    const int max_x = width_ - 1, max_y = height_ - 1;

    // Pass 1, branch-free: keep the triangles whose bounding box contains a
    // pixel centre of the image. At RoI resolution most triangles of a
    // detailed mesh contain none, and a data-dependent branch per triangle
    // would cost more than the test.
    int num_candidates = 0;
    for (int t = 0; t < num_triangles; ++t) {
      const int i0 = triangles_[3 * t], i1 = triangles_[3 * t + 1],
                i2 = triangles_[3 * t + 2];
      const auto& r0 = s.range[i0];
      const auto& r1 = s.range[i1];
      const auto& r2 = s.range[i2];
      const int xa = std::max(0, min(r0.x_ceil, r1.x_ceil, r2.x_ceil));
      const int xb = std::min(max_x, max(r0.x_floor, r1.x_floor, r2.x_floor));
      const int ya = std::max(0, min(r0.y_ceil, r1.y_ceil, r2.y_ceil));
      const int yb = std::min(max_y, max(r0.y_floor, r1.y_floor, r2.y_floor));
      const float area = (s.sx[i1] - s.sx[i0]) * (s.sy[i2] - s.sy[i0]) -
                         (s.sx[i2] - s.sx[i0]) * (s.sy[i1] - s.sy[i0]);
      // Front faces have negative area in y-down pixel coordinates.
      const bool facing = cull ? area < 0.0f : area != 0.0f;
      s.candidates[num_candidates] = {t,           area,        int16_t(xa),
                                      int16_t(xb), int16_t(ya), int16_t(yb)};
      num_candidates += (xa <= xb) & (ya <= yb) & facing;
    }

    // Pass 2: rasterize the candidates.
    for (int c = 0; c < num_candidates; ++c) {
      const Candidate& cand = s.candidates[c];
      const int t = cand.triangle;
      const int i0 = triangles_[3 * t], i1 = triangles_[3 * t + 1],
                i2 = triangles_[3 * t + 2];
      const float w0 = s.inv_z[i0], w1 = s.inv_z[i1], w2 = s.inv_z[i2];
      if (w0 < 0.0f || w1 < 0.0f || w2 < 0.0f) continue;
      const float x0 = s.sx[i0], y0 = s.sy[i0];
      const float x1 = s.sx[i1], y1 = s.sy[i1];
      const float x2 = s.sx[i2], y2 = s.sy[i2];
      const float area = cand.area;
      const int xa = cand.x_min, xb = cand.x_max;
      const int ya = cand.y_min, yb = cand.y_max;
      const uint8_t label = triangle_labels_[t];
      const float inv_area = 1.0f / area;
      // Edge functions E_ab(p) = (xb - xa)(py - ya) - (yb - ya)(px - xa),
      // normalized so that they are barycentric coordinates; each is
      // evaluated relative to a vertex of its edge for precision.
      const float a12 = -(y2 - y1) * inv_area, b12 = (x2 - x1) * inv_area;
      const float a20 = -(y0 - y2) * inv_area, b20 = (x0 - x2) * inv_area;
      const float a01 = -(y1 - y0) * inv_area, b01 = (x1 - x0) * inv_area;
      // Shades pixels [x_begin, x_end] of row y four at a time, without
      // data-dependent branches (the depth buffer has 4 floats of padding).
      const Vec4 lane = {0.0f, 1.0f, 2.0f, 3.0f};
      auto shade = [&](int x_begin, int x_end, int y, float c0, float c1,
                       float c2) {
        float* row = s.depth.data() + size_t(y) * width_;
        for (int x = x_begin; x <= x_end; x += 4) {
          const Vec4 px = float(x) + lane;
          const Vec4 l0 = a12 * (px - x1) + c0;
          const Vec4 l1 = a20 * (px - x2) + c1;
          const Vec4 l2 = a01 * (px - x0) + c2;
          const Vec4 w = l0 * w0 + l1 * w1 + l2 * w2;
          Vec4i inside = (l0 >= 0.0f) & (l1 >= 0.0f) & (l2 >= 0.0f);
          // Within float round-off of an edge, decide exactly: snapped
          // coordinates make the unnormalized edge functions exact in double.
          const Vec4i near_edge = (Abs(l0) < kEdgeEpsilon) |
                                  (Abs(l1) < kEdgeEpsilon) |
                                  (Abs(l2) < kEdgeEpsilon);
          if (Any(near_edge)) {
            for (int k = 0; k < 4; ++k) {
              if (near_edge[k]) {
                inside[k] =
                    ExactlyInside(x0, y0, x1, y1, x2, y2, area, px[k], float(y))
                        ? -1
                        : 0;
              }
            }
          }
          Vec4 dst;
          std::memcpy(&dst, row + x, sizeof(dst));
          const Vec4i mask = inside & (px <= float(x_end)) & (w <= near_w) &
                             (w >= far_w) & (w > dst);
          const Vec4 out = mask ? w : dst;
          std::memcpy(row + x, &out, sizeof(out));
          if (want_labels) {
            for (int k = 0; k < 4; ++k) {
              if (mask[k]) s.label[size_t(y) * width_ + x + k] = label;
            }
          }
        }
      };
      const bool small = (xb - xa) < 8;
      // Reciprocals of the x slopes bound each row's span analytically, so
      // long thin triangles do not scan their whole bounding box; narrow
      // boxes are cheaper to test pixel by pixel.
      const float r12 = small || a12 == 0.0f ? 0.0f : 1.0f / a12;
      const float r20 = small || a20 == 0.0f ? 0.0f : 1.0f / a20;
      const float r01 = small || a01 == 0.0f ? 0.0f : 1.0f / a01;
      for (int y = ya; y <= yb; ++y) {
        const float py = float(y);
        // lambda_k(px) = a_k * (px - x_k) + c_k on this row.
        const float c0 = b12 * (py - y1);
        const float c1 = b20 * (py - y2);
        const float c2 = b01 * (py - y0);
        if (small) {
          shade(xa, xb, y, c0, c1, c2);
          continue;
        }
        float lo = float(xa), hi = float(xb);
        if (!ClipSpan(a12, c0, r12, x1, &lo, &hi) ||
            !ClipSpan(a20, c1, r20, x2, &lo, &hi) ||
            !ClipSpan(a01, c2, r01, x0, &lo, &hi)) {
          continue;
        }
        // One pixel of slack each side absorbs the bounds' rounding; the
        // per-pixel test decides coverage.
        const int x_begin = std::max(xa, FloorToInt(lo));
        const int x_end = std::min(xb, FloorToInt(hi) + 1);
        shade(x_begin, x_end, y, c0, c1, c2);
      }
    }
  }

  // Mesh in structure-of-arrays form.
  std::vector<float> rest_;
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
