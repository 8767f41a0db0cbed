#include "overlay.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "handtrack/hand/skeleton.h"
#include "handtrack/io/depth_io.h"

namespace handtrack {
namespace {

using Rgb = std::array<uint8_t, 3>;

constexpr Rgb kOutline = {255, 255, 255};
constexpr Rgb kTracked = {40, 220, 40};
constexpr Rgb kLost = {230, 40, 40};
constexpr Rgb kJoint = {255, 255, 255};
// Bone colours per digit (thumb .. little); the palm's bones take their
// digit's colour.
constexpr Rgb kDigitColours[] = {
    {255, 80, 80}, {255, 200, 0}, {60, 230, 60}, {0, 200, 255}, {230, 90, 255}};

class Canvas {
 public:
  explicit Canvas(RgbImage* image) : image_(image) {}

  void Set(int x, int y, const Rgb& c) {
    if (x < 0 || y < 0 || x >= image_->width || y >= image_->height) return;
    uint8_t* p = &image_->rgb[(size_t(y) * image_->width + x) * 3];
    p[0] = c[0];
    p[1] = c[1];
    p[2] = c[2];
  }

  // Bresenham, `thickness` pixels wide (square brush). Lines with an end
  // far outside the image are skipped.
  void Line(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Rgb& c,
            int thickness) {
    const double limit = 4.0 * std::max(image_->width, image_->height);
    if (!a.allFinite() || !b.allFinite() || a.cwiseAbs().maxCoeff() > limit ||
        b.cwiseAbs().maxCoeff() > limit) {
      return;
    }
    int x0 = int(std::lround(a.x())), y0 = int(std::lround(a.y()));
    const int x1 = int(std::lround(b.x())), y1 = int(std::lround(b.y()));
    const int dx = std::abs(x1 - x0), dy = -std::abs(y1 - y0);
    const int sx = x0 < x1 ? 1 : -1, sy = y0 < y1 ? 1 : -1;
    int err = dx + dy;
    while (true) {
      Dot(x0, y0, c, thickness);
      if (x0 == x1 && y0 == y1) break;
      const int e2 = 2 * err;
      if (e2 >= dy) {
        err += dy;
        x0 += sx;
      }
      if (e2 <= dx) {
        err += dx;
        y0 += sy;
      }
    }
  }

  void Dot(int x, int y, const Rgb& c, int size) {
    const int lo = -(size - 1) / 2, hi = size / 2;
    for (int v = lo; v <= hi; ++v)
      for (int u = lo; u <= hi; ++u) Set(x + u, y + v, c);
  }

 private:
  RgbImage* image_;
};

Rgb Dim(const Rgb& c) {
  return {uint8_t(c[0] / 2 + 40), uint8_t(c[1] / 2 + 40),
          uint8_t(c[2] / 2 + 40)};
}

// For each keypoint (KeypointJoints() order) the keypoint its bone starts
// from, or -1 for the root keypoint.
const std::vector<int>& KeypointParents() {
  static const std::vector<int> parents = [] {
    const std::vector<int>& keypoints = KeypointJoints();
    const std::vector<JointDef>& defs = HandJointDefs();
    std::vector<int> out(keypoints.size(), -1);
    for (size_t k = 0; k < keypoints.size(); ++k) {
      for (int j = defs[keypoints[k]].parent; j >= 0 && out[k] < 0;
           j = defs[j].parent) {
        const auto it = std::find(keypoints.begin(), keypoints.end(), j);
        if (it != keypoints.end()) out[k] = int(it - keypoints.begin());
      }
    }
    return out;
  }();
  return parents;
}

}  // namespace

RgbImage DrawOverlay(const DepthImage& frame, const DepthImage* rendered,
                     const TrackResult& result, const CameraIntrinsics& camera,
                     float z_bg) {
  RgbImage image;
  image.width = camera.width;
  image.height = camera.height;
  image.rgb.assign(size_t(camera.width) * camera.height * 3, 0);
  const bool same_size =
      frame.width() == camera.width && frame.height() == camera.height;
  if (!frame.empty()) {
    // Copy (and crop) the false-colour frame into the top-left corner,
    // dimmed so that the drawing stands out.
    std::vector<uint8_t> colour = DepthFalseColourRgb(frame, z_bg);
    for (uint8_t& c : colour) c = uint8_t(c * 3 / 5);
    const int w = std::min(frame.width(), camera.width);
    const int h = std::min(frame.height(), camera.height);
    for (int y = 0; y < h; ++y) {
      std::copy_n(&colour[size_t(y) * frame.width() * 3], size_t(w) * 3,
                  &image.rgb[size_t(y) * camera.width * 3]);
    }
  }
  if (!same_size) return image;
  Canvas canvas(&image);

  // Silhouette outline: covered pixels with an uncovered 4-neighbour.
  if (rendered && rendered->width() == camera.width &&
      rendered->height() == camera.height) {
    auto covered = [&](int x, int y) {
      return x >= 0 && y >= 0 && x < camera.width && y < camera.height &&
             (*rendered)(x, y) < z_bg;
    };
    for (int y = 0; y < camera.height; ++y) {
      for (int x = 0; x < camera.width; ++x) {
        if (covered(x, y) && !(covered(x - 1, y) && covered(x + 1, y) &&
                               covered(x, y - 1) && covered(x, y + 1))) {
          canvas.Set(x, y, kOutline);
        }
      }
    }
  }

  // Skeleton: bones per digit, then the keypoints on top.
  if (result.joints.cols() == long(KeypointJoints().size())) {
    const std::vector<int>& keypoints = KeypointJoints();
    const std::vector<int>& parents = KeypointParents();
    const std::vector<JointDef>& defs = HandJointDefs();
    std::vector<Eigen::Vector2d> uv(keypoints.size());
    std::vector<bool> visible(keypoints.size());
    for (size_t k = 0; k < keypoints.size(); ++k) {
      const Eigen::Vector3d x = result.joints.col(long(k));
      visible[k] = x.allFinite() && x.z() > 1e-3;
      if (visible[k]) uv[k] = camera.Project(x);
    }
    for (size_t k = 0; k < keypoints.size(); ++k) {
      const int p = parents[k];
      if (p < 0 || !visible[k] || !visible[size_t(p)]) continue;
      const int digit = std::max(defs[keypoints[k]].digit, 0);
      const Rgb c = result.lost ? Dim(kDigitColours[digit % 5])
                                : kDigitColours[digit % 5];
      canvas.Line(uv[size_t(p)], uv[k], c, 2);
    }
    for (size_t k = 0; k < keypoints.size(); ++k) {
      if (!visible[k]) continue;
      canvas.Dot(int(std::lround(uv[k].x())), int(std::lround(uv[k].y())),
                 result.lost ? Dim(kJoint) : kJoint, 3);
    }
  }

  // RoI box B (pixel-edge coordinates: pixels x_min .. x_max - 1).
  if (result.roi.found && result.roi.box.IsValid()) {
    const Box2d& b = result.roi.box;
    const Eigen::Vector2d p0(std::floor(b.x_min), std::floor(b.y_min));
    const Eigen::Vector2d p1(std::ceil(b.x_max) - 1, std::ceil(b.y_max) - 1);
    const Rgb c = result.lost ? kLost : kTracked;
    canvas.Line(p0, {p1.x(), p0.y()}, c, 1);
    canvas.Line({p1.x(), p0.y()}, p1, c, 1);
    canvas.Line(p1, {p0.x(), p1.y()}, c, 1);
    canvas.Line({p0.x(), p1.y()}, p0, c, 1);
  }
  return image;
}

}  // namespace handtrack
