#include "haptics/tool/segment_triangle.hpp"

#include <algorithm>

namespace oph::haptics {

double closest_segment_segment(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1, double& s, double& t) {
    // minimise |p0 + s d1 - q0 - t d2|^2 over the unit square (Ericson 2005, 5.1.9)
    const Vec3 d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
    const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
    const double tiny = 1e-30;
    if (a <= tiny && e <= tiny) {
        s = t = 0.0;
    } else if (a <= tiny) {
        s = 0.0;
        t = std::clamp(f / e, 0.0, 1.0);
    } else {
        const double c = d1.dot(r);
        if (e <= tiny) {
            t = 0.0;
            s = std::clamp(-c / a, 0.0, 1.0);
        } else {
            const double b = d1.dot(d2);
            const double denom = a * e - b * b;  // >= 0; 0 when parallel: any s, take 0
            s = denom > 0.0 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
            t = (b * s + f) / e;
            if (t < 0.0) {
                t = 0.0;
                s = std::clamp(-c / a, 0.0, 1.0);
            } else if (t > 1.0) {
                t = 1.0;
                s = std::clamp((b - c) / a, 0.0, 1.0);
            }
        }
    }
    return (p0 + s * d1 - (q0 + t * d2)).squaredNorm();
}

namespace {

// Where the segment a + s d crosses the triangle's interior, if it does (s in [0, 1]).
bool segment_crosses(const Vec3& a, const Vec3& d, const Vec3& v0, const Vec3& v1, const Vec3& v2, double& s,
                     Vec3& bary) {
    const Vec3 e1 = v1 - v0, e2 = v2 - v0;
    const Vec3 n = e1.cross(e2);
    const double denom = n.dot(d);
    if (denom == 0.0) return false;  // parallel: an end or an edge is the closest pair
    s = n.dot(v0 - a) / denom;
    if (!(s >= 0.0 && s <= 1.0)) return false;
    const Vec3 x = a + s * d - v0;
    // barycentric coordinates of x in the plane (Cramer on the 2x2 Gram system)
    const double d00 = e1.dot(e1), d01 = e1.dot(e2), d11 = e2.dot(e2);
    const double d20 = x.dot(e1), d21 = x.dot(e2);
    const double g = d00 * d11 - d01 * d01;
    if (!(g > 0.0)) return false;
    const double b1 = (d11 * d20 - d01 * d21) / g, b2 = (d00 * d21 - d01 * d20) / g;
    if (b1 < 0.0 || b2 < 0.0 || b1 + b2 > 1.0) return false;
    bary = Vec3(1.0 - b1 - b2, b1, b2);
    return true;
}

}  // namespace

SegmentTriangleClosest closest_at(const Vec3& a, const Vec3& b, double s, const Vec3& v0, const Vec3& v1,
                                  const Vec3& v2) {
    SegmentTriangleClosest r;
    r.s = r.s_lo = r.s_hi = s;
    r.on_segment = s == 0.0 ? a : s == 1.0 ? b : Vec3(a + s * (b - a));
    const TriClosest c = closest_on_triangle(r.on_segment, v0, v1, v2);
    r.on_triangle = c.point;
    r.barycentric = c.barycentric;
    r.feature = c.feature;
    r.distance_sq = c.distance_sq;
    return r;
}

SegmentTriangleClosest closest_segment_triangle(const Vec3& a, const Vec3& b, const Vec3& v0, const Vec3& v1,
                                                const Vec3& v2) {
    SegmentTriangleClosest best;
    const Vec3 d = b - a;
    if (d.squaredNorm() > 0.0) {
        double s = 0.0;
        Vec3 bary;
        if (segment_crosses(a, d, v0, v1, v2, s, bary)) {
            best.s = s;
            best.on_segment = a + s * d;
            best.barycentric = bary;
            best.on_triangle = bary[0] * v0 + bary[1] * v1 + bary[2] * v2;
            best.distance_sq = 0.0;
            best.s_lo = best.s_hi = s;
            return best;
        }
    }
    // the two ends against the triangle, then the segment against the three edges
    best = closest_at(a, b, 0.0, v0, v1, v2);
    if (d.squaredNorm() == 0.0) return best;
    SegmentTriangleClosest pairs[5];
    pairs[0] = best;
    pairs[1] = closest_at(a, b, 1.0, v0, v1, v2);
    const Vec3* v[3] = {&v0, &v1, &v2};
    for (int k = 0; k < 3; ++k) {
        const Vec3& q0 = *v[k];
        const Vec3& q1 = *v[(k + 1) % 3];
        double s = 0.0, t = 0.0;
        SegmentTriangleClosest& e = pairs[2 + k];
        e.distance_sq = closest_segment_segment(a, b, q0, q1, s, t);
        e.s = s;
        e.on_segment = a + s * d;
        e.on_triangle = q0 + t * (q1 - q0);
        e.barycentric = Vec3::Zero();
        e.barycentric[k] = 1.0 - t;
        e.barycentric[(k + 1) % 3] = t;
        e.feature = (t == 0.0 || t == 1.0) ? TriFeature::Vertex : TriFeature::Edge;
    }
    for (int k = 1; k < 5; ++k)
        if (pairs[k].distance_sq < best.distance_sq) best = pairs[k];
    // A segment parallel to the face (or to an edge) is closest along a whole interval of s (a
    // line contact). The distance along the segment is convex, so the interval runs between the
    // pairs that tie; the answer is its middle, and [s_lo, s_hi] is returned, so that nothing
    // depends on the order the pairs were tried in (the mirror image of the segment and the
    // triangle gives the mirror image of the pair).
    const double tie = best.distance_sq + 1e-14 * d.squaredNorm();
    double s_lo = best.s, s_hi = best.s;
    for (const SegmentTriangleClosest& c : pairs)
        if (c.distance_sq <= tie) {
            s_lo = std::min(s_lo, c.s);
            s_hi = std::max(s_hi, c.s);
        }
    if (s_hi - s_lo > 1e-9) {  // a line, not one point found twice with round-off between
        const SegmentTriangleClosest mid = closest_at(a, b, 0.5 * (s_lo + s_hi), v0, v1, v2);
        if (mid.distance_sq <= tie) {
            best = mid;
            best.s_lo = s_lo;
            best.s_hi = s_hi;
            return best;
        }
    }
    best.s_lo = best.s_hi = best.s;
    return best;
}

}  // namespace oph::haptics
