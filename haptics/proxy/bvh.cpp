// AABB tree over a deforming triangle surface, and the triangle primitives the proxy needs.
// Units: metres. See bvh.hpp.
#include "haptics/proxy/bvh.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

namespace oph::haptics {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

TriClosest make_closest(const Vec3& p, const Vec3& q, const Vec3& b, TriFeature f) {
    TriClosest c;
    c.point = q;
    c.barycentric = b;
    c.feature = f;
    c.distance_sq = (p - q).squaredNorm();
    return c;
}

// Closest point on segment a-b; barycentric weight of b in s.
Vec3 closest_on_segment(const Vec3& p, const Vec3& a, const Vec3& b, double& s) {
    const Vec3 ab = b - a;
    const double ee = ab.squaredNorm();
    s = ee > 0.0 ? std::clamp((p - a).dot(ab) / ee, 0.0, 1.0) : 0.0;
    return a + s * ab;
}

// A degenerate (zero-area) triangle: the closest of its three edges.
TriClosest closest_on_degenerate(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
    double s0 = 0, s1 = 0, s2 = 0;
    const Vec3 q0 = closest_on_segment(p, a, b, s0);
    const Vec3 q1 = closest_on_segment(p, b, c, s1);
    const Vec3 q2 = closest_on_segment(p, c, a, s2);
    TriClosest best = make_closest(p, q0, Vec3(1 - s0, s0, 0), TriFeature::Edge);
    TriClosest t1 = make_closest(p, q1, Vec3(0, 1 - s1, s1), TriFeature::Edge);
    TriClosest t2 = make_closest(p, q2, Vec3(s2, 0, 1 - s2), TriFeature::Edge);
    if (t1.distance_sq < best.distance_sq) best = t1;
    if (t2.distance_sq < best.distance_sq) best = t2;
    return best;
}

// A sweep's segment a + t d with what every box test reuses: 1 / d per axis and its sign.
struct SweepSegment {
    Vec3 a, d, inv_d;
    bool flat[3], neg[3];  // d[k] == 0; d[k] < 0 (the slab is entered through hi + r)
    SweepSegment(const Vec3& from, const Vec3& motion) : a(from), d(motion) {
        for (int k = 0; k < 3; ++k) {
            flat[k] = d[k] == 0.0;
            inv_d[k] = 1.0 / d[k];
            neg[k] = inv_d[k] < 0.0;
        }
    }
};

// Entry time in [0, t_max] of the segment into the box [lo - r, hi + r]; kInf if missed. The
// slab times are those of ordering (l - a)/d and (h - a)/d, chosen by d's sign, and the
// test is made once at the end (t0 only grows and t1 only shrinks): few branches.
double segment_box_entry(const SweepSegment& s, const double* lo, const double* hi, double r, double t_max) {
    double t0 = 0.0, t1 = t_max;
    for (int k = 0; k < 3; ++k) {
        const double l = lo[k] - r, h = hi[k] + r;
        if (s.flat[k]) {
            if (s.a[k] < l || s.a[k] > h) return kInf;
            continue;
        }
        const double ta = ((s.neg[k] ? h : l) - s.a[k]) * s.inv_d[k];
        const double tb = ((s.neg[k] ? l : h) - s.a[k]) * s.inv_d[k];
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
    }
    return t0 > t1 ? kInf : t0;
}

double point_box_distance_sq(const Vec3& p, const double* lo, const double* hi) {
    double s = 0.0;
    for (int k = 0; k < 3; ++k) {
        const double e = p[k] < lo[k] ? lo[k] - p[k] : (p[k] > hi[k] ? p[k] - hi[k] : 0.0);
        s += e * e;
    }
    return s;
}

// The squared distance from p to the triangle's own box: never more than to the triangle.
double triangle_box_distance_sq(const Vec3& p, const Vec3& v0, const Vec3& v1, const Vec3& v2) {
    const Vec3 lo = v0.cwiseMin(v1).cwiseMin(v2), hi = v0.cwiseMax(v1).cwiseMax(v2);
    return point_box_distance_sq(p, lo.data(), hi.data());
}

// Entry time in [0, t_max] of a point m + t d (relative to the centre of a ball of radius r,
// or relative to an axis with m, d perpendicular to it) into that ball or cylinder, for a
// point outside at t = 0. Returns false when it does not enter. The discriminant is formed
// as r^2 |d|^2 - |m x d|^2, which keeps its precision for long motions.
bool entry_root(const Vec3& m, const Vec3& d, double r, double t_max, double& t) {
    const double A = d.squaredNorm();
    const double B = m.dot(d);
    if (!(A > 0.0) || B >= 0.0) return false;  // not moving, or moving away
    const double disc = r * r * A - m.cross(d).squaredNorm();
    if (disc < 0.0) return false;
    const double C = m.squaredNorm() - r * r;
    t = C / (-B + std::sqrt(disc));  // = (-B - sqrt(disc)) / A, without cancellation
    return t >= 0.0 && t <= t_max;
}

}  // namespace

TriClosest closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
    // Voronoi regions of the vertices, edges and face (Ericson 2005, section 5.1.5).
    const Vec3 ab = b - a, ac = c - a, ap = p - a;
    const double d1 = ab.dot(ap), d2 = ac.dot(ap);
    if (d1 <= 0.0 && d2 <= 0.0) return make_closest(p, a, Vec3(1, 0, 0), TriFeature::Vertex);
    const Vec3 bp = p - b;
    const double d3 = ab.dot(bp), d4 = ac.dot(bp);
    if (d3 >= 0.0 && d4 <= d3) return make_closest(p, b, Vec3(0, 1, 0), TriFeature::Vertex);
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
        if (d1 - d3 <= 0.0) return closest_on_degenerate(p, a, b, c);
        const double v = d1 / (d1 - d3);
        return make_closest(p, a + v * ab, Vec3(1 - v, v, 0), TriFeature::Edge);
    }
    const Vec3 cp = p - c;
    const double d5 = ab.dot(cp), d6 = ac.dot(cp);
    if (d6 >= 0.0 && d5 <= d6) return make_closest(p, c, Vec3(0, 0, 1), TriFeature::Vertex);
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
        if (d2 - d6 <= 0.0) return closest_on_degenerate(p, a, b, c);
        const double w = d2 / (d2 - d6);
        return make_closest(p, a + w * ac, Vec3(1 - w, 0, w), TriFeature::Edge);
    }
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0) {
        const double den = (d4 - d3) + (d5 - d6);
        if (den <= 0.0) return closest_on_degenerate(p, a, b, c);
        const double w = (d4 - d3) / den;
        return make_closest(p, b + w * (c - b), Vec3(0, 1 - w, w), TriFeature::Edge);
    }
    const double sum = va + vb + vc;
    if (!(sum > 0.0)) return closest_on_degenerate(p, a, b, c);
    const double v = vb / sum, w = vc / sum;
    return make_closest(p, a + v * ab + w * ac, Vec3(1 - v - w, v, w), TriFeature::Face);
}

bool sweep_sphere_triangle(const Vec3& a, const Vec3& d, double r, const Vec3& v0, const Vec3& v1,
                           const Vec3& v2, double t_max, SweepHit& hit) {
    Vec3 n = (v1 - v0).cross(v2 - v0);
    const double len = n.norm();
    if (!(len > 0.0)) return false;
    n /= len;
    const double s0 = n.dot(a - v0);  // signed distance of the start centre from the plane
    const double sd = n.dot(d);       // its rate of change
    if (s0 < 0.0 && sd <= 0.0) return false;  // behind the face and not coming out: one-sided
    // the signed distance is linear in t: farther than r from the plane on one side over the
    // whole motion, the sphere touches no point of the plane, so none of the triangle
    const double s1 = s0 + t_max * sd;
    if ((s0 > r && s1 > r) || (s0 < -r && s1 < -r)) return false;

    // 1. The face: the plane's distance reaches r with the foot inside the triangle. If so,
    // this is the triangle's first contact (the plane is never farther than the triangle).
    const auto inside = [&](const Vec3& q, Vec3& bary) {
        const double b0 = n.dot((v1 - q).cross(v2 - q)) / len;
        const double b1 = n.dot((v2 - q).cross(v0 - q)) / len;
        const double b2 = 1.0 - b0 - b1;
        bary = Vec3(b0, b1, b2);
        return b0 >= 0.0 && b1 >= 0.0 && b2 >= 0.0;
    };
    if (sd < 0.0 && s0 >= 0.0) {
        const double t = s0 >= r ? (s0 - r) / (-sd) : 0.0;
        if (t > t_max) return false;
        const Vec3 c = a + t * d;
        const Vec3 q = c - n.dot(c - v0) * n;
        Vec3 bary;
        if (inside(q, bary)) {
            hit.hit = true;
            hit.t = t;
            hit.feature = TriFeature::Face;
            hit.point = q;
            hit.barycentric = bary;
            hit.normal = n;
            hit.center = c;
            return true;
        }
    }

    // 2. The edges (capsules without their caps) and 3. the vertices (spheres).
    bool found = false;
    double best = t_max;
    Vec3 best_q = Vec3::Zero(), best_b = Vec3::Zero();
    TriFeature best_f = TriFeature::Edge;
    const Vec3* v[3] = {&v0, &v1, &v2};
    for (int k = 0; k < 3; ++k) {
        const Vec3& p0 = *v[k];
        const Vec3& p1 = *v[(k + 1) % 3];
        const Vec3 e = p1 - p0, m = a - p0;
        const double ee = e.squaredNorm();
        if (!(ee > 0.0)) continue;
        const double md = m.dot(e), dd = d.dot(e);
        // the motion seen across the edge's line: the cylinder of radius r around it
        const Vec3 mp = m - (md / ee) * e, dp = d - (dd / ee) * e;
        double t = 0.0;
        if (mp.squaredNorm() < r * r) {
            if (mp.dot(dp) >= 0.0) continue;  // already inside the cylinder, not moving closer
        } else if (!entry_root(mp, dp, r, best, t)) {
            continue;
        }
        const double s = (md + t * dd) / ee;
        if (s < 0.0 || s > 1.0 || t > best || (found && t == best)) continue;
        const Vec3 q = p0 + s * e;
        if (n.dot(a + t * d - q) < 0.0) continue;  // touching it from behind the face
        found = true;
        best = t;
        best_q = q;
        best_f = TriFeature::Edge;
        best_b = Vec3::Zero();
        best_b[k] = 1.0 - s;
        best_b[(k + 1) % 3] = s;
    }
    for (int k = 0; k < 3; ++k) {
        const Vec3 m = a - *v[k];
        double t = 0.0;
        if (m.squaredNorm() < r * r) {
            if (m.dot(d) >= 0.0) continue;
        } else if (!entry_root(m, d, r, best, t)) {
            continue;
        }
        if (t > best || (found && t == best)) continue;
        if (n.dot(a + t * d - *v[k]) < 0.0) continue;
        found = true;
        best = t;
        best_q = *v[k];
        best_f = TriFeature::Vertex;
        best_b = Vec3::Zero();
        best_b[k] = 1.0;
    }
    if (!found) return false;
    const Vec3 c = a + best * d;
    const Vec3 off = c - best_q;
    const double dist = off.norm();
    hit.hit = true;
    hit.t = best;
    hit.feature = best_f;
    hit.point = best_q;
    hit.barycentric = best_b;
    hit.normal = dist > 0.0 ? Vec3(off / dist) : n;
    hit.center = c;
    return true;
}

// ---- the tree ------------------------------------------------------------------------

void Bvh::build(const std::vector<Vec3>& positions, const std::vector<std::array<int, 3>>& triangles) {
    const int n = static_cast<int>(triangles.size());
    const int nv = static_cast<int>(positions.size());
    std::vector<Vec3> centroids(triangles.size());
    for (int i = 0; i < n; ++i) {
        for (int k = 0; k < 3; ++k) {
            const int vi = triangles[i][k];
            if (vi < 0 || vi >= nv)
                throw std::invalid_argument("Bvh::build: triangle " + std::to_string(i) + " has vertex index " +
                                            std::to_string(vi) + ", expected 0.." + std::to_string(nv - 1));
        }
        centroids[i] = (positions[triangles[i][0]] + positions[triangles[i][1]] + positions[triangles[i][2]]) / 3.0;
    }
    std::vector<int> order(triangles.size());
    std::iota(order.begin(), order.end(), 0);
    nodes_.clear();
    leaf_vertices_.clear();
    nodes_.reserve(n > 0 ? 2 * static_cast<std::size_t>(n) : 0);
    depth_ = 0;
    num_vertices_ = positions.size();
    tris_.resize(triangles.size());
    tri_id_.resize(triangles.size());
    if (n == 0) return;
    build_node(0, n, 1, order, centroids);
    for (int s = 0; s < n; ++s) {
        tris_[s] = triangles[order[s]];
        tri_id_[s] = order[s];
    }
    list_leaf_vertices();
    nodes_.shrink_to_fit();
    refit(positions);
}

int Bvh::build_node(int begin, int end, int depth, std::vector<int>& order, const std::vector<Vec3>& centroids) {
    if (depth > kMaxDepth) throw std::logic_error("Bvh::build: tree deeper than kMaxDepth");
    depth_ = std::max(depth_, depth);
    const int index = static_cast<int>(nodes_.size());
    nodes_.emplace_back();
    if (end - begin <= kLeafSize) {
        std::sort(order.begin() + begin, order.begin() + end);
        nodes_[index].first = begin;
        nodes_[index].count = end - begin;
        return index;
    }
    // split at the object median along the widest axis of the centroids (ties by id)
    Vec3 lo = Vec3::Constant(kInf), hi = Vec3::Constant(-kInf);
    for (int i = begin; i < end; ++i) {
        lo = lo.cwiseMin(centroids[order[i]]);
        hi = hi.cwiseMax(centroids[order[i]]);
    }
    int axis = 0;
    const Vec3 ext = hi - lo;
    if (ext.y() > ext[axis]) axis = 1;
    if (ext.z() > ext[axis]) axis = 2;
    const int mid = begin + (end - begin) / 2;
    std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end, [&](int x, int y) {
        const double cx = centroids[x][axis], cy = centroids[y][axis];
        return cx < cy || (cx == cy && x < y);
    });
    build_node(begin, mid, depth + 1, order, centroids);
    const int right = build_node(mid, end, depth + 1, order, centroids);
    nodes_[index].first = right;
    nodes_[index].count = 0;
    return index;
}

// Each leaf's distinct vertices, sorted: a leaf's triangles are neighbours sharing about
// half their corners, so refit reads about half the vertices it would per triangle.
void Bvh::list_leaf_vertices() {
    leaf_vertices_.clear();
    leaf_vertices_.reserve(3 * tris_.size());
    for (Node& nd : nodes_) {
        if (nd.count == 0) continue;
        nd.vfirst = static_cast<std::int32_t>(leaf_vertices_.size());
        for (int s = nd.first; s < nd.first + nd.count; ++s)
            for (int k = 0; k < 3; ++k) leaf_vertices_.push_back(tris_[s][k]);
        const auto begin = leaf_vertices_.begin() + nd.vfirst;
        std::sort(begin, leaf_vertices_.end());
        leaf_vertices_.erase(std::unique(begin, leaf_vertices_.end()), leaf_vertices_.end());
        nd.vcount = static_cast<std::int32_t>(leaf_vertices_.size()) - nd.vfirst;
    }
    leaf_vertices_.shrink_to_fit();
}

// x and y as one two-double vector (one SSE2 min and max on x86-64), z alone; each lane is
// std::min / std::max's comparison, so the boxes are the same as coordinate by coordinate.
void Bvh::fit_leaf(Node& nd, const std::vector<Vec3>& positions) const {
    using D2 = double __attribute__((vector_size(16)));
    D2 lo_xy = {kInf, kInf}, hi_xy = {-kInf, -kInf};
    double lo_z = kInf, hi_z = -kInf;
    const int* v = leaf_vertices_.data() + nd.vfirst;
    for (int i = 0; i < nd.vcount; ++i) {
        const Vec3& p = positions[static_cast<std::size_t>(v[i])];
        const D2 xy = {p.x(), p.y()};
        lo_xy = xy < lo_xy ? xy : lo_xy;
        hi_xy = hi_xy < xy ? xy : hi_xy;
        lo_z = std::min(lo_z, p.z());
        hi_z = std::max(hi_z, p.z());
    }
    nd.lo[0] = lo_xy[0];
    nd.lo[1] = lo_xy[1];
    nd.lo[2] = lo_z;
    nd.hi[0] = hi_xy[0];
    nd.hi[1] = hi_xy[1];
    nd.hi[2] = hi_z;
}

void Bvh::refit(const std::vector<Vec3>& positions) {
    if (positions.size() != num_vertices_) throw std::invalid_argument("Bvh::refit: vertex count differs from build()");
    // pre-order: every child has a larger index than its parent, so one backward pass
    for (std::size_t i = nodes_.size(); i-- > 0;) {
        Node& nd = nodes_[i];
        if (nd.count > 0) {
            fit_leaf(nd, positions);
            continue;
        }
        const Node& l = nodes_[i + 1];
        const Node& r = nodes_[nd.first];
        for (int c = 0; c < 3; ++c) {
            nd.lo[c] = std::min(l.lo[c], r.lo[c]);
            nd.hi[c] = std::max(l.hi[c], r.hi[c]);
        }
    }
}

void Bvh::root_bounds(Vec3& lo, Vec3& hi) const {
    if (nodes_.empty()) {
        lo = Vec3::Constant(kInf);
        hi = Vec3::Constant(-kInf);
        return;
    }
    lo = Vec3(nodes_[0].lo[0], nodes_[0].lo[1], nodes_[0].lo[2]);
    hi = Vec3(nodes_[0].hi[0], nodes_[0].hi[1], nodes_[0].hi[2]);
}

SweepHit Bvh::sweep_sphere(const std::vector<Vec3>& positions, const Vec3& a, const Vec3& b, double r) const {
    SweepHit best;
    if (nodes_.empty()) return best;
    const Vec3 d = b - a;
    struct Entry {
        int node;
        double t;
    };
    Entry stack[kStackSize];
    int sp = 0;
    const SweepSegment seg(a, d);
    const double t_root = segment_box_entry(seg, nodes_[0].lo, nodes_[0].hi, r, 1.0);
    if (t_root == kInf) return best;
    // the box the sphere sweeps through: a triangle whose own box misses it cannot be hit
    // (a cheap cull before the exact face / edge / vertex test)
    const Vec3 sweep_lo = a.cwiseMin(b) - Vec3::Constant(r), sweep_hi = a.cwiseMax(b) + Vec3::Constant(r);
    stack[sp++] = {0, t_root};
    double t_best = 1.0;
    while (sp > 0) {
        const Entry e = stack[--sp];
        if (e.t > t_best) continue;
        const Node& nd = nodes_[e.node];
        if (nd.count > 0) {
            for (int s = nd.first; s < nd.first + nd.count; ++s) {
                SweepHit h;
                const auto& tri = tris_[s];
                const Vec3 &v0 = positions[tri[0]], &v1 = positions[tri[1]], &v2 = positions[tri[2]];
                if (((v0.cwiseMax(v1).cwiseMax(v2) - sweep_lo).minCoeff() < 0.0) ||
                    ((sweep_hi - v0.cwiseMin(v1).cwiseMin(v2)).minCoeff() < 0.0))
                    continue;
                if (sweep_sphere_triangle(a, d, r, v0, v1, v2, t_best, h) &&
                    (!best.hit || h.t < t_best)) {
                    best = h;
                    best.triangle = tri_id_[s];
                    t_best = h.t;
                }
            }
            continue;
        }
        const int li = e.node + 1, ri = nd.first;
        const double tl = segment_box_entry(seg, nodes_[li].lo, nodes_[li].hi, r, t_best);
        const double tr = segment_box_entry(seg, nodes_[ri].lo, nodes_[ri].hi, r, t_best);
        // nearer child on top; depth-first pre-order keeps at most depth + 1 entries
        if (tl <= tr) {
            if (tr != kInf) stack[sp++] = {ri, tr};
            if (tl != kInf) stack[sp++] = {li, tl};
        } else {
            if (tl != kInf) stack[sp++] = {li, tl};
            stack[sp++] = {ri, tr};
        }
    }
    return best;
}

ClosestHit Bvh::closest_point(const std::vector<Vec3>& positions, const Vec3& p, double max_distance) const {
    ClosestHit best;
    if (nodes_.empty() || !(max_distance >= 0.0)) return best;
    double best_d2 = max_distance * max_distance;
    Vec3 pseudo = Vec3::Zero();  // angle-weighted pseudo-normal of the closest feature so far
    int stack[kStackSize];
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
        const int ni = stack[--sp];
        const Node& nd = nodes_[ni];
        if (point_box_distance_sq(p, nd.lo, nd.hi) > best_d2) continue;
        if (nd.count > 0) {
            for (int s = nd.first; s < nd.first + nd.count; ++s) {
                const auto& tri = tris_[s];
                const Vec3& a = positions[tri[0]];
                const Vec3& b = positions[tri[1]];
                const Vec3& c = positions[tri[2]];
                const double box_d2 = triangle_box_distance_sq(p, a, b, c);  // a cheap cull first
                if (box_d2 > best_d2 + 1e-9 * std::max(box_d2, best_d2) + 1e-30) continue;
                const TriClosest tc = closest_on_triangle(p, a, b, c);
                const double tol = 1e-9 * std::max(tc.distance_sq, best_d2) + 1e-30;
                if (tc.distance_sq > best_d2 + tol) continue;
                const bool tie = best.found && tc.distance_sq >= best_d2 - tol;
                if (!tie) pseudo.setZero();
                if (!tie || tc.distance_sq < best_d2) {  // within a tie the nearest wins: order-free
                    best.found = true;
                    best.triangle = tri_id_[s];
                    best.feature = tc.feature;
                    best.point = tc.point;
                    best.barycentric = tc.barycentric;
                    best_d2 = tc.distance_sq;
                }
                Vec3 fn = (b - a).cross(c - a);
                const double fl = fn.norm();
                if (!(fl > 0.0)) continue;
                fn /= fl;
                double w = 1.0;
                if (tc.feature == TriFeature::Vertex) {  // the triangle's angle at that vertex
                    const int k = tc.barycentric[0] == 1.0 ? 0 : (tc.barycentric[1] == 1.0 ? 1 : 2);
                    const Vec3& o = positions[tri[k]];
                    const Vec3 e1 = (positions[tri[(k + 1) % 3]] - o).normalized();
                    const Vec3 e2 = (positions[tri[(k + 2) % 3]] - o).normalized();
                    w = std::acos(std::clamp(e1.dot(e2), -1.0, 1.0));
                }
                pseudo += w * fn;
            }
            continue;
        }
        const int li = ni + 1, ri = nd.first;
        const double dl = point_box_distance_sq(p, nodes_[li].lo, nodes_[li].hi);
        const double dr = point_box_distance_sq(p, nodes_[ri].lo, nodes_[ri].hi);
        if (dl <= dr) {
            stack[sp++] = ri;
            stack[sp++] = li;
        } else {
            stack[sp++] = li;
            stack[sp++] = ri;
        }
    }
    if (best.found) {
        best.distance = std::sqrt(best_d2);
        best.signed_distance = (p - best.point).dot(pseudo) < 0.0 ? -best.distance : best.distance;
    }
    return best;
}

namespace {

// Whether the ray p + s d (s >= 0) meets the box; inv = 1 / d per axis (inf for 0).
bool ray_meets_box(const Vec3& p, const Vec3& inv, const double lo[3], const double hi[3]) {
    double s0 = 0.0, s1 = kInf;
    for (int k = 0; k < 3; ++k) {
        double a = (lo[k] - p[k]) * inv[k], b = (hi[k] - p[k]) * inv[k];
        if (std::isnan(a) || std::isnan(b)) {  // d[k] = 0 with p on a slab face
            if (p[k] < lo[k] || p[k] > hi[k]) return false;
            continue;
        }
        if (a > b) std::swap(a, b);
        s0 = std::max(s0, a);
        s1 = std::min(s1, b);
        if (s0 > s1) return false;
    }
    return true;
}

// +1 / -1 when the ray p + s d (s > 0) crosses the triangle leaving through / entering its
// front side, 0 when it misses (Moller & Trumbore 1997); `ambiguous` near an edge or vertex.
int ray_crossing(const Vec3& p, const Vec3& d, const Vec3& v0, const Vec3& v1, const Vec3& v2, bool& ambiguous) {
    const Vec3 e1 = v1 - v0, e2 = v2 - v0;
    const Vec3 q = d.cross(e2);
    const double det = e1.dot(q);
    const double scale = e1.squaredNorm() + e2.squaredNorm();
    if (!(std::abs(det) > 1e-14 * scale)) return 0;  // the ray runs in the triangle's plane
    const Vec3 o = p - v0;
    const double u = o.dot(q) / det;
    const Vec3 r = o.cross(e1);
    const double v = d.dot(r) / det;
    const double s = e2.dot(r) / det;
    constexpr double eps = 1e-9;
    if (u < -eps || v < -eps || u + v > 1.0 + eps || s <= 0.0) return 0;
    if (u < eps || v < eps || u + v > 1.0 - eps) ambiguous = true;
    // det = e1 . (d x e2) = -d . (e1 x e2): < 0 when the ray runs along the outward normal,
    // i.e. leaves through the front
    return det < 0.0 ? 1 : -1;
}

}  // namespace

int Bvh::winding(const std::vector<Vec3>& positions, const Vec3& p, bool* ambiguous) const {
    static const std::array<Vec3, 3> dirs = {Vec3(0.2113, 0.9561, 0.2031).normalized(),
                                             Vec3(-0.6737, 0.3119, 0.6699).normalized(),
                                             Vec3(0.5378, -0.7423, -0.3997).normalized()};
    int w = 0;
    bool unsure = true;
    for (const Vec3& d : dirs) {
        unsure = false;
        w = ray_winding(positions, p, d, unsure);
        if (!unsure) break;
    }
    if (ambiguous) *ambiguous = unsure;
    return w;
}

int Bvh::ray_winding(const std::vector<Vec3>& positions, const Vec3& p, const Vec3& dir, bool& ambiguous) const {
    ambiguous = false;
    if (nodes_.empty()) return 0;
    const Vec3 inv(1.0 / dir.x(), 1.0 / dir.y(), 1.0 / dir.z());
    int winding = 0;
    int stack[kStackSize];
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
        const Node& nd = nodes_[stack[--sp]];
        if (!ray_meets_box(p, inv, nd.lo, nd.hi)) continue;
        if (nd.count > 0) {
            for (int s = nd.first; s < nd.first + nd.count; ++s) {
                const auto& tri = tris_[s];
                winding += ray_crossing(p, dir, positions[tri[0]], positions[tri[1]], positions[tri[2]], ambiguous);
            }
            continue;
        }
        stack[sp++] = nd.first;
        stack[sp++] = static_cast<int>(&nd - nodes_.data()) + 1;
    }
    return winding;
}

// Calls visit(slot) for each triangle slot whose own box is within r2 (squared, m²) of p,
// in traversal order (deterministic), until visit returns true; returns whether it did.
template <class Visit>
bool Bvh::visit_near(const std::vector<Vec3>& positions, const Vec3& p, double r2, double box_tol, Visit&& visit) const {
    int stack[kStackSize];
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
        const Node& nd = nodes_[stack[--sp]];
        if (point_box_distance_sq(p, nd.lo, nd.hi) > r2) continue;
        if (nd.count > 0) {
            for (int s = nd.first; s < nd.first + nd.count; ++s) {
                const auto& tri = tris_[s];
                const double box_d2 = triangle_box_distance_sq(p, positions[tri[0]], positions[tri[1]], positions[tri[2]]);
                if (box_d2 > r2 + box_tol * std::max(box_d2, r2) + (box_tol > 0.0 ? 1e-30 : 0.0)) continue;  // a cheap cull
                if (visit(s)) return true;
            }
            continue;
        }
        stack[sp++] = nd.first;
        stack[sp++] = static_cast<int>(&nd - nodes_.data()) + 1;
    }
    return false;
}

bool Bvh::any_within(const std::vector<Vec3>& positions, const Vec3& p, double max_distance) const {
    if (nodes_.empty() || !(max_distance >= 0.0)) return false;
    const double r2 = max_distance * max_distance;
    return visit_near(positions, p, r2, 1e-9, [&](int s) {
        const auto& tri = tris_[s];
        const double d2 = closest_on_triangle(p, positions[tri[0]], positions[tri[1]], positions[tri[2]]).distance_sq;
        return !(d2 > r2 + 1e-9 * std::max(d2, r2) + 1e-30);  // closest_point's test (a NaN distance counts)
    });
}

std::size_t Bvh::overlap_sphere(const std::vector<Vec3>& positions, const Vec3& center, double radius,
                                std::span<int> out) const {
    std::size_t count = 0;
    if (nodes_.empty() || !(radius >= 0.0)) return 0;
    const double r2 = radius * radius;
    visit_near(positions, center, r2, 0.0, [&](int s) {
        const auto& tri = tris_[s];
        if (closest_on_triangle(center, positions[tri[0]], positions[tri[1]], positions[tri[2]]).distance_sq > r2)
            return false;
        if (count < out.size()) out[count] = tri_id_[s];
        ++count;
        return false;
    });
    return count;
}

std::size_t Bvh::overlap_box(const std::vector<Vec3>& positions, const Vec3& lo, const Vec3& hi,
                             std::span<int> out) const {
    std::size_t count = 0;
    if (nodes_.empty()) return 0;
    const auto apart = [&](const double* l, const double* h) {
        return l[0] > hi.x() || h[0] < lo.x() || l[1] > hi.y() || h[1] < lo.y() || l[2] > hi.z() || h[2] < lo.z();
    };
    int stack[kStackSize];
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
        const Node& nd = nodes_[stack[--sp]];
        if (apart(nd.lo, nd.hi)) continue;
        if (nd.count == 0) {
            stack[sp++] = nd.first;
            stack[sp++] = static_cast<int>(&nd - nodes_.data()) + 1;
            continue;
        }
        for (int s = nd.first; s < nd.first + nd.count; ++s) {
            const auto& tri = tris_[s];
            const Vec3& v0 = positions[tri[0]];
            const Vec3& v1 = positions[tri[1]];
            const Vec3& v2 = positions[tri[2]];
            const Vec3 tl = v0.cwiseMin(v1).cwiseMin(v2), th = v0.cwiseMax(v1).cwiseMax(v2);
            if (apart(tl.data(), th.data())) continue;
            if (count < out.size()) out[count] = tri_id_[s];
            ++count;
        }
    }
    return count;
}

}  // namespace oph::haptics
