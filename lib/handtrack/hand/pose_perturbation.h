#pragma once

#include <Eigen/Core>
#include <string>

#include "handtrack/hand/joint_limits.h"

namespace handtrack {

class Rng;

// Local random perturbation of a pose (the paper's Fig. 5 and the model
// fitter's every-third-generation re-randomization): a random rotation of
// the global orientation, a shift of the wrist, and Gaussian changes of the
// wrist and every digit joint angle, clamped to the limits. Standard
// deviations below; see docs/protoposes.md.
struct PerturbationOptions {
  double rotation_deg = 10.0;    // angle of the global rotation change
  double translation_m = 0.015;  // per axis, metres
  double wrist_deg = 8.0;        // wrist flexion / abduction / twist
  double finger_flexion_deg = 12.0;
  double finger_abduction_deg = 4.0;
  double finger_twist_deg = 2.0;

  std::string Validate() const;
};

// Returns a perturbed copy of theta (PoseLayout::Hand()).
Eigen::VectorXd PerturbPose(const Eigen::VectorXd& theta,
                            const PerturbationOptions& options,
                            const JointLimits& limits, Rng& rng);

// Every articulated digit and wrist angle uniform within its limits (the
// SYNTHETIC benchmark's "fully random" fingers); globals untouched.
void RandomizeJointsWithinLimits(const JointLimits& limits, Rng& rng,
                                 Eigen::VectorXd* theta);

}  // namespace handtrack
