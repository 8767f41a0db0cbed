#pragma once

#include <Eigen/Core>

namespace handtrack {

// An axis-aligned box in continuous image coordinates where pixel (u, v)
// covers [u, u+1) x [v, v+1) ("pixel-edge" coordinates; its centre is at
// u + 0.5). Used for the RoI bounding box B of the paper.
struct Box2d {
  double x_min = 0.0;
  double y_min = 0.0;
  double x_max = 0.0;
  double y_max = 0.0;

  double Width() const { return x_max - x_min; }
  double Height() const { return y_max - y_min; }
  bool IsValid() const { return x_max > x_min && y_max > y_min; }
  bool operator==(const Box2d&) const = default;
};

}  // namespace handtrack
