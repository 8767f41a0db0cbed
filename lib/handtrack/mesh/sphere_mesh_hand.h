#pragma once

// A hand built by a different method than BuildHandModel, for the
// foreign-hand benchmark (issue 15): a sphere-mesh hand in the manner of
// hmodel (Tkach et al. 2016), with its own skeleton from anthropometric
// proportions (Buchholz et al. 1992) rather than from a HandShape.
//
// Every part is the convex hull of two to four spheres (tapered capsules
// for the phalanges and the thumb's metacarpal, hulls of several spheres for
// palm, thenar web and forearm). Each part is skinned rigidly to one joint,
// and the spheres at a joint are centred on it, so flexing a joint turns a
// part about its sphere's centre and the parts stay joined, as sphere-mesh
// models are. docs/hand_model.md ("A hand built another way") lists the
// proportions.

#include <string>

#include "handtrack/hand/hand_model.h"

namespace handtrack {

struct SphereMeshHandParams {
  std::string name = "sphere_mesh_hand";
  double hand_length = 0.19;    // wrist crease to middle fingertip, m
  double hand_breadth = 0.085;  // across the knuckles, m
  double radius_scale = 1.0;    // multiplies every sphere's radius
  // Points sampled on a 1 cm sphere for the hulls (more on larger ones).
  int sphere_points = 64;

  std::string Validate() const;  // empty when valid, else the problem
};

// A right hand in the model frame of HandShape (origin at the wrist centre,
// +y toward the middle finger, +z out of the palm, +x toward the thumb) with
// the joints of HandJointDefs(); its part labels follow the joints' bones.
// Joint limits are left unbounded (set them as for any imported hand).
HandModel BuildSphereMeshHand(const SphereMeshHandParams& params);

}  // namespace handtrack
