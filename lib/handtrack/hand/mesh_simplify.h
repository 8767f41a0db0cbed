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

// A hand mesh at several levels of detail, finest first, and the median
// rest-pose edge length of each (metres), by which a renderer of tiles picks
// one.
struct MeshLevels {
  std::vector<HandMesh> meshes;
  std::vector<double> median_edge;  // metres, per level

  int NumLevels() const { return static_cast<int>(meshes.size()); }
};

// `mesh` itself, then simplified to half its triangles, to a quarter, ...:
// `levels` meshes in all (at least 1), never below 64 triangles (fewer
// levels then).
MeshLevels BuildMeshLevels(const HandMesh& mesh, int levels);

// Median rest-pose length of the mesh's edges, each edge counted once per
// triangle that uses it (0 for a mesh without triangles).
double MedianEdgeLength(const HandMesh& mesh);

}  // namespace handtrack
