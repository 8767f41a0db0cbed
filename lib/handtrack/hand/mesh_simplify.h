#pragma once

#include <vector>

#include "handtrack/hand/hand_mesh.h"

namespace handtrack {

// Quadric edge-collapse simplification (meshoptimizer) of `mesh` to about
// `target_triangles` triangles, then vertex-cache and vertex-fetch
// reordering for the renderers. Collapses move no vertex: the result's
// vertices are a subset of the input's, each with its rest position, skin
// influences and vertex label unchanged (attributes the input lacks stay
// empty). Triangle labels are re-derived from the vertex labels, or, for a
// mesh with triangle labels only, from each vertex's first triangle. The
// surface stays closed: meshoptimizer collapses only edges that keep the
// topology, and the "fins" edge collapse occasionally leaves (two triangles
// on the same three vertices, facing each other) are dropped. A target at or
// above the mesh's triangle count returns the mesh unchanged.
HandMesh SimplifyMesh(const HandMesh& mesh, int target_triangles);

// A hand mesh at several levels of detail, finest first, with the median
// rest-pose edge length and the simplification error of each (metres), by
// which a renderer of tiles picks one.
struct MeshLevels {
  std::vector<HandMesh> meshes;
  std::vector<double> median_edge;  // metres, per level
  // SurfaceDeviation(level 0, level), metres; 0 for level 0.
  std::vector<double> error;

  int NumLevels() const { return static_cast<int>(meshes.size()); }
};

// `mesh` itself, then simplified to 1/ratio of its triangles, 1/ratio^2,
// ... (ratio 2: half, a quarter, ...; SimplifyMesh, then FitToSurface):
// `levels` meshes in all (at least 1), never below 64 triangles (fewer
// levels then). ratio must be > 1.
MeshLevels BuildMeshLevels(const HandMesh& mesh, int levels,
                           double ratio = 2.0);

// The tracker's default surface error of a level of detail, in tile pixels
// (FitterOptions::lod_max_error_pixels; chosen on validation data, see
// docs/performance.md), its default number of levels and the default ratio
// of triangles between neighbouring levels (sqrt(2): 2000, 1414, 1000, 706,
// 500, 352, 250 triangles for the shipped hand, the same coarsest level as
// 4 levels halving; see docs/fitter.md).
inline constexpr double kDefaultLodMaxErrorPixels = 0.35;
inline constexpr int kDefaultLodLevels = 7;
inline constexpr double kDefaultLodLevelRatio = 1.4142135623730951;

// The coarsest level whose error, at the hand's `scale`, is at most
// max_error_pixels pixels of `pixel_size` metres (0 when none is, or for
// one level): the level of detail for tiles of that pixel size.
int ChooseMeshLevel(const MeshLevels& levels, double pixel_size, double scale,
                    double max_error_pixels);

// Moves each vertex of `coarse`, a simplification of `full`, along its
// normal by the mean signed distance (barycentric-weighted) of the full
// mesh's vertices nearest to its triangles: one least-squares step toward
// the full surface. Edge collapse keeps vertices where they are, on the
// full surface, so the coarse surface cuts inside every convex part
// (fingers lose about 3 % of the hand's volume at a quarter of the
// triangles); a tracker fitting it to depth would then pull the hand
// toward the camera.
void FitToSurface(const HandMesh& full, HandMesh* coarse);

// The largest distance of a rest-pose vertex of `from` from the surface of
// `to` (metres): for a simplification, how far its surface strays from the
// full one (kept vertices are at distance 0).
double SurfaceDeviation(const HandMesh& from, const HandMesh& to);

// Median rest-pose length of the mesh's edges, each edge counted once per
// triangle that uses it (0 for a mesh without triangles).
double MedianEdgeLength(const HandMesh& mesh);

}  // namespace handtrack
