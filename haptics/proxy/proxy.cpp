// The god-object / proxy against a deforming triangle surface. See proxy.hpp.
// Units: metres. No allocation, lock or logging anywhere in update().
#include "haptics/proxy/proxy.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace oph::haptics {
namespace {

std::string problem(const char* field, double value, const char* expected) {
    std::ostringstream s;
    s << field << " = " << value << ": expected " << expected;
    return s.str();
}

// The triangle's frame (v0->v1, n x (v0->v1), n); false for a zero-area triangle.
bool triangle_frame(const Vec3& a, const Vec3& b, const Vec3& c, Mat3& frame) {
    const Vec3 e = b - a;
    Vec3 n = e.cross(c - a);
    const double ln = n.norm(), le = e.norm();
    if (!(ln > 0.0) || !(le > 0.0)) return false;
    n /= ln;
    const Vec3 e1 = e / le;
    frame.col(0) = e1;
    frame.col(1) = n.cross(e1);
    frame.col(2) = n;
    return true;
}

}  // namespace

std::string proxy_settings_problem(const ProxySettings& s) {
    if (!std::isfinite(s.radius_m) || !(s.radius_m > 0.0)) return problem("radius_m", s.radius_m, "a finite value > 0 (m)");
    if (!std::isfinite(s.skin_m) || !(s.skin_m > 0.0) || !(s.skin_m < s.radius_m))
        return problem("skin_m", s.skin_m, "a finite value > 0 and < radius_m (m)");
    if (!std::isfinite(s.friction_static) || !(s.friction_static >= 0.0))
        return problem("friction_static", s.friction_static, "a finite value >= 0");
    if (!std::isfinite(s.friction_dynamic) || !(s.friction_dynamic >= 0.0) ||
        !(s.friction_dynamic <= s.friction_static))
        return problem("friction_dynamic", s.friction_dynamic, "a finite value >= 0 and <= friction_static");
    if (s.release_after_ticks < 1 || s.release_after_ticks > 1000)
        return problem("release_after_ticks", s.release_after_ticks, "an integer in 1..1000");
    if (s.max_iterations < 1 || s.max_iterations > 64)
        return problem("max_iterations", s.max_iterations, "an integer in 1..64");
    return "";
}

Proxy::Proxy(const ProxySettings& settings) : settings_(settings) {}

void Proxy::reset(const Vec3& position_m) {
    position_ = position_m;
    stranded_ticks_ = 0;
    num_contacts_ = 0;
    primary_ = 0;
    sliding_ = false;
    iterations_ = 0;
}

// (1) The surface moved since the last tick: the primary contact's (triangle, barycentric)
// gives the new contact point, and the proxy is put back at point + direction * (r + skin),
// the direction kept in the triangle's own frame (the face normal for a face contact).
void Proxy::carry(const std::vector<Vec3>& positions, const std::vector<std::array<int, 3>>& triangles) {
    if (num_contacts_ == 0) return;
    const ProxyContact& c = contacts_[primary_];
    const auto& t = triangles[c.triangle];
    const Vec3& a = positions[t[0]];
    const Vec3& b = positions[t[1]];
    const Vec3& d = positions[t[2]];
    Mat3 frame;
    if (!triangle_frame(a, b, d, frame)) return;
    const Vec3 point = c.barycentric[0] * a + c.barycentric[1] * b + c.barycentric[2] * d;
    position_ = point + (settings_.radius_m + settings_.skin_m) * (frame * c.local_direction).normalized();
}

// The contact of the proxy with one triangle at the current position: the closest point
// and the plane tangent to the sphere there (the face's own plane, or at an edge or vertex
// the plane normal to l - point). False when farther than r + 2 skin or seen from behind.
bool Proxy::evaluate(const std::vector<Vec3>& positions, const std::vector<std::array<int, 3>>& triangles,
                     ProxyContact& c) const {
    const auto& t = triangles[c.triangle];
    const Vec3& a = positions[t[0]];
    const Vec3& b = positions[t[1]];
    const Vec3& d = positions[t[2]];
    const TriClosest tc = closest_on_triangle(position_, a, b, d);
    Vec3 fn = (b - a).cross(d - a);
    const double fl = fn.norm();
    const double dist = std::sqrt(tc.distance_sq);
    if (!(fl > 0.0) || dist > settings_.radius_m + 2.0 * settings_.skin_m || fn.dot(position_ - tc.point) < 0.0)
        return false;
    fn /= fl;
    c.feature = tc.feature;
    c.across = -1;  // found again by the search that follows, while it still touches
    c.barycentric = tc.barycentric;
    c.point = tc.point;
    c.normal = fn;
    c.tangent_plane = false;
    if (tc.feature != TriFeature::Face && dist > 0.0) {  // the sphere's tangent plane there
        c.normal = (position_ - tc.point) / dist;
        c.tangent_plane = true;
    }
    return true;
}

// Re-evaluates every contact at the current proxy position; drops those no longer touching.
// Returns whether any was dropped.
bool Proxy::refresh(const std::vector<Vec3>& positions, const std::vector<std::array<int, 3>>& triangles) {
    bool dropped = false;
    int k = 0;
    for (int i = 0; i < num_contacts_; ++i) {
        ProxyContact c = contacts_[i];
        if (!evaluate(positions, triangles, c)) {
            dropped = true;
            continue;
        }
        contacts_[k++] = c;
    }
    num_contacts_ = k;
    if (primary_ >= num_contacts_) primary_ = 0;
    return dropped;
}

// Adds the triangles the sphere touches (within r + 2 skin) whose planes are new: the hand-
// over from a triangle to its neighbour when the proxy slides across an edge, and a surface
// that moved onto the proxy. Nearest first, up to the spare slots.
void Proxy::acquire(const std::vector<Vec3>& positions, const std::vector<std::array<int, 3>>& triangles,
                    const Bvh& bvh) {
    constexpr int kCapacity = 32;
    std::array<int, kCapacity> ids;
    const std::size_t found = bvh.overlap_sphere(positions, position_, settings_.radius_m + 2.0 * settings_.skin_m, ids);
    const int n = static_cast<int>(std::min<std::size_t>(found, kCapacity));
    const double tol = 1e-9 * settings_.radius_m;
    const auto same_plane = [&](const ProxyContact& x, const ProxyContact& y) {
        return x.normal.dot(y.normal) > 1.0 - 1e-10 && std::abs(x.normal.dot(x.point - y.point)) <= tol;
    };
    const int slots = kMaxContacts + 1 - num_contacts_;
    ProxyContact cand[kMaxContacts + 1];
    double dist[kMaxContacts + 1];
    int nc = 0;
    for (int j = 0; j < n; ++j) {
        ProxyContact c;
        c.triangle = ids[j];
        bool known = false;
        for (int i = 0; i < num_contacts_ && !known; ++i) known = contacts_[i].triangle == c.triangle;
        if (known || !evaluate(positions, triangles, c)) continue;
        for (int i = 0; i < num_contacts_ && !known; ++i) {
            known = same_plane(contacts_[i], c);
            // the same tangent plane at the same edge point: the triangle across that edge
            if (known && c.feature == TriFeature::Edge && contacts_[i].feature == TriFeature::Edge)
                contacts_[i].across = c.triangle;
        }
        if (known) continue;
        const double dc = (position_ - c.point).squaredNorm();
        int dup = -1;
        for (int i = 0; i < nc && dup < 0; ++i)
            if (same_plane(cand[i], c)) dup = i;
        if (dup >= 0) {
            if (dc < dist[dup]) cand[dup] = c, dist[dup] = dc;
            continue;
        }
        if (nc == slots && (nc == 0 || dc >= dist[nc - 1])) continue;
        int at = nc < slots ? nc++ : nc - 1;  // insert sorted by distance, dropping the farthest
        while (at > 0 && dist[at - 1] > dc) {
            cand[at] = cand[at - 1];
            dist[at] = dist[at - 1];
            --at;
        }
        cand[at] = c;
        dist[at] = dc;
    }
    for (int i = 0; i < nc; ++i) contacts_[num_contacts_++] = cand[i];
    prune();
}

// An edge or vertex contact whose point lies in the plane of a face contact is implied by
// it: with the proxy over that face at r + skin from its plane, it is at least as far from
// any point of the plane. Keeping its linearised plane would only make the goal creep up a
// convex crease by halves (a plane tangent to the edge's cylinder); without it the proxy
// steps over the crease and is handed over to the next face in a few iterations, the sweep
// still stopping it at anything in the way.
void Proxy::prune() {
    const double tol = 1e-9 * settings_.radius_m;
    int k = 0;
    for (int i = 0; i < num_contacts_; ++i) {
        const ProxyContact& c = contacts_[i];
        bool implied = false;
        for (int j = 0; j < num_contacts_ && !implied && c.tangent_plane; ++j)
            implied = j != i && c.tangent_plane && !contacts_[j].tangent_plane &&
                      std::abs(contacts_[j].normal.dot(c.point - contacts_[j].point)) <= tol;
        if (!implied) contacts_[k++] = c;
    }
    num_contacts_ = k;
    if (primary_ >= num_contacts_) primary_ = 0;
}

// (2) min |x - target| subject to n_i . x >= c_i (Zilles & Salisbury 1994): the optimum lies
// on some subset of at most three planes, solved exactly (projection on a plane, on the line
// of two, the vertex of three) with Lagrange multipliers lambda = G^-1 (c - N target),
// G = N N^T. Among the subsets whose multipliers are >= 0 and whose point satisfies every
// plane, the closest to the target wins. Contacts not in that subset are dropped (the goal
// moves away from them). Returns false (and keeps everything) when no subset is feasible.
bool Proxy::solve(const Vec3& target, bool record_depth, Vec3& goal, bool held, bool drop) {
    const int m = num_contacts_;
    const double R = settings_.radius_m + settings_.skin_m;
    const double tol = 1e-9 * settings_.radius_m;
    Plane pl[kMaxContacts + 1];
    for (int i = 0; i < m; ++i) pl[i] = {contacts_[i].normal, contacts_[i].normal.dot(contacts_[i].point) + R};
    double best = std::numeric_limits<double>::infinity();
    unsigned best_mask = 0;
    double best_lambda[kMaxContacts + 1] = {};
    for (unsigned mask = 0; mask < (1u << m); ++mask) {
        int idx[3];
        int k = 0;
        bool too_many = false;
        for (int i = 0; i < m; ++i)
            if (mask & (1u << i)) {
                if (k == 3) too_many = true;
                else idx[k++] = i;
            }
        if (too_many) continue;
        double lam[3] = {0, 0, 0};
        Vec3 x = target;
        if (k == 1) {
            lam[0] = pl[idx[0]].c - pl[idx[0]].n.dot(target);
        } else if (k == 2) {
            const double g = pl[idx[0]].n.dot(pl[idx[1]].n);
            const double det = 1.0 - g * g;
            if (!(det > 1e-12)) continue;  // parallel planes: a smaller subset covers them
            const double r0 = pl[idx[0]].c - pl[idx[0]].n.dot(target);
            const double r1 = pl[idx[1]].c - pl[idx[1]].n.dot(target);
            lam[0] = (r0 - g * r1) / det;
            lam[1] = (r1 - g * r0) / det;
        } else if (k == 3) {
            Mat3 N;
            for (int j = 0; j < 3; ++j) N.row(j) = pl[idx[j]].n.transpose();
            const double det = N.determinant();
            if (!(std::abs(det) > 1e-6)) continue;  // nearly dependent normals
            const Mat3 G = N * N.transpose();
            const Vec3 rhs(pl[idx[0]].c - pl[idx[0]].n.dot(target), pl[idx[1]].c - pl[idx[1]].n.dot(target),
                           pl[idx[2]].c - pl[idx[2]].n.dot(target));
            const Vec3 l = G.inverse() * rhs;
            lam[0] = l[0];
            lam[1] = l[1];
            lam[2] = l[2];
        }
        bool ok = true;
        for (int j = 0; j < k; ++j) {
            if (lam[j] < -tol) ok = false;
            x += lam[j] * pl[idx[j]].n;
        }
        if (!ok) continue;
        for (int i = 0; i < m && ok; ++i) ok = pl[i].n.dot(x) >= pl[i].c - tol;
        if (!ok) continue;
        const double d2 = (x - target).squaredNorm();
        if (d2 < best) {
            best = d2;
            best_mask = mask;
            goal = x;
            for (int i = 0, j = 0; i < m; ++i) best_lambda[i] = (mask & (1u << i)) ? std::max(0.0, lam[j++]) : 0.0;
        }
    }
    if (best == std::numeric_limits<double>::infinity()) return false;
    if (!drop) {  // the multipliers only (friction: the depth for the real device target)
        for (int i = 0; i < m; ++i) contacts_[i].depth_m = best_lambda[i];
        primary_ = 0;
        for (int i = 1; i < m; ++i)
            if (contacts_[i].depth_m > contacts_[primary_].depth_m) primary_ = i;
        return true;
    }
    // keep the subset's planes, then (up to three in all) those the goal still touches
    // with a zero multiplier: a target on the surface (friction holding the proxy) keeps them,
    // held by friction within a skin of the plane (still touching: evaluate keeps r + 2 skin)
    const double keep_tol = held ? std::max(tol, settings_.skin_m) : tol;
    bool keep[kMaxContacts + 1] = {};
    int kept = 0;
    for (int i = 0; i < m; ++i)
        if (best_mask & (1u << i)) keep[i] = true, ++kept;
    for (int i = 0; i < m && kept < kMaxContacts; ++i)
        if (!keep[i] && std::abs(pl[i].n.dot(goal) - pl[i].c) <= keep_tol) keep[i] = true, ++kept;
    int k = 0;
    for (int i = 0; i < m; ++i)
        if (keep[i]) {
            contacts_[k] = contacts_[i];
            if (record_depth) contacts_[k].depth_m = best_lambda[i];
            ++k;
        }
    num_contacts_ = k;
    primary_ = 0;
    for (int i = 1; i < k; ++i)
        if (contacts_[i].depth_m > contacts_[primary_].depth_m) primary_ = i;
    return true;
}

// A surface that moved onto a free proxy between ticks (a physics step can carry it
// millimetres, e.g. a rebound under the force-based coupling) would leave the proxy inside:
// put it back outside, above the closest surface point, in contact with that triangle.
// The search radius is relative (20 proxy radii), so no threshold is absolute.
void Proxy::depenetrate(const std::vector<Vec3>& positions, const std::vector<std::array<int, 3>>& triangles,
                        const Bvh& bvh) {
    const double clearance = settings_.radius_m + settings_.skin_m;
    const ClosestHit ch = bvh.closest_point(positions, position_, 20.0 * settings_.radius_m);
    if (!ch.found || ch.signed_distance >= settings_.radius_m + 0.5 * settings_.skin_m) return;
    Vec3 out = position_ - ch.point;  // outward when the centre is in front of the surface
    if (ch.signed_distance < 0.0) out = -out;
    const double len = out.norm();
    if (len > 1e-12 * settings_.radius_m) {
        out /= len;
    } else {  // the centre on the surface: the face normal
        const auto& t = triangles[ch.triangle];
        out = (positions[t[1]] - positions[t[0]]).cross(positions[t[2]] - positions[t[0]]).normalized();
    }
    position_ = ch.point + clearance * out;
    SweepHit hit;
    hit.hit = true;
    hit.t = 0.0;
    hit.triangle = ch.triangle;
    hit.feature = ch.feature;
    hit.point = ch.point;
    hit.barycentric = ch.barycentric;
    hit.normal = out;
    hit.center = position_;
    add_contact(hit);
}

void Proxy::add_contact(const SweepHit& hit) {
    ProxyContact c;
    c.triangle = hit.triangle;
    c.feature = hit.feature;
    c.barycentric = hit.barycentric;
    c.point = hit.point;
    c.normal = hit.normal;
    c.tangent_plane = hit.feature != TriFeature::Face;
    for (int i = 0; i < num_contacts_; ++i)
        if (contacts_[i].triangle == hit.triangle) {
            contacts_[i] = c;
            return;
        }
    if (num_contacts_ == kMaxContacts + 1) {  // no feasible subset last time: forget the oldest
        for (int i = 1; i < num_contacts_; ++i) contacts_[i - 1] = contacts_[i];
        --num_contacts_;
    }
    contacts_[num_contacts_++] = c;
}

// (3) Force shading: the normal blended from the vertex normals at the contact's
// barycentric coordinates (Morgenbesser & Srinivasan 1996).
Vec3 Proxy::shaded_normal(const ProxyContact& c, const std::vector<Vec3>& normals,
                          const std::vector<std::array<int, 3>>& triangles) const {
    const auto& t = triangles[c.triangle];
    const Vec3 n = c.barycentric[0] * normals[t[0]] + c.barycentric[1] * normals[t[1]] + c.barycentric[2] * normals[t[2]];
    const double l = n.norm();
    return l > 0.0 ? Vec3(n / l) : c.normal;
}

// After the last move: contacts re-evaluated at the final position, their direction stored
// in the triangle frame (for carry), and with force shading the blended normal reported.
void Proxy::finish(const std::vector<Vec3>& positions, const std::vector<Vec3>& normals,
                   const std::vector<std::array<int, 3>>& triangles) {
    const int before = num_contacts_;
    double depth[kMaxContacts + 1];
    int tri[kMaxContacts + 1];
    for (int i = 0; i < before; ++i) {
        depth[i] = contacts_[i].depth_m;
        tri[i] = contacts_[i].triangle;
    }
    refresh(positions, triangles);
    primary_ = 0;
    const bool shade = settings_.force_shading && normals.size() == positions.size();
    for (int i = 0; i < num_contacts_; ++i) {
        ProxyContact& c = contacts_[i];
        for (int j = 0; j < before; ++j)
            if (tri[j] == c.triangle) c.depth_m = depth[j];
        const auto& t = triangles[c.triangle];
        Mat3 frame;
        const Vec3 off = position_ - c.point;
        const double l = off.norm();
        if (triangle_frame(positions[t[0]], positions[t[1]], positions[t[2]], frame) && l > 0.0)
            c.local_direction = frame.transpose() * (off / l);
        if (!c.tangent_plane) c.local_direction = Vec3::UnitZ();
        if (shade && !c.tangent_plane) c.normal = shaded_normal(c, normals, triangles);
        if (c.depth_m > contacts_[primary_].depth_m) primary_ = i;
    }
    if (num_contacts_ == 0) sliding_ = false;
}

// One contact, at an edge: on its linearised tangent plane the sphere creeps round the edge
// a small step an iteration (each step leaves the cylinder the edge's clearance makes and the
// next re-linearises; for a target deeper than r + skin beyond the edge the steps even grow),
// where the exact goal is one step away. Near the edge the surface the centre must stay on is
// the plane of each of the two faces at r + skin, over its face, and between them the cylinder
// of radius r + skin round the edge. The goal is the nearest of those pieces' points nearest
// the target (the target pushed out along a face's normal, or radially from the edge), among
// those that lie on their piece; none: the tangent plane's goal stands. The sweep still stops
// the sphere at anything in the way.
namespace {

struct EdgeFace {
    Vec3 a, b, d, n;  // corners and unit normal
};

bool edge_face(const std::vector<Vec3>& positions, const std::array<int, 3>& t, EdgeFace& f) {
    f.a = positions[t[0]];
    f.b = positions[t[1]];
    f.d = positions[t[2]];
    f.n = (f.b - f.a).cross(f.d - f.a);
    const double l = f.n.norm();
    if (!(l > 0.0)) return false;
    f.n /= l;
    return true;
}

}  // namespace

bool Proxy::exact_edge_goal(const std::vector<Vec3>& positions, const std::vector<std::array<int, 3>>& triangles,
                            const ProxyContact& c, const Vec3& target, EdgeStep& step) const {
    if (!c.tangent_plane || c.feature != TriFeature::Edge) return false;
    EdgeFace faces[2];
    int nf = 0;
    if (edge_face(positions, triangles[c.triangle], faces[0])) ++nf;
    if (nf == 1 && c.across >= 0 && edge_face(positions, triangles[c.across], faces[1])) ++nf;
    if (nf == 0) return false;
    // the edge: between the corners the contact point weighs
    const auto& t = triangles[c.triangle];
    int lo = 0;
    for (int k = 1; k < 3; ++k)
        if (c.barycentric[k] < c.barycentric[lo]) lo = k;
    const Vec3& e0 = positions[t[(lo + 1) % 3]];
    const Vec3 e = positions[t[(lo + 2) % 3]] - e0;
    const double ee = e.squaredNorm();
    if (!(ee > 0.0)) return false;
    const double clearance = settings_.radius_m + settings_.skin_m;
    const Vec3 here = e0 + std::clamp((position_ - e0).dot(e) / ee, 0.0, 1.0) * e;  // the edge point rolled round
    double best = std::numeric_limits<double>::infinity();
    for (int i = 0; i < nf; ++i) {  // a face's plane, over the face: rolled onto it, then slid
        const EdgeFace& f = faces[i];
        const double beyond = clearance - f.n.dot(target - f.a);
        if (!(beyond > 0.0)) continue;
        const Vec3 over = target + beyond * f.n;
        if (closest_on_triangle(over, f.a, f.b, f.d).feature != TriFeature::Face) continue;
        if (beyond < best) best = beyond, step = {over, here, here, f.n};
    }
    // the cylinder round the edge, between the faces: rolled round to the target's direction
    const double s = (target - e0).dot(e) / ee;
    const Vec3 foot = e0 + s * e;
    const Vec3 v = target - foot;
    const double len = v.norm();
    bool between = s > 0.0 && s < 1.0 && len > 0.0 && len < clearance && v.dot(c.normal) > 0.0;
    for (int i = 0; i < nf && between; ++i) {  // over neither face: v points away from each
        Vec3 into = faces[i].n.cross(e);         // in face i's plane, across the edge
        if (into.dot((faces[i].a + faces[i].b + faces[i].d) / 3.0 - e0) < 0.0) into = -into;
        between = into.dot(v) <= 0.0;
    }
    if (between && clearance - len < best) {
        best = clearance - len;
        step = {foot + (clearance / len) * v, here, foot, v / len};
    }
    return best < std::numeric_limits<double>::infinity();
}

// Rolls the sphere round the edge from where it is to step.edge_to + (r + skin) step.towards:
// out from the edge to r + skin first, then in equal chords, each short enough to stay within
// 0.45 skin of the cylinder (a chord across angle a dips (r + skin)(1 - cos(a / 2)) inside
// it), so that no chord's sweep (at r + skin / 2) meets the edge itself. The straight sweep to
// the goal that follows runs along the face's plane, or is nil on the cylinder. Each move is
// swept: the first hit stops the roll (returned). False: a roll of more than 64 chords (a skin
// under about 1e-4 of the radius), left to the tangent plane.
bool Proxy::roll_round_edge(const std::vector<Vec3>& positions, const Bvh& bvh, double r_hit, const EdgeStep& step,
                            SweepHit& hit) {
    const double clearance = settings_.radius_m + settings_.skin_m;
    Vec3 from = position_ - step.edge_from;
    const double from_len = from.norm();
    if (!(from_len > 0.0)) return false;
    from /= from_len;
    const double angle = std::atan2(from.cross(step.towards).norm(), from.dot(step.towards));
    const double chord = 2.0 * std::acos(std::max(0.0, 1.0 - 0.45 * settings_.skin_m / clearance));
    if (!(chord > 0.0) || !(angle <= 64.0 * chord)) return false;
    const int n = std::max(1, static_cast<int>(std::ceil(angle / chord)));
    const double sin_angle = std::sin(angle);
    if (from_len < clearance) {  // a hit left it nearer the edge: out to the cylinder
        const Vec3 out = step.edge_from + clearance * from;
        hit = bvh.sweep_sphere(positions, position_, out, r_hit);
        if (hit.hit) return true;
        position_ = out;
    }
    for (int k = 1; k <= n && sin_angle > 1e-12; ++k) {
        const double f = static_cast<double>(k) / n;  // slerp from `from` to `towards`
        const Vec3 dir = (std::sin((1.0 - f) * angle) * from + std::sin(f * angle) * step.towards) / sin_angle;
        const Vec3 next = step.edge_from + f * (step.edge_to - step.edge_from) + clearance * dir;
        hit = bvh.sweep_sphere(positions, position_, next, r_hit);
        if (hit.hit) return true;
        position_ = next;
    }
    return true;
}

void Proxy::update(const std::vector<Vec3>& positions, const std::vector<Vec3>& normals,
                   const std::vector<std::array<int, 3>>& triangles, const Bvh& bvh,
                   const Vec3& device_position_m) {
    iterations_ = 0;
    if (!device_position_m.allFinite() || bvh.empty()) return;  // a lost reading: stay
    const double r_hit = settings_.radius_m + 0.5 * settings_.skin_m;  // sweeps stop here,
    // half a skin inside the planes at r + skin, so sliding along a plane never re-hits it
    const double move_eps = 1e-12 * settings_.radius_m;
    const bool shade = settings_.force_shading && normals.size() == positions.size();
    const bool friction = settings_.friction_static > 0.0 || settings_.friction_dynamic > 0.0;

    escaped_ = false;
    carry(positions, triangles);
    release_if_stranded(positions, bvh, device_position_m);
    if (num_contacts_ == 0) depenetrate(positions, triangles, bvh);
    Vec3 target = device_position_m;
    bool target_fixed = false;  // shading and friction adjust the target once per tick
    bool held = false;          // the target is friction's: contacts are kept while touching
    bool exact_blocked = false; // the exact edge step made no way this tick
    for (int it = 0; it < settings_.max_iterations; ++it) {
        iterations_ = it + 1;
        const bool dropped = refresh(positions, triangles);
        // look for touching triangles at the start, after a contact was lost, and while one
        // is at an edge or vertex (the hand-over to the neighbour); contacts that are all in
        // their faces' interiors need no search: anything new in the way is swept into
        bool at_feature = false;
        for (int i = 0; i < num_contacts_; ++i) at_feature = at_feature || contacts_[i].tangent_plane;
        if (it == 0 || dropped || at_feature) acquire(positions, triangles, bvh);
        Vec3 goal = position_;
        if (!solve(target, !target_fixed, goal, held)) goal = position_;
        EdgeStep roll;
        bool exact = !friction && !exact_blocked && num_contacts_ == 1 &&
                     exact_edge_goal(positions, triangles, contacts_[0], target, roll);
        const Vec3 plane_goal = goal;
        if (exact) goal = roll.goal;
        if (!target_fixed && num_contacts_ > 0) {
            target_fixed = true;
            // (3) Ruspini et al. 1997 force shading: the sub-goal is the target projected on
            // the plane through the proxy normal to the shaded normal; the proxy then follows
            // the sub-goal with the true face constraints.
            if (shade && num_contacts_ == 1 && !contacts_[0].tangent_plane) {
                // kept on the face (an equality while the device is below it), so the shaded
                // sub-goal cannot lift the proxy off
                const ProxyContact& c = contacts_[0];
                const Vec3 ns = shaded_normal(c, normals, triangles);
                target -= (target - position_).dot(ns) * ns;
                target -= (c.normal.dot(target - c.point) - (settings_.radius_m + settings_.skin_m)) * c.normal;
                if (!solve(target, false, goal)) goal = position_;
            }
            // (4) friction cone: t = frictionless tangential motion, depth = |target - goal|;
            // stick while |t| <= mu_s depth; sliding, lag mu_d depth behind the goal
            if (friction && num_contacts_ > 0) {
                const Vec3 t = goal - position_;
                const double tn = t.norm();
                const double depth = (target - goal).norm();
                if (!sliding_ && tn > settings_.friction_static * depth) sliding_ = true;
                if (sliding_ && tn <= settings_.friction_dynamic * depth) sliding_ = false;
                target = sliding_ ? Vec3(position_ + t * (1.0 - settings_.friction_dynamic * depth / tn)) : position_;
                // the friction target lies on or inside the frictionless solution's planes
                // (sticking: the proxy itself), so solve() would drop them as the goal no
                // longer moves into them; the contacts and depths of the frictionless solve
                // are kept (solve only removes contacts, and its goal satisfies all of them)
                std::array<ProxyContact, kMaxContacts + 1> kept;
                const int num_kept = num_contacts_, primary_kept = primary_;
                for (int i = 0; i < num_kept; ++i) kept[i] = contacts_[i];
                held = true;
                if (!solve(target, false, goal, held)) goal = position_;
                for (int i = 0; i < num_kept; ++i) contacts_[i] = kept[i];
                num_contacts_ = num_kept;
                primary_ = primary_kept;
            }
        }
        if ((goal - position_).norm() <= move_eps && !dropped) break;
        const Vec3 start = position_;
        SweepHit hit;
        if (exact && !roll_round_edge(positions, bvh, r_hit, roll, hit)) {  // round the edge first
            exact = false;
            goal = plane_goal;  // too long a roll: the tangent plane's step
        }
        if (!hit.hit && (goal - position_).norm() > move_eps)  // (the roll may end at the goal)
            hit = bvh.sweep_sphere(positions, position_, goal, r_hit);
        // the exact step met something within a skin of where it began: the tangent plane's
        // steps for the rest of this tick
        if (exact && hit.hit && (hit.center - start).norm() < settings_.skin_m) exact_blocked = true;
        if (hit.hit) {
            position_ = hit.center;
            add_contact(hit);
            continue;
        }
        position_ = goal;
    }
    // held by friction: the depths are the multipliers for the real device target at the
    // final contacts (a contact handed over while sliding has none of its own yet)
    if (held && num_contacts_ > 0) {
        refresh(positions, triangles);
        Vec3 unused = position_;
        if (num_contacts_ > 0) solve(device_position_m, false, unused, true, false);
    }
    finish(positions, normals, triangles);
}

int Proxy::winding(const std::vector<Vec3>& positions, const Bvh& bvh, const Vec3& p) const {
    return bvh.winding(positions, p);
}

void Proxy::release_if_stranded(const std::vector<Vec3>& positions, const Bvh& bvh, const Vec3& device_m) {
    if (!closed_surface_ || num_contacts_ == 0) {  // a free proxy goes to the device anyway
        stranded_ticks_ = 0;
        return;
    }
    const double reach = settings_.radius_m + 2.0 * settings_.skin_m;
    const bool device_free = !bvh.any_within(positions, device_m, reach) &&
                             winding(positions, bvh, device_m) == 0;
    stranded_ticks_ = device_free ? stranded_ticks_ + 1 : 0;
    if (stranded_ticks_ < settings_.release_after_ticks) return;
    reset(device_m);
    escaped_ = true;
    ++escapes_;
}

bool closed_surface(const std::vector<std::array<int, 3>>& triangles) {
    std::vector<std::pair<int, int>> edges;
    edges.reserve(3 * triangles.size());
    for (const auto& t : triangles)
        for (int k = 0; k < 3; ++k) edges.emplace_back(t[k], t[(k + 1) % 3]);
    std::sort(edges.begin(), edges.end());
    if (std::adjacent_find(edges.begin(), edges.end()) != edges.end()) return false;  // an edge used twice one way
    for (const auto& [a, b] : edges)
        if (!std::binary_search(edges.begin(), edges.end(), std::make_pair(b, a))) return false;
    return !triangles.empty();
}

double Proxy::penetration(const std::vector<Vec3>& positions, const Bvh& bvh) const {
    if (bvh.empty()) return std::numeric_limits<double>::infinity();
    const double reach = kPenetrationReach * settings_.radius_m;
    // in contact, the surface is no farther than the nearest contact point: the search needs
    // look no farther (the same answer, at a fraction of the cost)
    double bound = reach;
    for (int i = 0; i < num_contacts_; ++i) bound = std::min(bound, (position_ - contacts_[i].point).norm());
    ClosestHit h = bvh.closest_point(positions, position_, std::min(reach, bound * (1.0 + 1e-6) + 1e-12));
    // the contacts are on the surface update() last saw; asked about another, search in full
    if (!h.found && bound < reach) h = bvh.closest_point(positions, position_, reach);
    if (h.found) return h.signed_distance - settings_.radius_m;
    const bool inside = closed_surface_ && winding(positions, bvh, position_) != 0;
    return (inside ? -reach : reach) - settings_.radius_m;
}

}  // namespace oph::haptics
