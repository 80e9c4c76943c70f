// Midpoint subdivision of a triangle mesh: every triangle split into four at its edges'
// midpoints, shared edges sharing their midpoint. The surface keeps its exact shape (no
// smoothing): it only samples it more densely, which is what a large-model benchmark and a
// dense skinning need (docs/benchmarks.md, the bunny-dense scene). Scene files ask for it
// with `subdivide = N` on an object.
#pragma once

#include "engine/mesh.hpp"

namespace oph {

/// The most levels a scene may ask for (each multiplies the triangles by 4).
inline constexpr int kMaxSubdivisionLevels = 4;

/// `levels` rounds of 1-to-4 midpoint subdivision (0: the mesh unchanged). A triangle's
/// orientation is kept; vertices keep their indices and the midpoints follow them. Normals
/// are recomputed (area-weighted). Triangles that name a vertex out of range are dropped.
TriMesh subdivide_midpoint(const TriMesh& mesh, int levels);

}  // namespace oph
