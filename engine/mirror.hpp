// Mirror-symmetric placement (engine/placement.hpp, PlacementSettings::mirror_axes): the
// particles of a symmetric mesh placed so that the model keeps the mesh's mirror planes. The
// candidates are grouped into orbits (a point and its images in the planes), and farthest-point
// sampling adds whole orbits, so the particle set is symmetric by construction.
#pragma once

#include <string>
#include <vector>

#include "engine/mesh.hpp"

namespace oph {

/// Bits of PlacementSettings::mirror_axes: the plane normal to x, y or z through the
/// candidates' bounding-box centre.
inline constexpr unsigned kMirrorX = 1u, kMirrorY = 2u, kMirrorZ = 4u;

/// "x", "xz", ... for messages; "" for none.
std::string mirror_axes_name(unsigned axes);

/// For each point, its distinct images under the group the planes generate, itself first (1,
/// 2, 4 or 8 indices). Two points are one image when they lie within `tol_m` of each other.
/// Returns "" and fills `orbits`, or a problem naming the first point without an image, as
/// "point 12 at (0.01, 0.02, 0) m has no image in the plane x = 0 m".
std::string mirror_orbits(const std::vector<Vec3>& points, unsigned axes, double tol_m,
                          std::vector<std::vector<int>>& orbits);

/// Farthest-point sampling by whole orbits: from the orbit of `first` (or, if that orbit is
/// larger than n, of the next point whose orbit fits), each step adds the orbit of the point
/// farthest from those chosen, among the orbits that still fit in n; ties go to the lowest
/// index. Returns "" and n indices, or a problem when no orbit fits the count left.
std::string mirrored_farthest_point_sample(const std::vector<Vec3>& points,
                                           const std::vector<std::vector<int>>& orbits, int n,
                                           int first, std::vector<int>& chosen);

}  // namespace oph
