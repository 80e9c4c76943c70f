// The particles' order in memory: placement samples them far apart (farthest-point order,
// so neighbours get distant indices), and the group solve and the blend gather every
// member and influence by index. Numbered along a space-filling curve instead, a group's
// members and a block of groups lie close in memory: the 10,000-particle step ran 5.5 ms in
// sampling order and 4.9 ms in this one, bunny-dense's 7.0 and 4.9 ms (docs/benchmarks.md,
// "The particles numbered along the Z curve").
#pragma once

#include <vector>

#include "engine/math.hpp"
#include "engine/model.hpp"

namespace oph {

/// The points' indices in Z order (Morton) over their bounding box, 21 bits an axis; equal
/// keys keep their index order. order[k] is the index of the k-th point along the curve.
std::vector<int> z_order(const std::vector<Vec3>& points);

/// The same for a mirror-symmetric set (engine/mirror.hpp's orbits: orbits[i] lists point i's
/// images): each orbit's members kept together in index order, the orbits in the Z order of
/// their members' lowest key. Images are then numbered alike: where two groups' centres lie in
/// different orbits, their images come in the same order, so a particle's goal sum and its
/// image's add mirrored goals in the same order, as in the sampling order before (the orbits
/// sampled whole). std::invalid_argument if the orbits do not partition the points.
std::vector<int> z_order_of_orbits(const std::vector<Vec3>& points, const std::vector<std::vector<int>>& orbits);

/// Renumbers the model's particles: particle k of the result is particle order[k] of m
/// (order a permutation of 0 .. n-1, else std::invalid_argument). Every particle array,
/// every index (group members and centres, skin influences, anchors) and the skin layout
/// follow; the groups are ordered by their centres' new index (ties in their old order),
/// each group's members and each vertex's influences keep their order. The result is the
/// same object: the same groups, weights and skin, only named differently. (Its sums of a
/// particle's goals run in the new group order, so its steps round differently.)
void relabel_particles(Model& m, const std::vector<int>& order);

}  // namespace oph
