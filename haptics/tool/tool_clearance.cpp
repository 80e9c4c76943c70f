#include "haptics/tool/tool_clearance.hpp"

#include <algorithm>
#include <cmath>

#include "haptics/tool/segment_triangle.hpp"

namespace oph::haptics {

bool tool_clear_of_surface(const ToolDesc& tool, const Vec3& grip_m, const Quat& q, double margin_m,
                           const std::vector<Vec3>& positions, const std::vector<std::array<int, 3>>& triangles,
                           const Bvh& bvh, std::span<int> scratch) {
    const Mat3 r = q.normalized().toRotationMatrix();
    Vec3 lo = Vec3::Constant(INFINITY), hi = Vec3::Constant(-INFINITY);
    for (const ToolPart& part : tool.parts) {
        const Vec3 a = grip_m + r * part.a_m, b = grip_m + r * part.b_m;
        const double reach = part.radius_m + margin_m;
        lo = lo.cwiseMin(a.cwiseMin(b) - Vec3::Constant(reach));
        hi = hi.cwiseMax(a.cwiseMax(b) + Vec3::Constant(reach));
    }
    const std::size_t n = bvh.overlap_box(positions, lo, hi, scratch);
    if (n > scratch.size()) return false;
    for (const ToolPart& part : tool.parts) {
        const Vec3 a = grip_m + r * part.a_m, b = grip_m + r * part.b_m;
        const double reach = part.radius_m + margin_m;
        const Vec3 part_lo = a.cwiseMin(b) - Vec3::Constant(reach), part_hi = a.cwiseMax(b) + Vec3::Constant(reach);
        for (std::size_t c = 0; c < n; ++c) {
            const auto& t = triangles[static_cast<std::size_t>(scratch[c])];
            const Vec3 &v0 = positions[t[0]], &v1 = positions[t[1]], &v2 = positions[t[2]];
            const Vec3 tl = v0.cwiseMin(v1).cwiseMin(v2), th = v0.cwiseMax(v1).cwiseMax(v2);
            if ((tl.array() > part_hi.array()).any() || (th.array() < part_lo.array()).any()) continue;  // this part's box misses it
            const SegmentTriangleClosest cl = closest_segment_triangle(a, b, v0, v1, v2);
            if (!(cl.distance_sq > reach * reach)) return false;  // within reach (a NaN counts as within)
        }
    }
    // every part clear of the surface; then each one's side (the rays cost more than all the
    // distances, and a tool pressed into the object usually has a part within reach)
    for (const ToolPart& part : tool.parts) {
        bool ambiguous = false;  // every ray grazed an edge or a vertex: outside is not proved
        if (bvh.winding(positions, grip_m + r * part.a_m, &ambiguous) != 0 || ambiguous) return false;
    }
    return true;
}

}  // namespace oph::haptics
