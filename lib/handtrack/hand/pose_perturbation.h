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

  // Every field by name, for the options serializer (io/options_json.h):
  // calls v(name, self.field) for each, v(name, self.field, to_name,
  // from_name) for enums.
  template <typename Self, typename Visitor>
  static void Fields(Self& self, Visitor& v) {
    v("rotation_deg", self.rotation_deg);
    v("translation_m", self.translation_m);
    v("wrist_deg", self.wrist_deg);
    v("finger_flexion_deg", self.finger_flexion_deg);
    v("finger_abduction_deg", self.finger_abduction_deg);
    v("finger_twist_deg", self.finger_twist_deg);
  }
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
