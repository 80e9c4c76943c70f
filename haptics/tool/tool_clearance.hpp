// Whether a rigid tool at a pose is clear of a closed surface (issue 17): what releases a
// stranded tool (ToolProxy::escaped), as Proxy::escaped does for the 3-DOF sphere.
#pragma once

#include <array>
#include <span>
#include <vector>

#include "engine/math.hpp"
#include "haptics/proxy/bvh.hpp"
#include "haptics/tool/tool.hpp"

namespace oph::haptics {

/// Whether `tool` held at the grip pose (grip_m, q) is clear of the surface and outside it:
/// every part's axis is farther than its radius + margin_m from every triangle (one BVH box
/// query of the whole tool grown by those margins, then each candidate's exact
/// segment-triangle distance), and the winding number at each part's first axis point is 0
/// (a part clear of the surface lies wholly inside or wholly outside, so one point decides).
/// More candidates than `scratch` holds, or a winding number no ray could count cleanly, reads
/// as not clear: a release is never made that was not proved. No allocation, bounded by
/// scratch.size() candidates.
bool tool_clear_of_surface(const ToolDesc& tool, const Vec3& grip_m, const Quat& q, double margin_m,
                           const std::vector<Vec3>& positions, const std::vector<std::array<int, 3>>& triangles,
                           const Bvh& bvh, std::span<int> scratch);

}  // namespace oph::haptics
