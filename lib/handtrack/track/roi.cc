#include "handtrack/track/roi.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "handtrack/image/depth_image.h"
#include "handtrack/learn/depth_feature.h"
#include "handtrack/util/error.h"
#include "handtrack/util/parallel.h"

namespace handtrack {
namespace {

// Window search grid: cells per window side (x, y) and per window depth
// half-extent (z); each axis has at most kMaxCells cells (coarser cells for
// the whole-frame detector's wide point clouds).
constexpr double kCellsPerWindow = 10.0;
constexpr double kCellsPerWindowDepth = 5.0;
constexpr int kMaxCells = 64;
// Mean-shift steps re-centring the window on its weighted mean.
constexpr int kMeanShiftSteps = 3;

// Evaluated points and their weights (hand probability times metric
// footprint, m^2).
struct WeightedPoints {
  std::vector<Eigen::Vector3d> points;
  std::vector<double> weights;
};

struct Window {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double mass = 0.0;
};

// Rounds half away from zero; std::lround's library call dominated the
// protrusion test.
int Round(double v) { return int(v >= 0 ? v + 0.5 : v - 0.5); }

// The frame as the paper's pre-processing leaves it, without copying it:
// invalid depth (0, negative, NaN, infinite, beyond max_depth) reads z_bg.
struct CleanDepth {
  const DepthImage& frame;
  float z_bg;
  double max_depth;

  float operator()(int x, int y) const {
    const float z = frame(x, y);
    return z > 0 && z <= max_depth && z < z_bg ? z : z_bg;
  }
  int width() const { return frame.width(); }
  int height() const { return frame.height(); }
};

// Sum of the weights within the window about `center`, and their mean.
Window WindowAt(const WeightedPoints& data, const Eigen::Vector3d& center,
                const RoiOptions& options) {
  const double hx = 0.5 * options.window, hz = options.window_depth;
  Window w;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < data.points.size(); ++i) {
    const Eigen::Vector3d d = data.points[i] - center;
    if (std::abs(d.x()) > hx || std::abs(d.y()) > hx || std::abs(d.z()) > hz) {
      continue;
    }
    w.mass += data.weights[i];
    sum += data.weights[i] * data.points[i];
  }
  w.center = w.mass > 0 ? Eigen::Vector3d(sum / w.mass) : center;
  return w;
}

// The window of maximal mass: box sums of a binned 3D grid (a summed-volume
// table) give the best cell, then mean-shift steps move the window to the
// weighted mean of its points. x is that mean: the window's probability
// centroid, which is stable from frame to frame, unlike the grid's argmax.
Window BestWindow(const WeightedPoints& data, const RoiOptions& options) {
  Window best;
  if (data.points.empty()) return best;
  Eigen::Vector3d lo = data.points[0], hi = data.points[0];
  for (const auto& p : data.points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector3d base(options.window / kCellsPerWindow,
                             options.window / kCellsPerWindow,
                             options.window_depth / kCellsPerWindowDepth);
  const Eigen::Vector3d half(0.5 * options.window, 0.5 * options.window,
                             options.window_depth);
  Eigen::Vector3d cell;
  int n[3], h[3];
  for (int a = 0; a < 3; ++a) {
    cell[a] = std::max(base[a], (hi[a] - lo[a]) / (kMaxCells - 1));
    n[a] = std::min(kMaxCells, int((hi[a] - lo[a]) / cell[a]) + 1);
    h[a] = int(std::lround(half[a] / cell[a]));
  }
  // Summed-volume table with a zero border: s(i, j, k) sums cells < i, j, k.
  const int sx = n[0] + 1, sy = n[1] + 1, sz = n[2] + 1;
  std::vector<double> s(size_t(sx) * sy * sz, 0.0);
  auto at = [&](int i, int j, int k) -> double& {
    return s[(size_t(k) * sy + j) * sx + i];
  };
  for (size_t p = 0; p < data.points.size(); ++p) {
    int c[3];
    for (int a = 0; a < 3; ++a) {
      c[a] =
          std::clamp(int((data.points[p][a] - lo[a]) / cell[a]), 0, n[a] - 1);
    }
    at(c[0] + 1, c[1] + 1, c[2] + 1) += data.weights[p];
  }
  for (int k = 1; k < sz; ++k) {
    for (int j = 1; j < sy; ++j) {
      for (int i = 1; i < sx; ++i) {
        at(i, j, k) += at(i - 1, j, k) + at(i, j - 1, k) + at(i, j, k - 1) -
                       at(i - 1, j - 1, k) - at(i - 1, j, k - 1) -
                       at(i, j - 1, k - 1) + at(i - 1, j - 1, k - 1);
      }
    }
  }
  double best_mass = -1.0;
  int best_cell[3] = {0, 0, 0};
  for (int k = 0; k < n[2]; ++k) {
    const int k0 = std::max(0, k - h[2]), k1 = std::min(n[2], k + h[2] + 1);
    for (int j = 0; j < n[1]; ++j) {
      const int j0 = std::max(0, j - h[1]), j1 = std::min(n[1], j + h[1] + 1);
      for (int i = 0; i < n[0]; ++i) {
        const int i0 = std::max(0, i - h[0]), i1 = std::min(n[0], i + h[0] + 1);
        const double m = at(i1, j1, k1) - at(i0, j1, k1) - at(i1, j0, k1) -
                         at(i1, j1, k0) + at(i0, j0, k1) + at(i0, j1, k0) +
                         at(i1, j0, k0) - at(i0, j0, k0);
        if (m > best_mass) {  // first maximum in scan order: deterministic
          best_mass = m;
          best_cell[0] = i;
          best_cell[1] = j;
          best_cell[2] = k;
        }
      }
    }
  }
  Eigen::Vector3d center;
  for (int a = 0; a < 3; ++a)
    center[a] = lo[a] + (best_cell[a] + 0.5) * cell[a];
  best = WindowAt(data, center, options);
  for (int step = 0; step < kMeanShiftSteps && best.mass > 0; ++step) {
    const Window next = WindowAt(data, best.center, options);
    const bool converged = (next.center - best.center).norm() < 1e-4;
    best = next;
    if (converged) break;
  }
  // Report the mass of the window about the final centre.
  best.mass = WindowAt(data, best.center, options).mass;
  return best;
}

// Mean per-tree hand probability of each listed pixel of images[0].
// Pixels are independent (each sums its trees in order), so threads do not
// change the result.
std::vector<double> Probabilities(const SegmenterForest& segmenter,
                                  const std::vector<DepthImage>& images,
                                  float focal, float z_bg,
                                  const std::vector<Eigen::Vector2i>& pixels,
                                  int num_threads) {
  PixelData data(&images, {focal}, z_bg);
  for (const auto& p : pixels) data.Add({0, p.x(), p.y()});
  std::vector<double> out(pixels.size(), 0.0);
  ParallelFor(
      0, data.size(), num_threads,
      [&](long i, int) {
        for (const auto& tree : segmenter) {
          out[i] += tree.Leaf(data, i).Probability(kSegmenterHand);
        }
        out[i] /= double(segmenter.size());
      },
      64);
  return out;
}

// The protrusion test: does the pixel stand out from what lies around it?
// Opposite points of a ring of metric radius R about the pixel span a
// chord; on a plane, 1/z is affine in the image, so the plane's depth at
// the pixel is the harmonic mean of the chord's ends. A chord votes
// "behind" when that depth is more than `protrusion_depth` beyond the
// pixel. A chord with one end invalid or outside the image compares its
// other end with the pixel's own surface extrapolated there (1/z affine,
// its gradient from neighbours at R/8 on the same surface); a chord with
// both ends invalid votes behind, one with both outside abstains. A wall,
// floor or table fails at any tilt, also along its edges and the image's;
// a hand or arm in front of one (or of nothing) passes.
class Protrusion {
 public:
  Protrusion(const CleanDepth& depth, const CameraIntrinsics& camera,
             const RoiOptions& options)
      : depth_(depth), z_bg_(depth.z_bg), options_(options) {
    for (int k = 0; k < kRingPairs; ++k) {
      const double angle = M_PI * k / kRingPairs;
      ring_x_[k] = options.protrusion_radius * camera.fx * std::cos(angle);
      ring_y_[k] = options.protrusion_radius * camera.fy * std::sin(angle);
    }
    inner_x_ = options.protrusion_radius / 8 * camera.fx;
    inner_y_ = options.protrusion_radius / 8 * camera.fy;
  }

  // Pixel (x, y) must be valid.
  bool Passes(int x, int y) const {
    const float z = depth_(x, y);
    const double inverse_z = 1.0 / z;
    const double margin = options_.protrusion_depth;
    bool have_gradient = false;
    double gx = 0, gy = 0;  // d(1/z)/du, d(1/z)/dv
    int known = 0, behind = 0;
    for (int k = 0; k < kRingPairs; ++k) {
      const int dx = Round(ring_x_[k] * inverse_z);
      const int dy = Round(ring_y_[k] * inverse_z);
      const float a = At(x + dx, y + dy), b = At(x - dx, y - dy);
      if (a < 0 && b < 0) continue;  // both outside the image
      ++known;
      const bool a_valid = a >= 0 && a < z_bg_, b_valid = b >= 0 && b < z_bg_;
      if (a_valid && b_valid) {
        behind += 2.0 / (1.0 / a + 1.0 / b) > z + margin;
      } else if (a_valid || b_valid) {
        if (!have_gradient) {
          gx = InverseDepthSlope(x, y, Round(inner_x_ * inverse_z), 0);
          gy = InverseDepthSlope(x, y, 0, Round(inner_y_ * inverse_z));
          have_gradient = true;
        }
        const double sign = a_valid ? 1.0 : -1.0;
        // The surface's inverse depth at the valid end (<= 0: receding to
        // infinity, nothing can lie behind it).
        const double inverse = inverse_z + sign * (gx * dx + gy * dy);
        behind += inverse > 0 && (a_valid ? a : b) > 1.0 / inverse + margin;
      } else {
        ++behind;  // invalid, or invalid and outside
      }
    }
    return 4 * known >= kRingPairs &&
           behind >= options_.protrusion_fraction * known;
  }

 private:
  static constexpr int kRingPairs = 8;
  // Depth at (x, y), or -1 outside the image.
  float At(int x, int y) const {
    if (x < 0 || y < 0 || x >= depth_.width() || y >= depth_.height()) {
      return -1.0f;
    }
    return depth_(x, y);
  }
  // Slope of 1/z per pixel along (dx, dy) from the neighbours at +-(dx, dy)
  // that lie on the pixel's surface (within protrusion_depth); central
  // where both do, one-sided where one does, else 0.
  double InverseDepthSlope(int x, int y, int dx, int dy) const {
    const int steps = std::max(std::abs(dx), std::abs(dy));
    if (steps == 0) return 0.0;
    const float z = depth_(x, y);
    auto same = [&](float n) {
      return n >= 0 && n < z_bg_ && std::abs(n - z) < options_.protrusion_depth;
    };
    const float p = At(x + dx, y + dy), m = At(x - dx, y - dy);
    if (same(p) && same(m)) return (1.0 / p - 1.0 / m) / (2.0 * steps);
    if (same(p)) return (1.0 / p - 1.0 / z) / steps;
    if (same(m)) return (1.0 / z - 1.0 / m) / steps;
    return 0.0;
  }
  const CleanDepth& depth_;
  float z_bg_;
  const RoiOptions& options_;
  double ring_x_[kRingPairs], ring_y_[kRingPairs];
  double inner_x_, inner_y_;
};

// Weighs each point by its hand probability times its footprint on a
// fronto-parallel surface (area / focal^2 times z^2, m^2), and drops the
// points below min_probability.
WeightedPoints Weigh(WeightedPoints data, const std::vector<double>& prob,
                     double pixel_area_at_unit_depth,
                     const RoiOptions& options) {
  size_t kept = 0;
  data.weights.resize(prob.size());
  for (size_t i = 0; i < prob.size(); ++i) {
    if (!(prob[i] > options.min_probability)) continue;
    const double z = data.points[i].z();
    data.points[kept] = data.points[i];
    data.weights[kept++] = prob[i] * pixel_area_at_unit_depth * z * z;
  }
  data.points.resize(kept);
  data.weights.resize(kept);
  return data;
}

// Localizes the hand within r1 of x_hat.
Roi Localize(const CleanDepth& depth, const CameraIntrinsics& camera,
             const SegmenterForest& segmenter, const Eigen::Vector3d& x_hat,
             const RoiOptions& options, int num_threads) {
  Roi roi;
  roi.x_hat = x_hat;
  const float z_bg = depth.z_bg;
  const double r1 = options.search_radius;
  const int w = camera.width, h = camera.height;
  // Image bounds of the box about the sphere: x/z and y/z are monotone in
  // each coordinate, so their extremes over the box lie at its corners.
  int u0 = 0, v0 = 0, u1 = w - 1, v1 = h - 1;
  const double z_near = x_hat.z() - r1, z_far = x_hat.z() + r1;
  if (z_far <= 0) {
    roi.reason = "x_hat's search sphere lies behind the camera";
    return roi;
  }
  if (z_near > 0) {
    double a0 = 1e300, a1 = -1e300, b0 = 1e300, b1 = -1e300;
    for (double z : {z_near, z_far}) {
      for (double d : {-r1, r1}) {
        a0 = std::min(a0, (x_hat.x() + d) / z);
        a1 = std::max(a1, (x_hat.x() + d) / z);
        b0 = std::min(b0, (x_hat.y() + d) / z);
        b1 = std::max(b1, (x_hat.y() + d) / z);
      }
    }
    u0 = std::max(u0, int(std::floor(camera.fx * a0 + camera.cx)));
    u1 = std::min(u1, int(std::ceil(camera.fx * a1 + camera.cx)));
    v0 = std::max(v0, int(std::floor(camera.fy * b0 + camera.cy)));
    v1 = std::min(v1, int(std::ceil(camera.fy * b1 + camera.cy)));
  }
  if (u0 > u1 || v0 > v1) {
    roi.reason = "x_hat's search sphere lies outside the image";
    return roi;
  }
  // The segmenter sees only the sphere, the rest z_bg, as its training
  // frames showed only a hand and arm. Its input covers just the sphere's
  // bounds (pixel (x, y) at (x - u0, y - v0)): probes beyond read z_bg,
  // as they would in a whole masked frame.
  std::vector<DepthImage> work(1, DepthImage(u1 - u0 + 1, v1 - v0 + 1, z_bg));
  const int stride = options.localize_stride;
  std::vector<Eigen::Vector2i> pixels;  // in `work`
  WeightedPoints data;
  const double r1_sq = r1 * r1;
  for (int y = v0; y <= v1; ++y) {
    const double ray_y = (y - camera.cy) / camera.fy;
    for (int x = u0; x <= u1; ++x) {
      const float z = depth(x, y);
      if (z >= z_bg || std::abs(z - x_hat.z()) > r1) continue;
      const Eigen::Vector3d p((x - camera.cx) / camera.fx * z, ray_y * z, z);
      if ((p - x_hat).squaredNorm() > r1_sq) continue;
      work[0](x - u0, y - v0) = z;
      ++roi.search_pixels;
      if (x % stride == 0 && y % stride == 0) {
        pixels.emplace_back(x - u0, y - v0);
        data.points.push_back(p);
      }
    }
  }
  if (roi.search_pixels < options.min_pixels) {
    roi.reason = StrCat("no hand near x_hat: ", roi.search_pixels,
                        " valid pixels within r1 = ", r1, " m (min_pixels ",
                        options.min_pixels, ")");
    return roi;
  }
  if (options.localize_protrusion) {
    // Drop the evaluated pixels on large surfaces, and their stride x stride
    // blocks from the segmenter's input.
    const Protrusion protrusion(depth, camera, options);
    DepthImage& input = work[0];
    size_t kept = 0;
    for (size_t i = 0; i < pixels.size(); ++i) {
      const Eigen::Vector2i& p = pixels[i];
      if (protrusion.Passes(p.x() + u0, p.y() + v0)) {
        pixels[kept] = p;
        data.points[kept++] = data.points[i];
        continue;
      }
      for (int y = p.y(); y < std::min(input.height(), p.y() + stride); ++y) {
        for (int x = p.x(); x < std::min(input.width(), p.x() + stride); ++x) {
          input(x, y) = z_bg;
        }
      }
    }
    pixels.resize(kept);
    data.points.resize(kept);
    if (kept == 0) {
      roi.reason = StrCat("no hand near x_hat: the ", roi.search_pixels,
                          " valid pixels within r1 all lie on large surfaces");
      return roi;
    }
  }
  const std::vector<double> prob = Probabilities(
      segmenter, work, float(camera.fx), z_bg, pixels, num_threads);
  const double pixel_area = double(stride) * stride / (camera.fx * camera.fy);
  const Window best =
      BestWindow(Weigh(std::move(data), prob, pixel_area, options), options);
  roi.hand_mass = best.mass;
  roi.center = best.center;
  // Near a known hand (tracked, or just detected at min_hand_mass) a
  // weaker window will do.
  const double threshold = options.min_hand_mass * options.track_mass_fraction;
  if (!(best.mass >= threshold)) {
    roi.reason = StrCat("no hand near x_hat: best window holds ", best.mass,
                        " m^2 of hand probability (min_hand_mass ",
                        options.min_hand_mass, " x track_mass_fraction ",
                        options.track_mass_fraction, ")");
    return roi;
  }
  // B: square about x's projection (pixel centres are integer coordinates,
  // so the pixel-edge coordinate is u + 0.5).
  const Eigen::Vector2d uv = camera.Project(roi.center);
  const double half =
      options.box_half_size * 0.5 * (camera.fx + camera.fy) / roi.center.z();
  roi.box = {uv.x() + 0.5 - half, uv.y() + 0.5 - half, uv.x() + 0.5 + half,
             uv.y() + 0.5 + half};
  // The tiles: CropNearest's sampling of the box (hole-filled for `tile`),
  // then r2.
  const int s = options.size;
  roi.tile = DepthImage(s, s, z_bg);
  roi.unfilled_tile = DepthImage(s, s, z_bg);
  const double step = roi.box.Width() / s;
  const double r2_sq = options.keep_radius * options.keep_radius;
  const int bx0 = std::max(0, int(std::floor(roi.box.x_min)));
  const int by0 = std::max(0, int(std::floor(roi.box.y_min)));
  const int bx1 = std::min(w - 1, int(std::floor(roi.box.x_max)));
  const int by1 = std::min(h - 1, int(std::floor(roi.box.y_max)));
  DepthImage patch;  // pixels [bx0, bx1] x [by0, by1] of the frame
  if (bx0 <= bx1 && by0 <= by1) {
    patch = DepthImage(bx1 - bx0 + 1, by1 - by0 + 1, z_bg);
    for (int y = by0; y <= by1; ++y) {
      for (int x = bx0; x <= bx1; ++x) patch(x - bx0, y - by0) = depth(x, y);
    }
  }
  auto sample = [&](const DepthImage& source, DepthImage* tile) {
    for (int b = 0; b < s; ++b) {
      const int y = int(std::floor(roi.box.y_min + (b + 0.5) * step));
      if (y < by0 || y > by1) continue;
      for (int a = 0; a < s; ++a) {
        const int x = int(std::floor(roi.box.x_min + (a + 0.5) * step));
        if (x < bx0 || x > bx1) continue;
        const float z = source(x - bx0, y - by0);
        if (z >= z_bg) continue;
        if ((camera.BackProject(x, y, z) - roi.center).squaredNorm() <= r2_sq) {
          (*tile)(a, b) = z;
        }
      }
    }
  };
  sample(patch, &roi.unfilled_tile);
  if (options.fill_passes > 0 && patch.size() > 0) {
    FillDepthHoles(patch, z_bg, options.fill_passes,
                   options.fill_min_neighbours);
    sample(patch, &roi.tile);
  } else {
    roi.tile = roi.unfilled_tile;
  }
  roi.found = true;
  return roi;
}

// Whole-frame detection on a grid of stride s: returns the strongest
// window among the pixels that pass the protrusion test, weighted by the
// segmenter's hand probability.
Window Detect(const CleanDepth& depth, const CameraIntrinsics& camera,
              const SegmenterForest& segmenter, const RoiOptions& options,
              int s, int num_threads) {
  const float z_bg = depth.z_bg;
  const int gw = (camera.width + s - 1) / s, gh = (camera.height + s - 1) / s;
  const Box2d grid_box{0.0, 0.0, double(gw) * s, double(gh) * s};
  const CameraIntrinsics grid_camera = camera.Crop(grid_box, gw, gh);
  std::vector<DepthImage> grid(
      1, CropNearest(depth.frame, grid_box, gw, gh, z_bg));
  SanitizeDepth(grid[0], z_bg, depth.max_depth);
  const CleanDepth grid_depth{grid[0], z_bg, depth.max_depth};
  const Protrusion protrusion(grid_depth, grid_camera, options);
  DepthImage masked(gw, gh, z_bg);
  std::vector<Eigen::Vector2i> pixels;
  WeightedPoints data;
  for (int y = 0; y < gh; ++y) {
    for (int x = 0; x < gw; ++x) {
      const float z = grid[0](x, y);
      if (z >= z_bg || !protrusion.Passes(x, y)) continue;
      masked(x, y) = z;
      pixels.emplace_back(x, y);
      data.points.push_back(grid_camera.BackProject(x, y, z));
    }
  }
  grid[0] = std::move(masked);
  const std::vector<double> prob = Probabilities(
      segmenter, grid, float(grid_camera.fx), z_bg, pixels, num_threads);
  const double pixel_area = 1.0 / (grid_camera.fx * grid_camera.fy);
  return BestWindow(Weigh(std::move(data), prob, pixel_area, options), options);
}

}  // namespace

std::string RoiOptions::Validate() const {
  if (size < 8) return StrCat("size must be >= 8, got ", size);
  if (!(search_radius > 0)) {
    return StrCat("search_radius must be positive, got ", search_radius);
  }
  if (!(keep_radius > 0 && keep_radius < search_radius)) {
    return StrCat("need 0 < keep_radius < search_radius, got ", keep_radius,
                  " and ", search_radius);
  }
  if (!(window > 0) || !(window_depth > 0)) {
    return StrCat("window and window_depth must be positive, got ", window,
                  " and ", window_depth);
  }
  if (!(box_half_size > 0)) {
    return StrCat("box_half_size must be positive, got ", box_half_size);
  }
  if (localize_stride < 1 || detect_stride < 1) {
    return StrCat("localize_stride and detect_stride must be >= 1, got ",
                  localize_stride, " and ", detect_stride);
  }
  if (detect_fine_stride < 0) {
    return StrCat("detect_fine_stride must be >= 0, got ", detect_fine_stride);
  }
  if (!(min_probability >= 0 && min_probability < 1)) {
    return StrCat("min_probability must be in [0, 1), got ", min_probability);
  }
  if (!(min_hand_mass >= 0)) {
    return StrCat("min_hand_mass must be >= 0, got ", min_hand_mass);
  }
  if (!(track_mass_fraction > 0 && track_mass_fraction <= 1)) {
    return StrCat("track_mass_fraction must be in (0, 1], got ",
                  track_mass_fraction);
  }
  if (min_pixels < 1)
    return StrCat("min_pixels must be >= 1, got ", min_pixels);
  if (!(protrusion_radius > 0) || !(protrusion_depth > 0)) {
    return StrCat(
        "protrusion_radius and protrusion_depth must be positive, "
        "got ",
        protrusion_radius, " and ", protrusion_depth);
  }
  if (!(protrusion_fraction > 0 && protrusion_fraction <= 1)) {
    return StrCat("protrusion_fraction must be in (0, 1], got ",
                  protrusion_fraction);
  }
  if (fill_passes < 0) {
    return StrCat("fill_passes must be >= 0, got ", fill_passes);
  }
  if (fill_min_neighbours < 1 || fill_min_neighbours > 8) {
    return StrCat("fill_min_neighbours must be in 1..8, got ",
                  fill_min_neighbours);
  }
  return "";
}

RenderView Roi::View(const CameraIntrinsics& camera) const {
  HT_CHECK(found, "Roi::View: no RoI was found (", reason, ")");
  return {camera, box, tile.width(), tile.height()};
}

Roi ExtractRoi(const DepthImage& frame, const CameraIntrinsics& camera,
               const SegmenterForest& segmenter, float z_bg,
               const std::optional<Eigen::Vector3d>& x_hat,
               const RoiOptions& options, int num_threads) {
  const std::string problem = options.Validate();
  HT_CHECK(problem.empty(), "RoI options: ", problem);
  const std::string camera_problem = camera.Validate();
  HT_CHECK(camera_problem.empty(), "RoI camera: ", camera_problem);
  HT_CHECK(frame.width() == camera.width && frame.height() == camera.height,
           "RoI extraction: the frame is ", frame.width(), "x", frame.height(),
           " but camera '", camera.name, "' is ", camera.width, "x",
           camera.height);
  HT_CHECK(std::isfinite(z_bg) && z_bg > 0,
           "RoI extraction: z_bg must be "
           "positive and finite, got ",
           z_bg);
  HT_CHECK(!segmenter.empty(), "RoI extraction: the segmenter has no trees");
  HT_CHECK(!x_hat || x_hat->allFinite(),
           "RoI extraction: x_hat must be finite");
  const CleanDepth depth{frame, z_bg, camera.max_depth};
  bool any_valid = false;
  for (int y = 0; y < frame.height() && !any_valid; ++y) {
    for (int x = 0; x < frame.width() && !any_valid; ++x) {
      any_valid = depth(x, y) < z_bg;
    }
  }
  if (!any_valid) {
    Roi roi;
    roi.reason = "no valid depth";
    return roi;
  }
  if (x_hat) {
    return Localize(depth, camera, segmenter, *x_hat, options, num_threads);
  }
  Window detected = Detect(depth, camera, segmenter, options,
                           options.detect_stride, num_threads);
  auto weak = [&](const Window& w) {
    return !(w.mass >= options.min_hand_mass) || w.mass == 0;
  };
  if (weak(detected) && options.detect_fine_stride > 0 &&
      options.detect_fine_stride != options.detect_stride) {
    detected = Detect(depth, camera, segmenter, options,
                      options.detect_fine_stride, num_threads);
  }
  if (weak(detected)) {
    Roi roi;
    roi.reason = StrCat(
        "no hand detected: strongest window holds ", detected.mass,
        " m^2 of hand probability (min_hand_mass ", options.min_hand_mass, ")");
    return roi;
  }
  Roi roi =
      Localize(depth, camera, segmenter, detected.center, options, num_threads);
  if (!roi.found) roi.reason = "hand detected, but " + roi.reason;
  return roi;
}

}  // namespace handtrack
