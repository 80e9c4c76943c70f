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
            return best;
        }
    }
    // the two ends against the triangle
    const auto at_end = [](const Vec3& end, double s, const TriClosest& c) {
        SegmentTriangleClosest r;
        r.on_segment = end;
        r.s = s;
        r.on_triangle = c.point;
        r.barycentric = c.barycentric;
        r.feature = c.feature;
        r.distance_sq = c.distance_sq;
        return r;
    };
    best = at_end(a, 0.0, closest_on_triangle(a, v0, v1, v2));
    if (d.squaredNorm() == 0.0) return best;
    if (const TriClosest cb = closest_on_triangle(b, v0, v1, v2); cb.distance_sq < best.distance_sq) best = at_end(b, 1.0, cb);
    // the segment against the three edges
    const Vec3* v[3] = {&v0, &v1, &v2};
    for (int k = 0; k < 3; ++k) {
        const Vec3& q0 = *v[k];
        const Vec3& q1 = *v[(k + 1) % 3];
        double s = 0.0, t = 0.0;
        const double d2 = closest_segment_segment(a, b, q0, q1, s, t);
        if (!(d2 < best.distance_sq)) continue;
        best.distance_sq = d2;
        best.s = s;
        best.on_segment = a + s * d;
        best.on_triangle = q0 + t * (q1 - q0);
        Vec3 bary = Vec3::Zero();
        bary[k] = 1.0 - t;
        bary[(k + 1) % 3] = t;
        best.barycentric = bary;
        best.feature = (t == 0.0 || t == 1.0) ? TriFeature::Vertex : TriFeature::Edge;
    }
    return best;
}

}  // namespace oph::haptics
