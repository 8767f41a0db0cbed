#include "handtrack/track/roi.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <vector>

#include "handtrack/dataset/test_data.h"
#include "handtrack/hand/skeleton.h"
#include "handtrack/image/depth_image.h"
#include "handtrack/train/train_segmenter.h"
#include "handtrack/util/random.h"

namespace handtrack {
namespace {

constexpr float kBg = 10.0f;

const CameraIntrinsics& Camera() {
  static const CameraIntrinsics camera = ResolveCamera("kinect_v2");
  return camera;
}

// A full noisy frame of a hand with forearm, and its ground truth.
struct Frame {
  DepthImage depth;
  LabelImage labels;
  Eigen::Vector3d hand_center;  // mean of the visible hand pixels' points
  Eigen::Vector3d joint_mean;   // mean of the 21 keypoints
  Eigen::Vector3d wrist;
  long hand_pixels = 0;
};

// Near-frontal hands within 1.5 m (as in segmenter_test.cc), or between
// near and far metres.
std::vector<Frame> Frames(long begin, long end, double near = 0.0,
                          double far = 0.0) {
  const GeneratorInputs in = TestGeneratorInputs(0, true);
  GeneratorOptions o = SmallTestOptions(true);
  o.full_frames = true;
  if (far > 0) {
    o.prior.near_depth = near;
    o.prior.far_depth = far;
  }
  std::vector<Frame> frames;
  GenerateSamples(
      in, o, begin, end, [&](long, const std::vector<TrainingSample>& samples) {
        for (const auto& t : samples) {
          Frame f;
          f.depth = t.frame_depth;
          f.labels = t.frame_labels;
          f.joint_mean = t.joints.cast<double>().rowwise().mean();
          f.wrist = t.joints.col(0).cast<double>();
          Eigen::Vector3d sum = Eigen::Vector3d::Zero();
          for (int y = 0; y < f.depth.height(); ++y) {
            for (int x = 0; x < f.depth.width(); ++x) {
              if (f.labels(x, y) < kLabelPalm || f.depth(x, y) >= kBg) {
                continue;
              }
              sum += in.camera.BackProject(x, y, f.depth(x, y));
              ++f.hand_pixels;
            }
          }
          f.hand_center = sum / double(f.hand_pixels);
          frames.push_back(std::move(f));
        }
      });
  return frames;
}

// A small hand/arm segmenter, trained once for all tests.
const SegmenterForest& Segmenter() {
  static const SegmenterForest forest = [] {
    std::vector<DepthImage> depths;
    std::vector<LabelImage> labels;
    for (Frame& f : Frames(0, 100)) {
      depths.push_back(std::move(f.depth));
      labels.push_back(std::move(f.labels));
    }
    SegmenterOptions options;
    options.forest.num_trees = 3;
    options.forest.max_depth = 12;
    return TrainSegmenter(depths, labels, Camera(), kBg, options);
  }();
  return forest;
}

const std::vector<Frame>& HeldOut() {
  static const std::vector<Frame> frames = Frames(500, 520);
  return frames;
}

// `frame` with its empty pixels filled by a plane through `point`, turned
// by `tilt_deg` about the camera's y axis, with 3 mm Gaussian noise; the
// plane is invalid where nearer than 0.3 m or beyond the camera's range.
DepthImage WithWall(const DepthImage& frame, const Eigen::Vector3d& point,
                    double tilt_deg, uint64_t seed) {
  const CameraIntrinsics& c = Camera();
  const double t = tilt_deg * M_PI / 180.0;
  const Eigen::Vector3d n(std::sin(t), 0.0, std::cos(t));
  const double d = n.dot(point);
  Rng rng(seed);
  DepthImage out = frame;
  for (int y = 0; y < c.height; ++y) {
    for (int x = 0; x < c.width; ++x) {
      const Eigen::Vector3d ray((x - c.cx) / c.fx, (y - c.cy) / c.fy, 1.0);
      const double z = d / n.dot(ray) + rng.Normal(0.0, 0.003);
      if (out(x, y) >= kBg && z > 0.3 && z < c.max_depth) out(x, y) = float(z);
    }
  }
  return out;
}

// Share of the frame's hand pixels that the RoI keeps: inside B and within
// r2 of x.
double HandShareKept(const Frame& f, const Roi& roi,
                     const RoiOptions& options) {
  const CameraIntrinsics& c = Camera();
  long kept = 0;
  for (int y = 0; y < c.height; ++y) {
    for (int x = 0; x < c.width; ++x) {
      if (f.labels(x, y) < kLabelPalm || f.depth(x, y) >= kBg) continue;
      const bool inside = x + 0.5 > roi.box.x_min && x + 0.5 < roi.box.x_max &&
                          y + 0.5 > roi.box.y_min && y + 0.5 < roi.box.y_max;
      kept +=
          inside && (c.BackProject(x, y, f.depth(x, y)) - roi.center).norm() <=
                        options.keep_radius;
    }
  }
  return double(kept) / double(f.hand_pixels);
}

// A point 5-10 cm from `p` in a random direction.
Eigen::Vector3d Perturbed(const Eigen::Vector3d& p, uint64_t stream) {
  Rng rng(11, stream);
  const Eigen::Vector3d dir =
      Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()).normalized();
  return p + rng.Uniform(0.05, 0.10) * dir;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

TEST(Roi, LocalizesTheHandFromARoughLocation) {
  const RoiOptions options;
  std::vector<double> errors, joint_errors, shares;
  for (size_t i = 0; i < HeldOut().size(); ++i) {
    const Frame& f = HeldOut()[i];
    const Roi roi = ExtractRoi(f.depth, Camera(), Segmenter(), kBg,
                               Perturbed(f.wrist, i), options);
    ASSERT_TRUE(roi.found) << "frame " << i << ": " << roi.reason;
    EXPECT_GE(roi.hand_mass, options.min_hand_mass);
    errors.push_back((roi.center - f.hand_center).norm());
    joint_errors.push_back((roi.center - f.joint_mean).norm());
    shares.push_back(HandShareKept(f, roi, options));
  }
  const long near = std::count_if(errors.begin(), errors.end(),
                                  [](double e) { return e < 0.03; });
  const long whole = std::count_if(shares.begin(), shares.end(),
                                   [](double s) { return s > 0.95; });
  std::printf(
      "x - hand pixel centroid: median %.1f mm, max %.1f mm; x - keypoint "
      "mean: median %.1f mm; hand pixels kept: median %.3f, min %.3f\n",
      1e3 * Median(errors),
      1e3 * *std::max_element(errors.begin(), errors.end()),
      1e3 * Median(joint_errors), Median(shares),
      *std::min_element(shares.begin(), shares.end()));
  EXPECT_LT(Median(errors), 0.02);
  EXPECT_GE(near, long(0.9 * errors.size()));
  EXPECT_GE(whole, long(0.9 * shares.size()));
}

TEST(Roi, DetectsTheHandInFrontOfAWall) {
  const RoiOptions options;
  long near = 0, near_clean = 0;
  for (size_t i = 0; i < HeldOut().size(); ++i) {
    const Frame& f = HeldOut()[i];
    Rng rng(5, i);
    const double behind = rng.Uniform(0.5, 1.0);
    const double tilt = rng.Uniform(-30.0, 30.0);
    const DepthImage cluttered = WithWall(
        f.depth, f.hand_center + Eigen::Vector3d(0, 0, behind), tilt, i);
    const Roi roi = ExtractRoi(cluttered, Camera(), Segmenter(), kBg,
                               std::nullopt, options);
    near += roi.found && (roi.center - f.hand_center).norm() < 0.05;
    if (i < 4) {
      // The segmenter's threads do not change the result.
      const Roi threaded = ExtractRoi(cluttered, Camera(), Segmenter(), kBg,
                                      std::nullopt, options, 2);
      EXPECT_EQ(threaded.found, roi.found);
      EXPECT_EQ(threaded.center, roi.center);
      EXPECT_EQ(threaded.hand_mass, roi.hand_mass);
      EXPECT_EQ(threaded.search_pixels, roi.search_pixels);
      EXPECT_TRUE(threaded.tile == roi.tile);
    }
    const Roi clean =
        ExtractRoi(f.depth, Camera(), Segmenter(), kBg, std::nullopt, options);
    near_clean += clean.found && (clean.center - f.hand_center).norm() < 0.05;
  }
  const long n = long(HeldOut().size());
  std::printf("detected within 5 cm: %ld of %ld before a wall, %ld alone\n",
              near, n, near_clean);
  EXPECT_GE(near, n - n / 10);
  EXPECT_GE(near_clean, n - n / 10);
}

TEST(Roi, DetectsFarHandsOnTheFineGrid) {
  // Hands 4-4.5 m away cover a few cells of the coarse detect_stride
  // grid, where the segmenter sees too little of them; the finer second
  // grid finds them.
  const std::vector<Frame> far = Frames(600, 640, 4.0, 4.5);
  RoiOptions coarse_only;
  coarse_only.detect_fine_stride = 0;
  const RoiOptions options;
  long coarse = 0, fine = 0;
  for (const Frame& f : far) {
    const Roi a = ExtractRoi(f.depth, Camera(), Segmenter(), kBg, std::nullopt,
                             coarse_only);
    coarse += a.found && (a.center - f.hand_center).norm() < 0.05;
    const Roi b =
        ExtractRoi(f.depth, Camera(), Segmenter(), kBg, std::nullopt, options);
    fine += b.found && (b.center - f.hand_center).norm() < 0.05;
  }
  const long n = long(far.size());
  std::printf(
      "far hands detected within 5 cm: %ld of %ld coarse only, %ld "
      "with the fine grid\n",
      coarse, n, fine);
  EXPECT_GE(fine, n - n / 10);
  EXPECT_GT(fine, coarse);
}

TEST(Roi, ReportsFramesWithoutAHand) {
  const CameraIntrinsics& c = Camera();
  const RoiOptions options;
  const Eigen::Vector3d ahead(0.0, 0.0, 1.0);
  std::vector<std::pair<std::string, DepthImage>> frames;
  frames.emplace_back("empty", DepthImage(c.width, c.height, kBg));
  frames.emplace_back(
      "all NaN",
      DepthImage(c.width, c.height, std::numeric_limits<float>::quiet_NaN()));
  DepthImage junk(c.width, c.height, 0.0f);
  for (size_t i = 0; i < junk.size(); ++i) {
    const float values[] = {0.0f, -1.0f, std::numeric_limits<float>::infinity(),
                            std::numeric_limits<float>::quiet_NaN(), 20.0f};
    junk.pixels()[i] = values[i % 5];
  }
  frames.emplace_back("invalid values", junk);
  for (double tilt : {0.0, 40.0, 70.0}) {
    frames.emplace_back(StrCat("plane tilted ", tilt),
                        WithWall(DepthImage(c.width, c.height, kBg),
                                 Eigen::Vector3d(0, 0, 1.2), tilt, 3));
  }
  for (const auto& [name, frame] : frames) {
    for (bool given : {false, true}) {
      const std::optional<Eigen::Vector3d> x_hat =
          given ? std::optional<Eigen::Vector3d>(Eigen::Vector3d(0, 0, 1.2))
                : std::nullopt;
      Roi roi;
      ASSERT_NO_THROW(
          roi = ExtractRoi(frame, c, Segmenter(), kBg, x_hat, options));
      EXPECT_FALSE(roi.found)
          << name << (given ? " with" : " without") << " x_hat";
      EXPECT_FALSE(roi.reason.empty()) << name;
      std::printf("%s, %s x_hat: %s\n", name.c_str(),
                  given ? "with" : "without", roi.reason.c_str());
    }
  }
  EXPECT_EQ(
      ExtractRoi(frames[0].second, c, Segmenter(), kBg, ahead, options).reason,
      "no valid depth");
  // A hand frame, but x_hat far from the hand, or behind the camera.
  const Frame& f = HeldOut()[0];
  for (const Eigen::Vector3d& x_hat :
       {Eigen::Vector3d(f.hand_center + Eigen::Vector3d(0.6, 0.0, 0.0)),
        Eigen::Vector3d(f.hand_center + Eigen::Vector3d(0.0, 0.0, 0.8)),
        Eigen::Vector3d(0.0, 0.0, -1.0)}) {
    const Roi roi = ExtractRoi(f.depth, c, Segmenter(), kBg, x_hat, options);
    EXPECT_FALSE(roi.found) << x_hat.transpose();
    EXPECT_FALSE(roi.reason.empty());
    std::printf("x_hat at (%.2f, %.2f, %.2f): %s\n", x_hat.x(), x_hat.y(),
                x_hat.z(), roi.reason.c_str());
  }
  EXPECT_THROW(Roi().View(c), Error);
}

TEST(Roi, RejectsAFrameOfTheWrongSizeAndANonFiniteXHat) {
  const DepthImage frame(100, 80, kBg);
  try {
    ExtractRoi(frame, Camera(), Segmenter(), kBg, std::nullopt, RoiOptions());
    FAIL() << "no throw";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("100x80"), std::string::npos) << what;
    EXPECT_NE(what.find("512x424"), std::string::npos) << what;
  }
  const Eigen::Vector3d nan(std::nan(""), 0.0, 1.0);
  EXPECT_THROW(ExtractRoi(HeldOut()[0].depth, Camera(), Segmenter(), kBg, nan,
                          RoiOptions()),
               Error);
}

TEST(Roi, TileIsTheBoxCroppedToTheKeepRadius) {
  const CameraIntrinsics& c = Camera();
  for (int size : {64, 128}) {
    RoiOptions options;
    options.size = size;
    options.fill_passes = 0;  // hole filling: see the next test
    const Frame& f = HeldOut()[1];
    // A wall close behind the hand (so that r2 cuts it), and invalid values
    // in the caller's frame: read as z_bg, left in place.
    DepthImage frame =
        WithWall(f.depth, f.hand_center + Eigen::Vector3d(0, 0, 0.15), 0, 1);
    for (size_t i = 0; i < frame.size(); i += 97) {
      const float values[] = {0.0f, -0.5f, std::nanf(""),
                              std::numeric_limits<float>::infinity()};
      frame.pixels()[i] = values[(i / 97) % 4];
    }
    const DepthImage before = frame;
    const Roi roi =
        ExtractRoi(frame, c, Segmenter(), kBg, f.hand_center, options);
    ASSERT_TRUE(roi.found) << roi.reason;
    EXPECT_EQ(
        std::memcmp(frame.data(), before.data(), frame.size() * sizeof(float)),
        0);
    // B: square, about x's projection, box_half_size at x's depth.
    EXPECT_DOUBLE_EQ(roi.box.Width(), roi.box.Height());
    const Eigen::Vector2d uv = c.Project(roi.center);
    EXPECT_NEAR(0.5 * (roi.box.x_min + roi.box.x_max), uv.x() + 0.5, 1e-9);
    EXPECT_NEAR(0.5 * (roi.box.y_min + roi.box.y_max), uv.y() + 0.5, 1e-9);
    EXPECT_NEAR(0.5 * roi.box.Width() * roi.center.z() / c.fx,
                options.box_half_size, 1e-9);
    const RenderView view = roi.View(c);
    EXPECT_EQ(view.box, roi.box);
    ASSERT_EQ(view.width, size);
    ASSERT_EQ(view.height, size);
    ASSERT_EQ(roi.tile.width(), size);
    ASSERT_EQ(roi.tile.height(), size);
    // The tile is CropNearest of the (sanitized) frame on B, with the
    // points farther than r2 from x set to z_bg. Back-projected through
    // the tile's own camera, a sample lies within half a source pixel of
    // its source point.
    DepthImage clean = frame;
    SanitizeDepth(clean, kBg, c.max_depth);
    const DepthImage crop = CropNearest(clean, roi.box, size, size, kBg);
    const CameraIntrinsics tile_camera = view.OutputCamera();
    long kept = 0, cut = 0;
    for (int b = 0; b < size; ++b) {
      for (int a = 0; a < size; ++a) {
        const float z = crop(a, b);
        const float t = roi.tile(a, b);
        ASSERT_FALSE(std::isnan(t));
        if (z >= kBg) {
          EXPECT_EQ(t, kBg);
          continue;
        }
        const double d = (tile_camera.BackProject(a, b, z) - roi.center).norm();
        const double slack = z / c.fx;
        if (d < options.keep_radius - slack) {
          EXPECT_EQ(t, z) << a << ", " << b;
          ++kept;
        } else if (d > options.keep_radius + slack) {
          EXPECT_EQ(t, kBg) << a << ", " << b;
          ++cut;
        }
      }
    }
    EXPECT_GT(kept, size * size / 20);
    EXPECT_GT(cut, size * size / 20);
    // Deterministic.
    const Roi again =
        ExtractRoi(frame, c, Segmenter(), kBg, f.hand_center, options);
    EXPECT_EQ(again.center, roi.center);
    EXPECT_EQ(again.tile, roi.tile);
  }
}

// Sensor dropouts are filled before the tile is sampled: a frame with 10 %
// of its pixels dropped gives nearly the tile of the intact frame. Filling
// also rounds off concave and jagged silhouette edges, so an intact hand
// grows a little (docs/roi.md).
TEST(Roi, FillsDropoutsBeforeSamplingTheTile) {
  const CameraIntrinsics& c = Camera();
  const Frame& f = HeldOut()[1];
  RoiOptions off;
  off.fill_passes = 0;
  const RoiOptions on;  // the defaults fill
  auto foreground = [](const Roi& roi) {
    long n = 0;
    for (float z : roi.tile.pixels()) n += z < kBg;
    return double(n);
  };
  auto extract = [&](const DepthImage& depth, const RoiOptions& options) {
    Roi roi = ExtractRoi(depth, c, Segmenter(), kBg, f.hand_center, options);
    EXPECT_TRUE(roi.found) << roi.reason;
    return roi;
  };
  DepthImage dropped = f.depth;
  Rng rng(17);
  for (float& z : dropped.pixels()) {
    if (z < kBg && rng.Uniform() < 0.1) z = 0.0f;
  }
  const double intact = foreground(extract(f.depth, off));
  const double intact_filled = foreground(extract(f.depth, on));
  const double holes = foreground(extract(dropped, off));
  const double filled = foreground(extract(dropped, on));
  std::printf(
      "tile foreground: intact %.0f (filled %.0f), 10%% dropped %.0f (filled "
      "%.0f)\n",
      intact, intact_filled, holes, filled);
  EXPECT_LT(holes, 0.95 * intact);
  EXPECT_NEAR(filled, intact_filled, 0.02 * intact);
  EXPECT_GE(intact_filled, intact);
  EXPECT_LT(intact_filled, 1.1 * intact);
  // The unfilled tile (the reinitializer's input) is the tile without
  // filling, on the same box.
  const Roi with = extract(dropped, on), without = extract(dropped, off);
  EXPECT_EQ(with.box, without.box);
  EXPECT_EQ(with.unfilled_tile, without.tile);
  EXPECT_EQ(without.unfilled_tile, without.tile);
  EXPECT_NE(with.tile, with.unfilled_tile);
}

TEST(RoiOptions, ValidateRejectsBadOptions) {
  EXPECT_EQ(RoiOptions().Validate(), "");
  auto bad = [](auto&& change) {
    RoiOptions o;
    change(o);
    return o.Validate();
  };
  EXPECT_NE(bad([](RoiOptions& o) { o.size = 4; }), "");
  EXPECT_NE(bad([](RoiOptions& o) { o.keep_radius = 0.4; }), "");
  EXPECT_NE(bad([](RoiOptions& o) { o.keep_radius = 0; }), "");
  EXPECT_NE(bad([](RoiOptions& o) { o.search_radius = std::nan(""); }), "");
  EXPECT_NE(bad([](RoiOptions& o) { o.window = 0; }), "");
  EXPECT_NE(bad([](RoiOptions& o) { o.window_depth = -1; }), "");
  EXPECT_NE(bad([](RoiOptions& o) { o.box_half_size = 0; }), "");
  EXPECT_NE(bad([](RoiOptions& o) { o.localize_stride = 0; }), "");
  EXPECT_NE(bad([](RoiOptions& o) { o.detect_stride = 0; }), "");
  EXPECT_NE(bad([](RoiOptions& o) { o.detect_fine_stride = -1; }), "");
  EXPECT_NE(bad([](RoiOptions& o) { o.min_probability = 1; }), "");
  EXPECT_NE(bad([](RoiOptions& o) { o.min_hand_mass = -1; }), "");
  EXPECT_NE(bad([](RoiOptions& o) { o.min_pixels = 0; }), "");
  EXPECT_NE(bad([](RoiOptions& o) { o.protrusion_radius = 0; }), "");
  EXPECT_NE(bad([](RoiOptions& o) { o.protrusion_fraction = 0; }), "");
  EXPECT_NE(bad([](RoiOptions& o) { o.fill_passes = -1; }), "");
  EXPECT_NE(bad([](RoiOptions& o) { o.fill_min_neighbours = 0; }), "");
  EXPECT_NE(bad([](RoiOptions& o) { o.keep_radius = 0.3; }).find("keep_radius"),
            std::string::npos);
  RoiOptions o;
  o.size = 4;
  EXPECT_THROW(ExtractRoi(HeldOut()[0].depth, Camera(), Segmenter(), kBg,
                          std::nullopt, o),
               Error);
}

// Prints the time per frame (not asserted: it depends on the machine).
TEST(Roi, TimePerFrame) {
  const RoiOptions options;
  for (bool given : {true, false}) {
    double ms = 0;
    long n = 0;
    for (int rep = 0; rep < 5; ++rep) {
      for (size_t i = 0; i < HeldOut().size(); ++i) {
        const Frame& f = HeldOut()[i];
        const std::optional<Eigen::Vector3d> x_hat =
            given ? std::optional<Eigen::Vector3d>(Perturbed(f.wrist, i))
                  : std::nullopt;
        const auto start = std::chrono::steady_clock::now();
        const Roi roi =
            ExtractRoi(f.depth, Camera(), Segmenter(), kBg, x_hat, options);
        ms += std::chrono::duration<double, std::milli>(
                  std::chrono::steady_clock::now() - start)
                  .count();
        ++n;
        EXPECT_TRUE(roi.found);
      }
    }
    std::printf(
        "ExtractRoi %s x_hat: %.2f ms per 512x424 frame (one thread; "
        "segmenter 3 trees, depth 12)\n",
        given ? "with" : "without", ms / n);
  }
}

}  // namespace
}  // namespace handtrack
