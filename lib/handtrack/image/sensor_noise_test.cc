#include "handtrack/image/sensor_noise.h"

#include <gtest/gtest.h>

#include <cmath>

namespace handtrack {
namespace {

constexpr float kBg = 10.0f;

// A plane at depth z0 tilted by `angle` about the camera's y axis, covering
// the columns [x0, x1) (background elsewhere).
DepthImage Plane(const CameraIntrinsics& cam, double z0, double angle,
                 int x0 = 0, int x1 = -1) {
  if (x1 < 0) x1 = cam.width;
  DepthImage d(cam.width, cam.height, kBg);
  const Eigen::Vector3d n(std::sin(angle), 0.0, -std::cos(angle));
  const Eigen::Vector3d c(0, 0, z0);
  for (int y = 0; y < cam.height; ++y) {
    for (int x = x0; x < x1; ++x) {
      const Eigen::Vector3d ray = cam.BackProject(x, y, 1.0);
      d(x, y) = float(n.dot(c) / n.dot(ray));
    }
  }
  return d;
}

TEST(SensorNoise, NoneLeavesTheImageAlone) {
  CameraIntrinsics cam;
  DepthImage d = Plane(cam, 1.0, 0.0, 100, 300);
  const DepthImage before = d;
  ApplySensorNoise(SensorNoise::None(), cam, kBg, 1, 0, &d);
  EXPECT_EQ(d, before);
}

TEST(SensorNoise, GaussianSigmaGrowsAsConfiguredAndDepthIsQuantized) {
  CameraIntrinsics cam;
  SensorNoise noise;
  noise.sigma_0 = 0.001;
  noise.sigma_1 = 0.002;
  noise.flying_pixel_probability = 0.0;
  noise.dropout_probability = 0.0;
  for (double z : {1.0, 3.0}) {
    DepthImage d = Plane(cam, z, 0.0);
    const DepthImage clean = d;
    ApplySensorNoise(noise, cam, kBg, 7, 0, &d);
    double sum = 0, sum_sq = 0;
    long n = 0;
    for (size_t i = 0; i < d.size(); ++i) {
      const float v = d.data()[i];
      ASSERT_NE(v, kBg);
      EXPECT_NEAR(std::round(v * 1000.0) / 1000.0, v, 1e-6);
      const double e = v - clean.data()[i];
      sum += e;
      sum_sq += e * e;
      ++n;
    }
    const double sigma = std::sqrt(sum_sq / n - (sum / n) * (sum / n));
    const double expected =
        std::sqrt(std::pow(0.001 + 0.002 * z, 2) + 1e-6 / 12);
    EXPECT_NEAR(sigma, expected, 0.05 * expected) << z;
  }
}

TEST(SensorNoise, FlyingPixelsOnlyAtEdgesAndDropoutsNextToBackground) {
  CameraIntrinsics cam;
  SensorNoise noise;
  noise.sigma_0 = noise.sigma_1 = 0.0;
  noise.quantization = 0.0;
  noise.dropout_probability = 0.0;
  noise.flying_pixel_probability = 1.0;
  // A near plane over a far one: an edge between columns 199 and 200.
  DepthImage d = Plane(cam, 1.0, 0.0);
  const DepthImage near = Plane(cam, 0.8, 0.0);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < 200; ++x) d(x, y) = near(x, y);
  for (int y = 0; y < cam.height; ++y) d(cam.width - 1, y) = kBg;
  const DepthImage clean = d;
  ApplySensorNoise(noise, cam, kBg, 3, 0, &d);
  for (int y = 1; y + 1 < cam.height; ++y) {
    for (int x = 0; x < cam.width; ++x) {
      const bool edge = x == 199 || x == 200;
      if (x == cam.width - 2) {
        EXPECT_EQ(d(x, y), kBg);  // next to background: no return
      } else if (!edge && x != cam.width - 1) {
        EXPECT_NEAR(d(x, y), clean(x, y), 1e-6);
      } else if (edge) {
        EXPECT_GE(d(x, y), 0.8f * 0.99f);
        EXPECT_LE(d(x, y), 1.0f * 1.01f);
      }
    }
  }
}

TEST(SensorNoise, GrazingSurfacesLosePixels) {
  CameraIntrinsics cam;
  SensorNoise noise;
  noise.dropout_probability = 0.0;
  auto lost = [&](double angle) {
    DepthImage d = Plane(cam, 1.5, angle, 150, 350);
    ApplySensorNoise(noise, cam, kBg, 5, 0, &d);
    long dropped = 0, total = 0;
    for (int y = 10; y < cam.height - 10; ++y)
      for (int x = 160; x < 340; ++x) {
        ++total;
        dropped += d(x, y) == kBg;
      }
    return double(dropped) / total;
  };
  EXPECT_LT(lost(0.0), 0.001);
  EXPECT_GT(lost(80.0 * M_PI / 180.0), 0.15);
  EXPECT_LT(lost(45.0 * M_PI / 180.0), 0.001);
}

TEST(SensorNoise, DeterministicPerSeedAndStream) {
  CameraIntrinsics cam;
  SensorNoise noise;
  DepthImage a = Plane(cam, 1.0, 0.3, 50, 400), b = a, c = a;
  ApplySensorNoise(noise, cam, kBg, 11, 2, &a);
  ApplySensorNoise(noise, cam, kBg, 11, 2, &b);
  ApplySensorNoise(noise, cam, kBg, 11, 3, &c);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

}  // namespace
}  // namespace handtrack
