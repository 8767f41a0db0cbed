#pragma once

// Shared by the tests of several modules: a procedural hand built at 2 mm
// voxels (about 0.1 s, once per test binary) instead of the shipped 1 mm.

#include "handtrack/mesh/mesh_builder.h"

namespace handtrack {

inline const HandModel& CoarseTestHand() {
  static const HandModel model = [] {
    MeshBuildOptions options;
    options.voxel_size = 0.002;
    return BuildHandModel(DefaultHandShape(), options);
  }();
  return model;
}

}  // namespace handtrack
