#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "handtrack/hand/joint_limits.h"
#include "handtrack/hand/skeleton.h"

namespace handtrack {

class Rng;

// One angle of one joint: drawn uniformly from [mean - jitter, mean + jitter]
// (radians).
struct AngleRule {
  double mean = 0.0;
  double jitter = 0.0;
};

// A prototype finger pose (the paper's Open, Flat, Closed, Pointing,
// HalfOpen, Pinching): a mean configuration of every digit joint plus the
// rules that randomize it. Loaded from protoposes/*.yaml (io/config_io.h);
// see docs/protoposes.md.
struct ProtoPose {
  std::string name;
  int id = 0;  // class index of the reinitializer's proto-pose classifier
  // Indexed by joint; for each digit joint, flexion, abduction, twist (the
  // JointDof order minus scale). Other joints are ignored.
  std::vector<std::array<AngleRule, 3>> joints;
  // Per digit (DigitNames() order): a curl factor c ~ U[min, max], shared by
  // the digit's three segments, adds c * flexion[s] to segment s. It keeps
  // a digit's joints bending together, as real fingers do.
  struct Curl {
    double min = 0.0;
    double max = 0.0;
    std::array<double, 3> flexion{};  // radians at c = 1
  };
  std::array<Curl, 5> curl;
  // Pinching: after the other digits are drawn, the thumb's CMC angles, MCP
  // flexion / abduction and IP flexion, with the index MCP / PIP flexion,
  // are solved (Levenberg-Marquardt from the drawn pose) so the thumb tip
  // meets the index tip within the limits; the thumb's own rules then add
  // their jitter.
  bool pinch = false;

  ProtoPose();  // rest angles, no jitter, no curl
  std::string Validate() const;
};

// Draws the digit angles of `proto` into theta (PoseLayout::Hand(); other
// parameters untouched) for a hand with `skeleton`, clamped to `limits`.
void SampleProtoPose(const ProtoPose& proto, const Skeleton& skeleton,
                     const JointLimits& limits, Rng& rng,
                     Eigen::VectorXd* theta);

// Distance between the thumb and index fingertips of theta (metres),
// evaluated with the global transform reset.
double ThumbIndexTipDistance(const Skeleton& skeleton,
                             const Eigen::VectorXd& theta);

}  // namespace handtrack
