#pragma once

#include <string>

#include "handtrack/hand/hand_model.h"
#include "handtrack/hand/hand_shape.h"
#include "handtrack/util/logging.h"

namespace handtrack {

struct MeshBuildOptions {
  double voxel_size = 0.001;  // metres; level-set voxel edge
  double adaptivity = 0.0;    // OpenVDB volumeToMesh adaptivity, [0, 1]
  // Triangles after simplification (meshoptimizer's quadric edge collapse);
  // 0 keeps the polygonizer's full detail.
  int target_triangles = 2000;
  int band_voxels = 3;            // narrow-band half width, voxels
  double weight_falloff = 0.004;  // metres; skin-weight blend distance
  int num_threads = 0;            // 0 = all cores

  std::string Validate() const;
};

// Summary of one mesh build.
struct MeshBuildSummary {
  int num_vertices = 0;
  int num_triangles = 0;
  long num_voxels = 0;  // narrow-band voxels evaluated and stored
  double seconds = 0.0;
  std::string BriefReport() const;
};

// Builds the procedural hand: an implicit surface of blended tapered capsules
// (digit segments, metacarpals, wrist, forearm) sampled only near its
// surface into an OpenVDB level set and polygonized with volumeToMesh, then
// simplified to options.target_triangles by quadric edge collapse. Each
// vertex gets up to four skin weights, w_j ~ exp(-(d_j - d_min) / falloff)
// over the distances d_j to the primitives of each joint, normalized to sum
// to 1, and the part label of its nearest primitive. The result is closed
// and outward-facing. See docs/hand_model.md.
HandModel BuildHandModel(const HandShape& shape,
                         const MeshBuildOptions& options,
                         MeshBuildSummary* summary = nullptr);

}  // namespace handtrack
