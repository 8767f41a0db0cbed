#include "handtrack/geometry/camera.h"

#include <gtest/gtest.h>

namespace handtrack {
namespace {

TEST(CameraIntrinsics, ProjectInvertsBackProject) {
  CameraIntrinsics cam;
  const Eigen::Vector3d x = cam.BackProject(100.25, 50.5, 0.7);
  const Eigen::Vector2d uv = cam.Project(x);
  EXPECT_NEAR(uv.x(), 100.25, 1e-9);
  EXPECT_NEAR(uv.y(), 50.5, 1e-9);
}

TEST(CameraIntrinsics, CropOfWholeImageIsIdentity) {
  CameraIntrinsics cam;
  const CameraIntrinsics c = cam.Crop(cam.ImageBox(), cam.width, cam.height);
  EXPECT_DOUBLE_EQ(c.fx, cam.fx);
  EXPECT_DOUBLE_EQ(c.cx, cam.cx);
  EXPECT_DOUBLE_EQ(c.cy, cam.cy);
}

TEST(CameraIntrinsics, CropMapsBoxCornersAndCentres) {
  CameraIntrinsics cam;
  const Box2d box{100.0, 40.0, 164.0, 104.0};  // 64x64 pixels
  const CameraIntrinsics c = cam.Crop(box, 32, 32);
  // The centre of image pixel (101, 41) is edge coordinate 101.5; the tile
  // halves the scale, so it lands at tile edge 0.75, centre coordinate 0.25.
  const Eigen::Vector3d x = cam.BackProject(101.0, 41.0, 1.0);
  const Eigen::Vector2d t = c.Project(x);
  EXPECT_NEAR(t.x(), 0.25, 1e-9);
  EXPECT_NEAR(t.y(), 0.25, 1e-9);
}

TEST(CameraIntrinsics, ValidateExplainsProblem) {
  CameraIntrinsics cam;
  cam.fx = -1;
  EXPECT_NE(cam.Validate().find("fx"), std::string::npos);
}

}  // namespace
}  // namespace handtrack
