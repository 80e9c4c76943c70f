// The closest points between a segment (a capsule's axis; a point for a sphere) and a
// triangle: what a tool's contact with the surface is measured by (haptics/tool/tool_proxy.hpp).
// Units: metres. Allocation-free.
#pragma once

#include "engine/math.hpp"
#include "haptics/proxy/bvh.hpp"

namespace oph::haptics {

struct SegmentTriangleClosest {
    Vec3 on_segment = Vec3::Zero();   ///< the segment's closest point, a + s (b - a)
    double s = 0.0;                   ///< its parameter in [0, 1]
    Vec3 on_triangle = Vec3::Zero();  ///< the triangle's closest point
    Vec3 barycentric = Vec3::Zero();  ///< of on_triangle (all >= 0, sum 1)
    TriFeature feature = TriFeature::Face;  ///< the part of the triangle on_triangle lies on
    double distance_sq = 0.0;         ///< |on_segment - on_triangle|^2 (m^2); 0 when they cross
    /// The interval of s over which the distance ties (s_lo == s_hi == s but for a line contact:
    /// the segment parallel to the face or to an edge, over more than 1e-9 of its length,
    /// where s is its middle).
    double s_lo = 0.0, s_hi = 0.0;
};

/// Exact: when the segment does not cross the triangle, the closest pair has an end of the
/// segment or an edge of the triangle in it, so it is the nearest of the two ends' closest
/// points on the triangle and the three edge-segment pairs. When it crosses, the crossing
/// point (distance 0, Face). A degenerate segment (a == b) is the point a. Where a whole
/// interval of the segment ties (parallel to the face or to an edge, to 1e-14 of |b - a|²
/// in the squared distance), its middle.
SegmentTriangleClosest closest_segment_triangle(const Vec3& a, const Vec3& b, const Vec3& v0, const Vec3& v1,
                                                const Vec3& v2);

/// The point a + s (b - a) and its closest point on the triangle.
SegmentTriangleClosest closest_at(const Vec3& a, const Vec3& b, double s, const Vec3& v0, const Vec3& v1,
                                  const Vec3& v2);

/// The closest points of segments p0-p1 and q0-q1: parameters s, t in [0, 1] (either segment
/// may be degenerate). Returns the squared distance (m^2).
double closest_segment_segment(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1, double& s, double& t);

}  // namespace oph::haptics
