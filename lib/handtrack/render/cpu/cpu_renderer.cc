#include "handtrack/render/cpu/cpu_renderer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <tuple>
#include <type_traits>

#include "handtrack/util/error.h"
#include "handtrack/util/parallel.h"

namespace handtrack {
namespace {

// The kernels below are compiled once per instruction set (CpuSimd): each
// entry point carries its own target attribute, and everything it calls in
// the per-pixel work is forced inline into it, so the same source, with the
// same operations in the same order per lane, becomes SSE2, SSE4.1 or AVX2
// code. No FMA is enabled (a fused multiply-add rounds once, a multiply and
// an add twice), so every path gives bit-identical images and energies.
#define HT_INLINE inline __attribute__((always_inline))
// The eight-lane values live only inside the AVX2 entry points (everything
// is inlined there), so GCC's note on passing them without AVX is moot.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wpsabi"
#endif

// Four floats in one SSE register (GCC / Clang vector extension).
typedef float Vec4 __attribute__((vector_size(16)));
typedef int32_t Vec4i __attribute__((vector_size(16)));
typedef uint32_t Vec4u __attribute__((vector_size(16)));
typedef int16_t Vec8s __attribute__((vector_size(16)));
typedef int64_t Vec2l __attribute__((vector_size(16)));
// Eight lanes, for the AVX2 path's wider chunks of pixels.
typedef float Vec8 __attribute__((vector_size(32)));
typedef int32_t Vec8i __attribute__((vector_size(32)));

// Eight bytes from p in the low half of a register, zeros above.
HT_INLINE Vec2l LoadLow(const void* p) {
  int64_t bits;
  std::memcpy(&bits, p, sizeof(bits));
  return Vec2l{bits, 0};
}

template <class V>
HT_INLINE V Abs(V v) {
  using Mask = decltype(v < v);
  return (V)((Mask)v & 0x7fffffff);
}

// floor() for |x| < 2^30 without a libm call.
HT_INLINE int FloorToInt(float x) {
  const int i = static_cast<int>(x);
  return i - (float(i) > x);
}

// FloorToInt of four lanes.
HT_INLINE Vec4i FloorToInt(Vec4 x) {
  const Vec4i i = __builtin_convertvector(x, Vec4i);
  return i + (__builtin_convertvector(i, Vec4) > x);  // true lanes are -1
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
HT_INLINE bool Any(Vec4i mask) {
#if defined(__SSE__)
  return __builtin_ia32_movmskps((Vec4)mask) != 0;
#else
  return (mask[0] | mask[1] | mask[2] | mask[3]) != 0;
#endif
}
HT_INLINE bool Any(Vec8i mask) {
  return Any(Vec4i(__builtin_shufflevector(mask, mask, 0, 1, 2, 3) |
                   __builtin_shufflevector(mask, mask, 4, 5, 6, 7)));
}

// Narrows [lo, hi] to where a * (x - x0) + c >= 0 (r = 1 / a, or 0 when
// a = 0); false when that is empty.
HT_INLINE bool ClipSpan(float a, float c, float r, float x0, float* lo,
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

// Golden energy of a rendered 1/z buffer (0 = empty) against observed depth.
// Four float lanes, each summing at most a quarter of the pixels, then
// added in double: the order is fixed, so results do not depend on threads.
// Pixels outside [first, last) must be background in both images: they
// contribute exactly 0, so skipping them leaves every sum unchanged. The
// pixels read are cleared to 0 on the way (one pass instead of a separate
// clear before the next pose). kWide computes eight pixels at a time and
// adds their two halves in turn: the same sums as four at a time.
template <bool kWide>
HT_INLINE float TileEnergy(const float* observed, float* inv_depth, size_t n,
                           size_t first, size_t last, float z_bg, float tau) {
  // min(|z - r|, tau) per pixel, r = 1 / w where covered, z_bg elsewhere.
  auto cost = [&](auto w, auto z) __attribute__((always_inline)) {
    using V = decltype(w);
    const auto covered = w > 0.0f;
    const V depth = covered ? 1.0f / (covered ? w : 1.0f) : V{} + z_bg;
    const V d = Abs(z - depth);
    return d < tau ? d : V{} + tau;
  };
  Vec4 sum = {0.0f, 0.0f, 0.0f, 0.0f};
  const size_t n4 = n / 4 * 4;
  // Whole groups of four, so that each pixel keeps its lane.
  const size_t end = std::min(n4, (last + 3) / 4 * 4);
  size_t i = first / 4 * 4;
  if (kWide) {
    for (; i + 8 <= end; i += 8) {
      Vec8 w, z;
      std::memcpy(&w, inv_depth + i, sizeof(w));
      std::memcpy(&z, observed + i, sizeof(z));
      const Vec8 zero = {};
      std::memcpy(inv_depth + i, &zero, sizeof(zero));
      const Vec8 c = cost(w, z);
      sum += __builtin_shufflevector(c, c, 0, 1, 2, 3);
      sum += __builtin_shufflevector(c, c, 4, 5, 6, 7);
    }
  }
  for (; i < end; i += 4) {
    Vec4 w, z;
    std::memcpy(&w, inv_depth + i, sizeof(w));
    std::memcpy(&z, observed + i, sizeof(z));
    const Vec4 zero = {};
    std::memcpy(inv_depth + i, &zero, sizeof(zero));
    sum += cost(w, z);
  }
  double e = double(sum[0]) + double(sum[1]) + double(sum[2]) + double(sum[3]);
  for (size_t i = n4; i < n; ++i) {
    const float r = inv_depth[i] > 0.0f ? 1.0f / inv_depth[i] : z_bg;
    e += std::min(std::abs(observed[i] - r), tau);
    inv_depth[i] = 0.0f;
  }
  return static_cast<float>(e);
}

// A triangle whose bounding box holds pixel centres, and that range.
struct Candidate {
  int triangle;
  float area;  // signed, pixels^2
  // x_min, y_min, -x_max, -y_max, as in ProjectedVertex.
  int16_t x_min, y_min, neg_x_max, neg_y_max;
};

// A projected vertex: its snapped pixel coordinates, and the first pixel
// centre at or right of / below it (ceil) and the last at or left of /
// above it (floor). The floors are stored negated, so that a triangle's
// sample range is one element-wise minimum over its vertices.
struct ProjectedVertex {
  float sx, sy;
  int16_t x_ceil, y_ceil, neg_x_floor, neg_y_floor;
};
static_assert(sizeof(ProjectedVertex) == 16);

// Per-thread working memory, reused across poses and calls.
struct Scratch {
  // Per vertex, numbered as in CpuRenderer::groups_ (four per group).
  std::vector<ProjectedVertex> vertices;
  std::vector<float> inv_z;  // 1/z, 0 at or behind the camera
  std::vector<Candidate> candidates;
  std::vector<float> depth;  // 1/z per pixel, 0 = empty
  // Elements of depth that may be non-zero; the rest are 0.
  size_t dirty_first = 0, dirty_last = 0;
  // Rows [rows_first, rows_last) hold the last pose's fragments.
  int rows_first = 0, rows_last = 0;
  std::vector<uint8_t> label;
  // K * M_j per joint, row by row, each coefficient in four lanes.
  std::vector<Vec4> projection;
  std::vector<SkinMatrix> matrices;  // EnergiesOf's pose
};

class CpuRenderer final : public DepthRenderer {
 public:
  CpuRenderer(const RendererOptions& options, CpuSimd simd)
      : DepthRenderer(options), simd_(simd) {}

  std::string Name() const override { return "cpu"; }

  void SetMesh(const HandMesh& mesh) override {
    const int m = mesh.NumVertices();
    // Non-zero influences, largest first; unused slots have joint 0 and
    // weight 0.
    std::vector<std::array<int, kMaxInfluences>> joints(m);
    std::vector<std::array<float, kMaxInfluences>> weights(m);
    std::vector<int> count(m, 0);  // influences used
    max_joint_ = 0;
    for (int v = 0; v < m; ++v) {
      std::array<std::pair<float, int>, kMaxInfluences> infl;
      for (int k = 0; k < kMaxInfluences; ++k) {
        infl[k] = {mesh.weights(k, v), mesh.joints(k, v)};
      }
      std::stable_sort(
          infl.begin(), infl.end(),
          [](const auto& a, const auto& b) { return a.first > b.first; });
      joints[v].fill(0);
      weights[v].fill(0.0f);
      int n = 0;
      for (const auto& [w, j] : infl) {
        if (w <= 0.0f) break;
        joints[v][n] = j;
        weights[v][n] = w;
        max_joint_ = std::max(max_joint_, j);
        ++n;
      }
      HT_CHECK(n > 0, "cpu renderer: vertex ", v, " has no skin weight");
      count[v] = n;
    }
    // Vertices are renumbered into groups of four with the same joint in
    // every slot; unused lanes (at the origin, weight 0) project behind the
    // camera and belong to no triangle. Groups are ordered by how many
    // influences they use, so that the skinning runs each count with a
    // fixed trip count.
    std::vector<int> order(m);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
      return std::tie(count[a], joints[a]) < std::tie(count[b], joints[b]);
    });
    std::vector<int> index(m);
    groups_.clear();
    int lane = 4;
    for (int i = 0; i < m; ++i) {
      const int v = order[i];
      if (lane == 4 || joints[v] != joints[order[i - 1]] ||
          count[v] != count[order[i - 1]]) {
        groups_.emplace_back();
        std::copy(joints[v].begin(), joints[v].end(), groups_.back().joints);
        lane = 0;
      }
      SkinGroup& group = groups_.back();
      group.x[lane] = mesh.rest_vertices(0, v);
      group.y[lane] = mesh.rest_vertices(1, v);
      group.z[lane] = mesh.rest_vertices(2, v);
      for (int k = 0; k < kMaxInfluences; ++k) {
        group.weights[k][lane] = weights[v][k];
      }
      index[v] = 4 * int(groups_.size() - 1) + lane;
      ++lane;
    }
    // Groups [group_ends_[k - 1], group_ends_[k]) use k influences (counted
    // at each group's lane 0; a group's vertices have equal counts).
    group_ends_.fill(0);
    for (int i = 0; i < m; ++i) {
      if (index[order[i]] % 4 == 0) ++group_ends_[count[order[i]]];
    }
    for (int k = 1; k <= kMaxInfluences; ++k) {
      group_ends_[k] += group_ends_[k - 1];
    }
    HT_CHECK(group_ends_[0] == 0, "cpu renderer: a skin group without weight");
    triangles_.resize(3 * mesh.triangles.size());
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
      for (int k = 0; k < 3; ++k) {
        const int v = mesh.triangles[t][k];
        HT_CHECK(v >= 0 && v < m, "cpu renderer: triangle ", t, " uses vertex ",
                 v, " of ", m);
        triangles_[3 * t + k] = index[v];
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
      if (labels) {
        RenderOne<true>(camera, batch.Pose(int(p)), s);
      } else {
        RenderOne<false>(camera, batch.Pose(int(p)), s);
      }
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
    const EnergyInputs in =
        PrepareEnergies(view, observed, batch.num_poses, energies);
    const CameraIntrinsics camera = view.OutputCamera();
    ParallelFor(0, batch.num_poses, options_.num_threads, [&](long p, int t) {
      (*energies)[p] = EnergyOne(camera, batch.Pose(int(p)), in, scratch_[t]);
    });
  }

  void EnergiesOf(const RenderView& view, int num_poses, int num_joints,
                  const PoseMatrices& matrices, const DepthImage& observed,
                  std::vector<float>* energies) override {
    PoseBatch shape;  // what CheckInputs checks, without matrices
    shape.num_joints = num_joints;
    HT_CHECK(num_poses >= 0, "EnergiesOf: ", num_poses, " poses");
    CheckInputs(view, shape);
    const EnergyInputs in =
        PrepareEnergies(view, observed, num_poses, energies);
    const CameraIntrinsics camera = view.OutputCamera();
    ParallelFor(0, num_poses, options_.num_threads, [&](long p, int t) {
      Scratch& s = scratch_[t];
      s.matrices.resize(size_t(num_joints));
      matrices(int(p), s.matrices.data());
      (*energies)[p] = EnergyOne(camera, s.matrices.data(), in, s);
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
      s.vertices.resize(4 * groups_.size());
      s.inv_z.resize(4 * groups_.size());
      s.candidates.resize(triangles_.size() / 3);
      // Padding for 4-wide row and 4-tall column access.
      s.depth.resize(pixels + 3 * size_t(view.width) + 4);
      s.dirty_first = 0;
      s.dirty_last = s.depth.size();
      s.label.resize(pixels);
    }
    width_ = view.width;
    height_ = view.height;
  }

  // What the golden energy of a tile needs besides its render.
  struct EnergyInputs {
    const float* observed;
    size_t n;
    // Pixels outside [first, last) are background in the observation.
    size_t observed_first, observed_last;
    float z_bg, tau;
  };

  // Checks the observation, sizes the energies and the scratch.
  EnergyInputs PrepareEnergies(const RenderView& view,
                               const DepthImage& observed, int num_poses,
                               std::vector<float>* energies) {
    HT_CHECK(observed.width() == view.width && observed.height() == view.height,
             "energies: observed image is ", observed.width(), "x",
             observed.height(), " but the view is ", view.width, "x",
             view.height);
    energies->assign(num_poses, 0.0f);
    PrepareScratch(view);
    const float z_bg = options_.background_depth;
    const float tau = options_.truncation;
    // Where the observation is not background (NaN included). Elsewhere,
    // pixels the pose leaves empty cost |z_bg - z_bg| = 0 (z_bg is finite).
    const float* z = observed.data();
    const size_t n = observed.size();
    size_t observed_first = 0, observed_last = n;
    while (observed_first < n && z[observed_first] == z_bg) ++observed_first;
    while (observed_last > observed_first && z[observed_last - 1] == z_bg) {
      --observed_last;
    }
    return EnergyInputs{z, n, observed_first, observed_last, z_bg, tau};
  }

  // One pose's golden energy: RenderOneImpl, then TileEnergy over the
  // pixels either image covers.
  template <bool kWide>
  HT_INLINE float EnergyImpl(const CameraIntrinsics& camera,
                             const SkinMatrix* matrices, const EnergyInputs& in,
                             Scratch& s) const {
    RenderOneImpl<false, kWide>(camera, matrices, s);
    size_t first = in.observed_first, last = in.observed_last;
    if (s.rows_first < s.rows_last) {
      first = std::min(first, size_t(s.rows_first) * width_);
      last = std::max(last, size_t(s.rows_last) * width_);
    }
    const float e = TileEnergy<kWide>(in.observed, s.depth.data(), in.n, first,
                                      last, in.z_bg, in.tau);
    // The pose's rows lie within [first, last): all clear again.
    s.dirty_first = s.dirty_last = 0;
    return e;
  }

  // The entry points of each instruction set (see HT_INLINE). AVX2 also
  // shades eight pixels at a time where a box is two columns or more wide
  // (kWide); each pixel's arithmetic is the same as in four lanes.
#define HT_CPU_KERNELS(suffix, attributes, wide)                              \
  template <bool kLabels>                                                     \
  attributes void Render##suffix(const CameraIntrinsics& camera,              \
                                 const SkinMatrix* matrices, Scratch& s)      \
      const {                                                                 \
    RenderOneImpl<kLabels, wide>(camera, matrices, s);                        \
  }                                                                           \
  attributes float Energy##suffix(const CameraIntrinsics& camera,             \
                                  const SkinMatrix* matrices,                 \
                                  const EnergyInputs& in, Scratch& s) const { \
    return EnergyImpl<wide>(camera, matrices, in, s);                         \
  }
  HT_CPU_KERNELS(Baseline, , false)
#if defined(__x86_64__)
  HT_CPU_KERNELS(Sse4, __attribute__((target("sse4.1"))), false)
  HT_CPU_KERNELS(Avx2, __attribute__((target("avx2"))), true)
#endif
#undef HT_CPU_KERNELS

  template <bool kLabels>
  void RenderOne(const CameraIntrinsics& camera, const SkinMatrix* matrices,
                 Scratch& s) const {
    switch (simd_) {
#if defined(__x86_64__)
      case CpuSimd::kAvx2:
        return RenderAvx2<kLabels>(camera, matrices, s);
      case CpuSimd::kSse4:
        return RenderSse4<kLabels>(camera, matrices, s);
#endif
      default:
        return RenderBaseline<kLabels>(camera, matrices, s);
    }
  }

  float EnergyOne(const CameraIntrinsics& camera, const SkinMatrix* matrices,
                  const EnergyInputs& in, Scratch& s) const {
    switch (simd_) {
#if defined(__x86_64__)
      case CpuSimd::kAvx2:
        return EnergyAvx2(camera, matrices, in, s);
      case CpuSimd::kSse4:
        return EnergySse4(camera, matrices, in, s);
#endif
      default:
        return EnergyBaseline(camera, matrices, in, s);
    }
  }

  // Renders one pose into s.depth (and s.label if kLabels) and sets
  // s.rows_first, s.rows_last.
  template <bool kLabels, bool kWide>
  HT_INLINE void RenderOneImpl(const CameraIntrinsics& camera,
                               const SkinMatrix* matrices, Scratch& s) const {
    // Fold the intrinsics into the skinning matrices: K M_j maps a rest
    // vertex to homogeneous pixel coordinates (u z, v z, z).
    Eigen::Matrix3f k = Eigen::Matrix3f::Identity();
    k(0, 0) = float(camera.fx);
    k(1, 1) = float(camera.fy);
    k(0, 2) = float(camera.cx);
    k(1, 2) = float(camera.cy);
    s.projection.resize(12 * size_t(max_joint_ + 1));
    for (int j = 0; j <= max_joint_; ++j) {
      const Eigen::Matrix<float, 3, 4> p = k * matrices[j];
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 4; ++c) {
          s.projection[12 * j + 4 * r + c] = Vec4{} + p(r, c);
        }
      }
    }

    constexpr float kMinZ = 1e-6f;
    // Projected coordinates are clamped outside any image (at most 32767
    // pixels a side) so that they fit the 16-bit sample ranges.
    constexpr float kClamp = 32000.0f;
    const Vec4* projection = s.projection.data();
    // Transforms by each influence and blends: sum_k w_k (K M_k) v, for the
    // four vertices of a group at once. Each count of influences has its
    // own loop (a fixed trip count, no mispredicted branches); the slots
    // skipped have weight 0 and would add exactly 0.
    auto project = [&](size_t g, Vec4 px, Vec4 py, Vec4 pz)
        __attribute__((always_inline)) {
      const size_t v0 = 4 * g;
      // At or behind the camera (padding included): NaN coordinates, so
      // that the vertex's triangles have a NaN area and are never
      // candidates.
      const Vec4i behind = pz <= kMinZ;
      const Vec4 w = behind ? Vec4{} : 1.0f / pz;
      std::memcpy(&s.inv_z[v0], &w, sizeof(w));
      // Snap to the 1/256-pixel grid of hardware rasterizers (8 bits of
      // subpixel precision), so both backends cover the same pixels. In
      // 1/256 units, floor and ceil of the pixel coordinate are shifts.
      auto clamp = [&](Vec4 x)
          __attribute__((always_inline)) {  // std::clamp, NaN included
        const Vec4 hi = kClamp < x ? Vec4{} + kClamp : x;
        return x < -kClamp ? Vec4{} - kClamp : hi;
      };
      const Vec4i qx = FloorToInt(clamp(px * w) * 256.0f + 0.5f);
      const Vec4i qy = FloorToInt(clamp(py * w) * 256.0f + 0.5f);
      const Vec4 nan = Vec4{} + std::numeric_limits<float>::quiet_NaN();
      const Vec4 sx =
          behind ? nan : __builtin_convertvector(qx, Vec4) * (1.0f / 256.0f);
      const Vec4 sy =
          behind ? nan : __builtin_convertvector(qy, Vec4) * (1.0f / 256.0f);
      auto pair = [](Vec4i lo, Vec4i hi) __attribute__((always_inline)) {
        return ((Vec4u)lo & 0xffffu) | (Vec4u)hi << 16;
      };
      const Vec4u ceil = pair((qx + 255) >> 8, (qy + 255) >> 8);
      const Vec4u neg_floor = pair(-(qx >> 8), -(qy >> 8));
      const Vec4 c = (Vec4)ceil, f = (Vec4)neg_floor;
      const Vec4 u0 = __builtin_shufflevector(sx, sy, 0, 4, 1, 5);
      const Vec4 u1 = __builtin_shufflevector(c, f, 0, 4, 1, 5);
      const Vec4 u2 = __builtin_shufflevector(sx, sy, 2, 6, 3, 7);
      const Vec4 u3 = __builtin_shufflevector(c, f, 2, 6, 3, 7);
      const Vec4 r[4] = {__builtin_shufflevector(u0, u1, 0, 1, 4, 5),
                         __builtin_shufflevector(u0, u1, 2, 3, 6, 7),
                         __builtin_shufflevector(u2, u3, 0, 1, 4, 5),
                         __builtin_shufflevector(u2, u3, 2, 3, 6, 7)};
      std::memcpy(&s.vertices[v0], r, sizeof(r));
    };
    auto skin = [&](auto influences) __attribute__((always_inline)) {
      constexpr int kCount = decltype(influences)::value;
      for (size_t g = group_ends_[kCount - 1]; g < group_ends_[kCount]; ++g) {
        const SkinGroup& group = groups_[g];
        Vec4 px = {}, py = {}, pz = {};
        for (int i = 0; i < kCount; ++i) {
          const Vec4* c = &projection[12 * size_t(group.joints[i])];
          const Vec4 w = group.weights[i];
          const Vec4 x = group.x, y = group.y, z = group.z;
          px += w * (x * c[0] + y * c[1] + z * c[2] + c[3]);
          py += w * (x * c[4] + y * c[5] + z * c[6] + c[7]);
          pz += w * (x * c[8] + y * c[9] + z * c[10] + c[11]);
        }
        project(g, px, py, pz);
      }
    };
    static_assert(kMaxInfluences == 4);
    skin(std::integral_constant<int, 1>());
    skin(std::integral_constant<int, 2>());
    skin(std::integral_constant<int, 3>());
    skin(std::integral_constant<int, 4>());

    // Fragments change depth only inside their triangles' boxes (the
    // padding and the lanes beyond a box are written back unchanged), so
    // the last pose's rows are all there is to clear.
    std::fill(s.depth.begin() + s.dirty_first, s.depth.begin() + s.dirty_last,
              0.0f);
    if (kLabels) std::fill(s.label.begin(), s.label.end(), uint8_t(0));
    const float near_w = float(1.0 / camera.min_depth);
    const float far_w = float(1.0 / camera.max_depth);
    const bool cull = options_.cull_back_faces;
    const int num_triangles = static_cast<int>(triangles_.size() / 3);
    const int max_x = width_ - 1, max_y = height_ - 1;

    // Pass 1, branch-free: keep the facing triangles whose bounding box
    // contains a pixel centre of the image. At RoI resolution most triangles
    // of a detailed mesh contain none, and a data-dependent branch per
    // triangle would cost more than the test.
    const Vec8s image_bounds = {0, 0, int16_t(-max_x), int16_t(-max_y)};
    const ProjectedVertex* vertices = s.vertices.data();
    const int* triangles = triangles_.data();
    Candidate* candidates = s.candidates.data();
    int num_candidates = 0;
    for (int t = 0; t < num_triangles; ++t) {
      const ProjectedVertex* p0 = &vertices[triangles[3 * t]];
      const ProjectedVertex* p1 = &vertices[triangles[3 * t + 1]];
      const ProjectedVertex* p2 = &vertices[triangles[3 * t + 2]];
      // Lanes x_min, y_min, -x_max, -y_max (zero beyond).
      const Vec8s r0 = (Vec8s)LoadLow(&p0->x_ceil);
      const Vec8s r1 = (Vec8s)LoadLow(&p1->x_ceil);
      const Vec8s r2 = (Vec8s)LoadLow(&p2->x_ceil);
      Vec8s bounds = r0 < r1 ? r0 : r1;
      bounds = bounds < r2 ? bounds : r2;
      bounds = bounds > image_bounds ? bounds : image_bounds;
      // Empty where x_min > x_max or y_min > y_max.
      const Vec8s lo =
          __builtin_shufflevector(bounds, bounds, 0, 1, 4, 5, 4, 5, 4, 5);
      const Vec8s hi =
          -__builtin_shufflevector(bounds, bounds, 2, 3, 4, 5, 4, 5, 4, 5);
      const bool empty = ((Vec4i)(lo > hi))[0] != 0;
      const Vec4 q0 = (Vec4)LoadLow(p0), q1 = (Vec4)LoadLow(p1),
                 q2 = (Vec4)LoadLow(p2);
      const Vec4 d1 = q1 - q0, d2 = q2 - q0;
      // (x1 - x0) (y2 - y0), (y1 - y0) (x2 - x0).
      const Vec4 products = d1 * __builtin_shufflevector(d2, d2, 1, 0, 2, 3);
      const float area = products[0] - products[1];
      // Front faces have negative area in y-down pixel coordinates.
      const bool facing = (area < 0.0f) | (!cull & (area > 0.0f));
      Candidate& cand = candidates[num_candidates];
      cand.triangle = t;
      cand.area = area;
      std::memcpy(&cand.x_min, &bounds, 8);
      num_candidates += !empty & facing;
    }

    // Pass 2: rasterize the candidates.
    float* const depth = s.depth.data();
    const size_t stride = width_;
    int rows_first = height_, rows_last = 0;
    for (int c = 0; c < num_candidates; ++c) {
      const Candidate& cand = candidates[c];
      const int t = cand.triangle;
      const int i0 = triangles[3 * t], i1 = triangles[3 * t + 1],
                i2 = triangles[3 * t + 2];
      const float w0 = s.inv_z[i0], w1 = s.inv_z[i1], w2 = s.inv_z[i2];
      rows_first = std::min(rows_first, int(cand.y_min));
      rows_last = std::max(rows_last, 1 - cand.neg_y_max);
      const float x0 = vertices[i0].sx, y0 = vertices[i0].sy;
      const float x1 = vertices[i1].sx, y1 = vertices[i1].sy;
      const float x2 = vertices[i2].sx, y2 = vertices[i2].sy;
      const float area = cand.area;
      const int xa = cand.x_min, xb = -cand.neg_x_max;
      const int ya = cand.y_min, yb = -cand.neg_y_max;
      const uint8_t label = triangle_labels_[t];
      const float inv_area = 1.0f / area;
      // Edge functions E_ab(p) = (xb - xa)(py - ya) - (yb - ya)(px - xa),
      // normalized so that they are barycentric coordinates; each is
      // evaluated relative to a vertex of its edge for precision.
      const float a12 = -(y2 - y1) * inv_area, b12 = (x2 - x1) * inv_area;
      const float a20 = -(y0 - y2) * inv_area, b20 = (x0 - x2) * inv_area;
      const float a01 = -(y1 - y0) * inv_area, b01 = (x1 - x0) * inv_area;
      // Shades pixel centres (px, py) where `valid`, given their barycentric
      // coordinates and their depth-buffer values dst, without
      // data-dependent branches; returns the new depth-buffer values.
      auto shade = [&](auto px, auto py, auto l0, auto l1, auto l2, auto valid,
                       auto dst) __attribute__((always_inline)) {
        using V = decltype(px);
        using Mask = decltype(valid);
        constexpr int kLanes = sizeof(V) / sizeof(float);
        const V w = l0 * w0 + l1 * w1 + l2 * w2;
        // Within float round-off of an edge, decide exactly: snapped
        // coordinates make the unnormalized edge functions exact in double.
        // Elsewhere no lambda is zero (nor NaN: coordinates are clamped and
        // the area is not 0), so lambda < 0 is a set sign bit.
        const V d01 = Abs(l0) < Abs(l1) ? Abs(l0) : Abs(l1);
        const Mask near_edge = (d01 < Abs(l2) ? d01 : Abs(l2)) < kEdgeEpsilon;
        Mask outside = ((Mask)l0 | (Mask)l1 | (Mask)l2) >> 31;
        if (Any(near_edge)) {
          for (int k = 0; k < kLanes; ++k) {
            if (near_edge[k]) {
              outside[k] =
                  ExactlyInside(x0, y0, x1, y1, x2, y2, area, px[k], py[k])
                      ? 0
                      : -1;
            }
          }
        }
        const Mask pass = ~outside & valid & (w <= near_w) & (w >= far_w);
        if (kLabels) {
          const Mask mask = pass & (w > dst);
          for (int k = 0; k < kLanes; ++k) {
            if (mask[k]) {
              s.label[size_t(py[k]) * stride + size_t(px[k])] = label;
            }
          }
        }
        // The depth test: dst holds 0 or earlier w > 0, so this is
        // pass & (w > dst) ? w : dst.
        const V fragment = (V)(pass & (Mask)w);
        return dst > fragment ? dst : fragment;
      };
      // Four pixels of row y from x (the depth buffer has 4 floats of
      // padding); lanes beyond are written back unchanged.
      auto shade_row = [&](int x, int y, auto px, auto l0, auto l1, auto l2,
                           auto valid) __attribute__((always_inline)) {
        using V = decltype(px);
        float* row = depth + y * stride + x;
        V dst;
        std::memcpy(&dst, row, sizeof(dst));
        const V out = shade(px, V{} + float(y), l0, l1, l2, valid, dst);
        std::memcpy(row, &out, sizeof(out));
      };
      const Vec4 lane = {0.0f, 1.0f, 2.0f, 3.0f};
      const Vec8 lane8 = {0.0f, 1.0f, 2.0f, 3.0f, 4.0f, 5.0f, 6.0f, 7.0f};
      // Narrow boxes are cheaper to test pixel by pixel, in chunks of four
      // pixel centres whose terms a_k (px - x_k) are the same for every
      // chunk; lambda_k = a_k (px - x_k) + b_k (py - y_k).
      if (xa == xb) {
        // One column: four rows at a time (the depth buffer has 3 rows of
        // padding).
        const float e0 = a12 * (float(xa) - x1), e1 = a20 * (float(xa) - x2),
                    e2 = a01 * (float(xa) - x0);
        const Vec4 px = Vec4{} + float(xa);
        for (int y = ya; y <= yb; y += 4) {
          const Vec4 py = float(y) + lane;
          float* p = depth + y * stride + xa;
          const Vec4 dst = {p[0], p[stride], p[2 * stride], p[3 * stride]};
          const Vec4 out =
              shade(px, py, e0 + b12 * (py - y1), e1 + b20 * (py - y2),
                    e2 + b01 * (py - y0), py <= float(yb), dst);
          p[0] = out[0];
          p[stride] = out[1];
          p[2 * stride] = out[2];
          p[3 * stride] = out[3];
        }
        continue;
      }
      if (kWide && xb - xa == 1) {
        // Two columns: four rows at a time, in eight lanes.
        const Vec8 px =
            float(xa) + Vec8{0.0f, 1.0f, 0.0f, 1.0f, 0.0f, 1.0f, 0.0f, 1.0f};
        const Vec8 e0 = a12 * (px - x1), e1 = a20 * (px - x2),
                   e2 = a01 * (px - x0);
        for (int y = ya; y <= yb; y += 4) {
          const Vec8 py =
              float(y) + Vec8{0.0f, 0.0f, 1.0f, 1.0f, 2.0f, 2.0f, 3.0f, 3.0f};
          float* p = depth + y * stride + xa;
          const Vec4 top = (Vec4)__builtin_shufflevector(
              LoadLow(p), LoadLow(p + stride), 0, 2);
          const Vec4 bottom = (Vec4)__builtin_shufflevector(
              LoadLow(p + 2 * stride), LoadLow(p + 3 * stride), 0, 2);
          const Vec8 dst =
              __builtin_shufflevector(top, bottom, 0, 1, 2, 3, 4, 5, 6, 7);
          const Vec8 out =
              shade(px, py, e0 + b12 * (py - y1), e1 + b20 * (py - y2),
                    e2 + b01 * (py - y0), py <= float(yb), dst);
          const char* bytes = reinterpret_cast<const char*>(&out);
          std::memcpy(p, bytes, 8);
          std::memcpy(p + stride, bytes + 8, 8);
          std::memcpy(p + 2 * stride, bytes + 16, 8);
          std::memcpy(p + 3 * stride, bytes + 24, 8);
        }
        continue;
      }
      if (xb - xa == 1) {
        // Two columns: two rows at a time.
        const Vec4 px = float(xa) + Vec4{0.0f, 1.0f, 0.0f, 1.0f};
        const Vec4 e0 = a12 * (px - x1), e1 = a20 * (px - x2),
                   e2 = a01 * (px - x0);
        for (int y = ya; y <= yb; y += 2) {
          const Vec4 py = float(y) + Vec4{0.0f, 0.0f, 1.0f, 1.0f};
          float* p = depth + y * stride + xa;
          const Vec4 dst = (Vec4)__builtin_shufflevector(
              LoadLow(p), LoadLow(p + stride), 0, 2);
          const Vec4 out =
              shade(px, py, e0 + b12 * (py - y1), e1 + b20 * (py - y2),
                    e2 + b01 * (py - y0), py <= float(yb), dst);
          std::memcpy(p, &out, 8);
          std::memcpy(p + stride, reinterpret_cast<const char*>(&out) + 8, 8);
        }
        continue;
      }
      if (kWide && xb - xa < 4) {
        // Three or four columns: two rows at a time, four lanes each.
        const Vec8 px =
            float(xa) + Vec8{0.0f, 1.0f, 2.0f, 3.0f, 0.0f, 1.0f, 2.0f, 3.0f};
        const Vec8 e0 = a12 * (px - x1), e1 = a20 * (px - x2),
                   e2 = a01 * (px - x0);
        const Vec8i in_box = px <= float(xb);
        for (int y = ya; y <= yb; y += 2) {
          const Vec8 py =
              float(y) + Vec8{0.0f, 0.0f, 0.0f, 0.0f, 1.0f, 1.0f, 1.0f, 1.0f};
          float* p = depth + y * stride + xa;
          Vec4 top, bottom;
          std::memcpy(&top, p, sizeof(top));
          std::memcpy(&bottom, p + stride, sizeof(bottom));
          const Vec8 dst =
              __builtin_shufflevector(top, bottom, 0, 1, 2, 3, 4, 5, 6, 7);
          const Vec8 out =
              shade(px, py, e0 + b12 * (py - y1), e1 + b20 * (py - y2),
                    e2 + b01 * (py - y0), in_box & (py <= float(yb)), dst);
          const char* bytes = reinterpret_cast<const char*>(&out);
          std::memcpy(p, bytes, 16);
          std::memcpy(p + stride, bytes + 16, 16);
        }
        continue;
      }
      if (kWide && xb - xa < 8) {
        // One chunk of eight per row.
        const Vec8 px = float(xa) + lane8;
        const Vec8 e0 = a12 * (px - x1), e1 = a20 * (px - x2),
                   e2 = a01 * (px - x0);
        const Vec8i valid = px <= float(xb);
        for (int y = ya; y <= yb; ++y) {
          const float py = float(y);
          const float c0 = b12 * (py - y1);
          const float c1 = b20 * (py - y2);
          const float c2 = b01 * (py - y0);
          shade_row(xa, y, px, e0 + c0, e1 + c1, e2 + c2, valid);
        }
        continue;
      }
      if (xb - xa < 8) {
        // One or two chunks per row.
        const Vec4 px_a = float(xa) + lane, px_b = px_a + 4.0f;
        const Vec4 e0_a = a12 * (px_a - x1), e1_a = a20 * (px_a - x2),
                   e2_a = a01 * (px_a - x0);
        const Vec4 e0_b = a12 * (px_b - x1), e1_b = a20 * (px_b - x2),
                   e2_b = a01 * (px_b - x0);
        const Vec4i valid_a = px_a <= float(xb), valid_b = px_b <= float(xb);
        const bool two = xb - xa >= 4;
        for (int y = ya; y <= yb; ++y) {
          const float py = float(y);
          const float c0 = b12 * (py - y1);
          const float c1 = b20 * (py - y2);
          const float c2 = b01 * (py - y0);
          shade_row(xa, y, px_a, e0_a + c0, e1_a + c1, e2_a + c2, valid_a);
          if (two) {
            shade_row(xa + 4, y, px_b, e0_b + c0, e1_b + c1, e2_b + c2,
                      valid_b);
          }
        }
        continue;
      }
      // Reciprocals of the x slopes bound each row's span analytically, so
      // long thin triangles do not scan their whole bounding box.
      const float r12 = a12 == 0.0f ? 0.0f : 1.0f / a12;
      const float r20 = a20 == 0.0f ? 0.0f : 1.0f / a20;
      const float r01 = a01 == 0.0f ? 0.0f : 1.0f / a01;
      for (int y = ya; y <= yb; ++y) {
        const float py = float(y);
        const float c0 = b12 * (py - y1);
        const float c1 = b20 * (py - y2);
        const float c2 = b01 * (py - y0);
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
        if (kWide) {
          for (int x = x_begin; x <= x_end; x += 8) {
            const Vec8 px = float(x) + lane8;
            shade_row(x, y, px, a12 * (px - x1) + c0, a20 * (px - x2) + c1,
                      a01 * (px - x0) + c2, px <= float(x_end));
          }
          continue;
        }
        for (int x = x_begin; x <= x_end; x += 4) {
          const Vec4 px = float(x) + lane;
          shade_row(x, y, px, a12 * (px - x1) + c0, a20 * (px - x2) + c1,
                    a01 * (px - x0) + c2, px <= float(x_end));
        }
      }
    }
    s.rows_first = rows_first;
    s.rows_last = std::max(rows_first, rows_last);
    s.dirty_first = s.rows_first * stride;
    s.dirty_last = s.rows_last * stride;
  }

  // Four vertices that share their joints, in structure-of-arrays form.
  struct SkinGroup {
    int joints[kMaxInfluences];
    Vec4 x, y, z;                  // rest positions
    Vec4 weights[kMaxInfluences];  // per slot, one lane per vertex
  };

  std::vector<SkinGroup> groups_;
  std::array<size_t, kMaxInfluences + 1> group_ends_{};
  std::vector<int> triangles_;  // vertex indices as numbered in groups_
  std::vector<uint8_t> triangle_labels_;
  int num_vertices_ = 0;
  int max_joint_ = 0;
  int width_ = 0, height_ = 0;
  std::vector<Scratch> scratch_;
  CpuSimd simd_;
};

}  // namespace

std::string CpuSimdName(CpuSimd simd) {
  switch (simd) {
    case CpuSimd::kAuto:
      return "auto";
    case CpuSimd::kBaseline:
      return "baseline";
    case CpuSimd::kSse4:
      return "sse4";
    case CpuSimd::kAvx2:
      return "avx2";
  }
  return "?";
}

std::vector<CpuSimd> SupportedCpuSimd() {
  std::vector<CpuSimd> out = {CpuSimd::kBaseline};
#if defined(__x86_64__)
  __builtin_cpu_init();
  if (__builtin_cpu_supports("sse4.1")) out.push_back(CpuSimd::kSse4);
  if (__builtin_cpu_supports("avx2")) out.push_back(CpuSimd::kAvx2);
#endif
  return out;
}

CpuSimd ResolveCpuSimd(CpuSimd simd) {
  const std::vector<CpuSimd> supported = SupportedCpuSimd();
  if (simd == CpuSimd::kAuto) return supported.back();
  HT_CHECK(
      std::find(supported.begin(), supported.end(), simd) != supported.end(),
      "cpu renderer: this CPU cannot run the ", CpuSimdName(simd), " kernels");
  return simd;
}

std::unique_ptr<DepthRenderer> CreateCpuRenderer(const RendererOptions& options,
                                                 CpuSimd simd) {
  const std::string problem = options.Validate();
  HT_CHECK(problem.empty(), "renderer options: ", problem);
  return std::make_unique<CpuRenderer>(options, ResolveCpuSimd(simd));
}

}  // namespace handtrack
