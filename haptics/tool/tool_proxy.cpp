#include "haptics/tool/tool_proxy.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <Eigen/Eigenvalues>

#include "haptics/tool/segment_triangle.hpp"
#include "haptics/tool/tool_clearance.hpp"

namespace oph::haptics {

std::string tool_proxy_settings_problem(const ToolProxySettings& s) {
    std::ostringstream o;
    if (!(s.skin_m > 0.0 && s.skin_m <= 1e-3)) o << "skin_m = " << s.skin_m << ": expected (0, 0.001] m";
    else if (!(s.reach_m > s.skin_m && s.reach_m <= 0.05)) o << "reach_m = " << s.reach_m << ": expected (skin_m, 0.05] m";
    else if (!(s.first_reach_m > s.skin_m && s.first_reach_m <= s.reach_m))
        o << "first_reach_m = " << s.first_reach_m << ": expected (skin_m, reach_m] m";
    else if (!(s.k_f_N_per_m > 0.0 && s.k_f_N_per_m <= 1e6)) o << "k_f_N_per_m = " << s.k_f_N_per_m << ": expected (0, 1e6] N/m";
    else if (!(s.k_t_Nm_per_rad > 0.0 && s.k_t_Nm_per_rad <= 1e3))
        o << "k_t_Nm_per_rad = " << s.k_t_Nm_per_rad << ": expected (0, 1000] N m/rad";
    else if (s.max_iterations < 1 || s.max_iterations > 64) o << "max_iterations = " << s.max_iterations << ": expected 1..64";
    else if (s.solver_steps < 1 || s.solver_steps > 1000) o << "solver_steps = " << s.solver_steps << ": expected 1..1000";
    else if (s.fresh_steps < 1 || s.fresh_steps > 64) o << "fresh_steps = " << s.fresh_steps << ": expected 1..64";
    else if (s.release_after_ticks < 1 || s.release_after_ticks > 100000)
        o << "release_after_ticks = " << s.release_after_ticks << ": expected 1..100000";
    return o.str();
}

ToolProxy::ToolProxy(const ToolDesc& tool, const ToolProxySettings& settings)
    : tool_(tool), settings_(settings), extent_m_(tool.extent_m()) {
    if (tool.parts.empty()) throw std::invalid_argument("tool proxy: the tool has no parts");
    if (const std::string p = tool_problem(tool); !p.empty()) throw std::invalid_argument("tool '" + tool.name + "': " + p);
    if (const std::string p = tool_proxy_settings_problem(settings); !p.empty())
        throw std::invalid_argument("tool proxy: " + p);
}

void ToolProxy::release_if_stranded(const std::vector<Vec3>& positions, const std::vector<std::array<int, 3>>& triangles,
                                    const Bvh& bvh, const Vec3& device_m, const Quat& device_q) {
    escaped_ = false;
    // at the device's pose already (within a skin, and turned by at most a skin at the tool's
    // extent): nothing to release
    const double turn_m = extent_m_ * orientation_.angularDistance(device_q);
    if (!closed_surface_ || ((position_ - device_m).norm() <= settings_.skin_m && turn_m <= settings_.skin_m)) {
        stranded_ticks_ = 0;
        return;
    }
    const bool device_clear = tool_clear_of_surface(tool_, device_m, device_q, 2.0 * settings_.skin_m, positions,
                                                    triangles, bvh, std::span<int>(candidate_));
    stranded_ticks_ = device_clear ? stranded_ticks_ + 1 : 0;
    if (stranded_ticks_ < settings_.release_after_ticks) return;
    reset(device_m, device_q);
    stranded_ticks_ = 0;
    escaped_ = true;
    ++escapes_;
}

void ToolProxy::reset(const Vec3& position_m, const Quat& orientation) {
    position_ = position_m;
    orientation_ = orientation.normalized();
    num_pairs_ = 0;
    in_contact_ = false;
    penetration_m_ = settings_.reach_m + settings_.skin_m;
    searched_version_ = -1;
}

namespace {

struct Axis {
    Vec3 a, b;
};

Axis world_axis(const ToolPart& p, const Vec3& x, const Quat& q) { return {x + q * p.a_m, x + q * p.b_m}; }

}  // namespace

// Every (part, triangle) pair within `reach` (m) of the current pose, the nearest
// kMaxToolContacts kept; the motion budget is `reach`, less where a pair was left out
// (then limited_ is set: a wider search would not let the tool move farther).
void ToolProxy::gather(const std::vector<Vec3>& positions, const std::vector<std::array<int, 3>>& triangles,
                       const Bvh& bvh, double reach_m) {
    struct Pair {
        double gap;
        int part, triangle;
    };
    std::array<Pair, kCandidates> pairs;
    int num_pairs = 0;
    bool overflow = false;
    budget_m_ = reach_m;
    limited_ = false;
    // one BVH query for the whole tool (its parts' boxes grown by their reach), then each part
    // against each candidate's own box before the exact distance
    std::array<Vec3, kMaxToolParts> part_lo, part_hi;
    std::array<Axis, kMaxToolParts> axes;
    Vec3 lo = Vec3::Constant(INFINITY), hi = Vec3::Constant(-INFINITY);
    const int num_parts = static_cast<int>(tool_.parts.size());
    for (int k = 0; k < num_parts; ++k) {
        const ToolPart& part = tool_.parts[static_cast<std::size_t>(k)];
        const auto kk = static_cast<std::size_t>(k);
        axes[kk] = world_axis(part, position_, orientation_);
        const double reach = part.radius_m + settings_.skin_m + reach_m;
        part_lo[kk] = axes[kk].a.cwiseMin(axes[kk].b) - Vec3::Constant(reach);
        part_hi[kk] = axes[kk].a.cwiseMax(axes[kk].b) + Vec3::Constant(reach);
        lo = lo.cwiseMin(part_lo[kk]);
        hi = hi.cwiseMax(part_hi[kk]);
    }
    const std::size_t n = bvh.overlap_box(positions, lo, hi, std::span<int>(candidate_));
    if (n > candidate_.size()) overflow = true;
    for (std::size_t c = 0; c < std::min(n, candidate_.size()) && !overflow; ++c) {
        const auto& t = triangles[static_cast<std::size_t>(candidate_[c])];
        const Vec3 &v0 = positions[t[0]], &v1 = positions[t[1]], &v2 = positions[t[2]];
        const Vec3 tl = v0.cwiseMin(v1).cwiseMin(v2), th = v0.cwiseMax(v1).cwiseMax(v2);
        for (int k = 0; k < num_parts; ++k) {
            const auto kk = static_cast<std::size_t>(k);
            if ((tl.array() > part_hi[kk].array()).any() || (th.array() < part_lo[kk].array()).any()) continue;
            const ToolPart& part = tool_.parts[kk];
            const SegmentTriangleClosest cl = closest_segment_triangle(axes[kk].a, axes[kk].b, v0, v1, v2);
            const double gap = std::sqrt(cl.distance_sq) - part.radius_m - settings_.skin_m;
            if (!(gap <= reach_m)) continue;  // beyond reach (a NaN is kept out too)
            if (num_pairs == kCandidates) {
                overflow = true;
                break;
            }
            pairs[static_cast<std::size_t>(num_pairs++)] = {gap, k, candidate_[c]};
        }
    }
    if (num_pairs > kMaxToolContacts) {
        std::nth_element(pairs.begin(), pairs.begin() + kMaxToolContacts, pairs.begin() + num_pairs,
                         [](const Pair& x, const Pair& y) { return x.gap < y.gap; });
        double nearest_left_out = reach_m;
        for (int i = kMaxToolContacts; i < num_pairs; ++i) nearest_left_out = std::min(nearest_left_out, pairs[static_cast<std::size_t>(i)].gap);
        budget_m_ = std::max(0.0, std::min(budget_m_, nearest_left_out));
        num_pairs = kMaxToolContacts;
        limited_ = true;
    }
    if (overflow) {  // a triangle may have been missed: no motion is safe
        budget_m_ = 0.0;
        limited_ = true;
        ++held_ticks_;
    }
    // by part (then triangle): each part's contacts in one run, for mark_implied
    std::sort(pairs.begin(), pairs.begin() + num_pairs,
              [](const Pair& x, const Pair& y) { return x.part != y.part ? x.part < y.part : x.triangle < y.triangle; });
    num_pairs_ = num_pairs;
    for (int i = 0; i < kRowsPerPair * num_pairs; ++i) {
        ToolContact& c = contacts_[static_cast<std::size_t>(i)];
        c.part = pairs[static_cast<std::size_t>(i / kRowsPerPair)].part;
        c.triangle = pairs[static_cast<std::size_t>(i / kRowsPerPair)].triangle;
    }
    restart_rows();
}

// The pairs' rows as a search leaves them: nothing held, no push (a third row that pushed is
// kept in use), every field but the pair cleared for evaluate.
void ToolProxy::restart_rows() {
    for (int i = 0; i < num_contacts(); ++i) {
        ToolContact& c = contacts_[static_cast<std::size_t>(i)];
        const int part = c.part, triangle = c.triangle;
        c = ToolContact{};
        c.part = part;
        c.triangle = triangle;
        held_[static_cast<std::size_t>(i)] = false;
        lambda_[static_cast<std::size_t>(i)] = 0.0;
    }
}

// Each gathered pair's exact closest points at the current pose: normal, gap, row. A capsule
// gets more rows against the same triangle: at a line contact (its axis parallel to the face
// or an edge) the other end of the tie; else the axis end farther from the closest point and,
// where the closest point lies inside the axis (across an edge or a vertex), the nearer end
// too. One row at the closest point would let a step that tilts the tool put an end in (a
// tool nearly level on a face rocking between its ends; a tool across an edge turned until
// an end meets the face beyond it, which the distance, straight along the axis from a held
// point, does not see); every row is a true constraint.
void ToolProxy::evaluate(const std::vector<Vec3>& positions, const std::vector<std::array<int, 3>>& triangles) {
    penetration_m_ = settings_.reach_m + settings_.skin_m;
    for (int i = 0; i < num_contacts(); i += kRowsPerPair) {
        const ToolPart& part = tool_.parts[static_cast<std::size_t>(contacts_[static_cast<std::size_t>(i)].part)];
        const Axis ax = world_axis(part, position_, orientation_);
        const auto& t = triangles[static_cast<std::size_t>(contacts_[static_cast<std::size_t>(i)].triangle)];
        const Vec3 &v0 = positions[t[0]], &v1 = positions[t[1]], &v2 = positions[t[2]];
        const SegmentTriangleClosest cl = closest_segment_triangle(ax.a, ax.b, v0, v1, v2);
        const bool line = cl.s_hi > cl.s_lo;
        const bool point = part.a_m == part.b_m;  // a sphere: one row
        const bool inside = !point && !line && cl.s > 0.0 && cl.s < 1.0;  // the closest point within the axis
        evaluate_row(i, part, line ? closest_at(ax.a, ax.b, cl.s_lo, v0, v1, v2) : cl, v0, v1, v2);
        if (point) {
            unused_row(i + 1);
        } else {
            evaluate_row(i + 1, part, closest_at(ax.a, ax.b, line ? cl.s_hi : cl.s < 0.5 ? 1.0 : 0.0, v0, v1, v2), v0, v1, v2);
        }
        // the nearer end: also while the closest point's own row is held at an older point (the
        // end may have become the closest), while this row is held (it keeps its point), and
        // while it pushed in the last solve (its push stays in the wrench and the shares)
        const auto k = static_cast<std::size_t>(i);
        if (inside || (!point && (held_[k] || held_[k + 2] || lambda_[k + 2] > 0.0))) {
            evaluate_row(i + 2, part, closest_at(ax.a, ax.b, cl.s < 0.5 ? 0.0 : 1.0, v0, v1, v2), v0, v1, v2);
        } else {
            unused_row(i + 2);
        }
    }
    mark_implied();
}

// A row a pair does not use this step (a sphere's second and third; a capsule's third unless
// its closest point lies inside the axis or its first or third row is held): no constraint,
// no force, no share. Zeroed, so that a sum over every row reads no stale or unset values.
void ToolProxy::unused_row(int i) {
    const auto k = static_cast<std::size_t>(i);
    unused_[k] = true;
    rows_[k].setZero();
    behind_[k] = false;
}

void ToolProxy::evaluate_row(int i, const ToolPart& part, const SegmentTriangleClosest& cl, const Vec3& v0,
                             const Vec3& v1, const Vec3& v2) {
    const auto k = static_cast<std::size_t>(i);
    unused_[k] = false;
    ToolContact& c = contacts_[k];
    const Vec3 face = (v1 - v0).cross(v2 - v0).normalized();
    Vec3 axis_point = cl.on_segment;
    double signed_m;
    if (held_[k]) {
        // Once the tick's first fresh_steps steps are done, a row that pushed keeps, for the rest
        // of the tick, its tool point and its plane: the closest points slide as the tool turns,
        // and re-linearising them at every step can rock the tool between two poses (a face and
        // its neighbour's edge) without converging, each undoing the other. The point against
        // the plane is smooth in the pose: the steps converge (hold_pushing_rows).
        axis_point = position_ + orientation_ * held_point_[k];
        signed_m = c.normal.dot(axis_point) - held_offset_[k];
        const TriClosest on = closest_on_triangle(axis_point - signed_m * c.normal, v0, v1, v2);
        c.point_m = on.point;
        c.barycentric = on.barycentric;
    } else {
        const Vec3 diff = cl.on_segment - cl.on_triangle;
        const double d = std::sqrt(cl.distance_sq);
        signed_m = d;
        // on the face (or crossing it), the face's own normal and signed distance, so an axis
        // behind the face is pushed back out; at an edge or a vertex the direction from it
        // (outward at a convex crease, where the axis may lie behind one face's plane). An
        // edge or vertex straight above or below the axis point (its projection on the plane
        // falls on the triangle's boundary) is the face's row, behind it included: over a
        // flat region's inner edge both triangles report the edge.
        const bool face_like = cl.feature == TriFeature::Face || !(d > 1e-9 * part.radius_m) ||
                               std::abs(face.dot(diff)) >= (1.0 - 1e-12) * d;
        if (face_like) {
            c.normal = face;
            signed_m = face.dot(diff);
        } else {
            c.normal = diff / d;
        }
        c.feature = face_like ? TriFeature::Face : cl.feature;
        c.barycentric = cl.barycentric;
        c.point_m = cl.on_triangle;
    }
    c.axis_point_m = axis_point;
    c.gap_m = signed_m - part.radius_m - settings_.skin_m;
    const Vec3 arm = axis_point - position_;
    rows_[k] << c.normal, arm.cross(c.normal);
    // one-sided, as the 3-DOF sweep: an axis more than half a radius behind a face is on
    // the far side of a thin part (a bunny's ear), not inside it; pushing it out along that
    // face's normal would push it through the near side
    behind_[k] = !held_[k] && c.feature == TriFeature::Face && signed_m < -0.5 * part.radius_m;
    if (!behind_[k]) penetration_m_ = std::min(penetration_m_, signed_m - part.radius_m);
    face_[k] = {face, face.dot(v0)};
}

// Rows that pushed in step `step` keep their tool point and plane (evaluate_row) from the next
// step on, once the tick's first fresh_steps steps are done. Found afresh at the closest
// points, a row follows the surface round a convex facet edge, where the held plane (the face's,
// beyond its edge) would stop the tool short; a sphere's is a conservative bound (its point is
// its centre, and the distance to a triangle is convex in it). Held, the rows cannot rock the
// tool between two poses, as fresh closest points sliding on a capsule's axis can
// (docs/tools.md, "Sliding over facet edges").
void ToolProxy::hold_pushing_rows(int step) {
    if (step + 1 < settings_.fresh_steps) return;
    for (int i = 0; i < num_contacts(); ++i) {
        const auto k = static_cast<std::size_t>(i);
        if (held_[k] || !(lambda_[k] > 0.0)) continue;
        const ToolContact& c = contacts_[k];
        const ToolPart& part = tool_.parts[static_cast<std::size_t>(c.part)];
        held_[k] = true;
        held_point_[k] = orientation_.conjugate() * (c.axis_point_m - position_);
        held_offset_[k] = c.normal.dot(c.axis_point_m) - (c.gap_m + part.radius_m + settings_.skin_m);
    }
}

// An edge or vertex row is implied by a face row of the same part whose triangle lies in the
// same plane (a flat surface's tessellation) at a point no higher above that plane than its
// own: its point is then at least as far from the plane, and the distance to its triangle is
// never less than that. Such rows would otherwise hold the tool back where it slides across a
// flat region (their linearisation is conservative). A sphere's rows are all at its centre; a
// capsule's are at different points of its axis, and a face row at an end higher above the
// plane says nothing of the points below it (a capsule tilted across a sheet's open edge, its
// upper end over the sheet: with its edge rows implied by that end's face row of the same
// triangle, its axis sank onto the edge). A face row the part is behind (one-sided, not in
// the solve) still implies: behind a flat sheet its coplanar triangles' edges are no more a
// surface than its faces, and pushing on them would raise a ridge along each inner edge.
void ToolProxy::mark_implied() {
    for (int i = 0; i < num_contacts(); ++i) {
        const ToolContact& c = contacts_[static_cast<std::size_t>(i)];
        implied_[static_cast<std::size_t>(i)] = unused_[static_cast<std::size_t>(i)];
        // a held row (it pushed after the fresh steps) stays: its plane is its own, not the face's
        if (implied_[static_cast<std::size_t>(i)] || c.feature == TriFeature::Face || held_[static_cast<std::size_t>(i)]) continue;
        const FacePlane& fi = face_[static_cast<std::size_t>(i)];
        int first = i;  // the part's run (gather sorts the contacts by part)
        while (first > 0 && contacts_[static_cast<std::size_t>(first - 1)].part == c.part) --first;
        for (int j = first; j < num_contacts() && contacts_[static_cast<std::size_t>(j)].part == c.part; ++j) {
            const ToolContact& o = contacts_[static_cast<std::size_t>(j)];
            if (j == i || o.feature != TriFeature::Face || unused_[static_cast<std::size_t>(j)]) continue;
            const FacePlane& fj = face_[static_cast<std::size_t>(j)];
            if (fj.normal.dot(o.axis_point_m - c.axis_point_m) > 1e-12) continue;  // higher: bounds nothing below
            if (fi.normal.dot(fj.normal) > 1.0 - 1e-12 && std::abs(fi.offset_m - fj.offset_m) <= 1e-12) {
                implied_[static_cast<std::size_t>(i)] = true;
                break;
            }
        }
    }
}

// min 1/2 |Δ - target|²_W  s.t.  J_i Δ >= -g_i, exactly, by the dual active-set method of
// Goldfarb & Idnani (1983) in the scaled variable y = W^1/2 Δ, where the Hessian is the
// identity: from the unconstrained minimum, add the most violated row; step along its normal
// projected off the active rows' span, dropping an active row whose multiplier would turn
// negative, until it holds. The active normals stay linearly independent (at most 6). The
// multipliers are the contact forces λ_i (N): Δ = target + W⁻¹ Σ λ_i J_iᵀ.
ToolProxy::Vec6 ToolProxy::solve(const Vec6& target) {
    using Mat6 = Eigen::Matrix<double, 6, 6>;
    using Small = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>;
    using SmallVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1>;
    Vec6 w_inv_sqrt;
    w_inv_sqrt << Vec3::Constant(1.0 / std::sqrt(settings_.k_f_N_per_m)), Vec3::Constant(1.0 / std::sqrt(settings_.k_t_Nm_per_rad));
    const Vec6 w_sqrt = w_inv_sqrt.cwiseInverse();
    for (int i = 0; i < num_contacts(); ++i) lambda_[static_cast<std::size_t>(i)] = 0.0;
    Vec6 y = target.cwiseProduct(w_sqrt);
    Mat6 normals;                      // the active rows ŕ = W^-1/2 J_i, as columns
    std::array<int, 6> active{};
    int num_active = 0;
    std::array<double, 6> mu{};        // their multipliers
    auto violation = [&](int i) {      // J_i Δ + g_i (m): < 0 violated
        return rows_[static_cast<std::size_t>(i)].cwiseProduct(w_inv_sqrt).dot(y) + contacts_[static_cast<std::size_t>(i)].gap_m;
    };
    solver_failed_ = false;
    int p = -1;
    const int max_steps = settings_.solver_steps;
    for (int step = 0; step < max_steps; ++step) {
        if (p < 0) {  // the most violated row not yet active
            double worst = -1e-13;
            for (int i = 0; i < num_contacts(); ++i) {
                if (implied_[static_cast<std::size_t>(i)] || behind_[static_cast<std::size_t>(i)]) continue;
                const double v = violation(i);
                if (v < worst && std::find(active.begin(), active.begin() + num_active, i) == active.begin() + num_active) {
                    worst = v;
                    p = i;
                }
            }
            if (p < 0) break;  // every row holds: the minimiser
        }
        const Vec6 np = rows_[static_cast<std::size_t>(p)].cwiseProduct(w_inv_sqrt);
        // r = N⁺ n_p (the active multipliers' rate), z = n_p - N r (the primal direction)
        SmallVec r(num_active);
        Vec6 z = np;
        if (num_active > 0) {
            const auto n_act = normals.leftCols(num_active);
            const Small gram = n_act.transpose() * n_act;
            r = gram.llt().solve(n_act.transpose() * np);
            z = np - n_act * r;
        }
        // six independent rows span every direction: a seventh is dependent whatever round-off says
        // (|z| below 1e-7 |n_p|: dependent to round-off, where a step along z would be unbounded)
        const bool independent = num_active < 6 && z.squaredNorm() > 1e-14 * np.squaredNorm();
        double t_partial = INFINITY;
        int blocking = -1;
        for (int j = 0; j < num_active; ++j)
            if (r[j] > 0.0 && mu[static_cast<std::size_t>(j)] / r[j] < t_partial) {
                t_partial = mu[static_cast<std::size_t>(j)] / r[j];
                blocking = j;
            }
        const double t_full = independent ? -violation(p) / z.dot(np) : INFINITY;
        if (!independent && blocking < 0) {  // no pose satisfies every row: hold still
            solver_failed_ = true;
            return Vec6::Zero();
        }
        const double t = std::min(t_full, t_partial);
        if (independent) y += t * z;
        for (int j = 0; j < num_active; ++j) mu[static_cast<std::size_t>(j)] -= t * r[j];
        lambda_[static_cast<std::size_t>(p)] += t;
        if (t_full <= t_partial) {  // p holds: it joins the active rows
            active[static_cast<std::size_t>(num_active)] = p;
            mu[static_cast<std::size_t>(num_active)] = lambda_[static_cast<std::size_t>(p)];
            normals.col(num_active) = np;
            ++num_active;
            p = -1;
        } else {  // an active row's multiplier reached zero first: drop it, then go on with p
            lambda_[static_cast<std::size_t>(active[static_cast<std::size_t>(blocking)])] = 0.0;
            for (int j = blocking; j + 1 < num_active; ++j) {
                active[static_cast<std::size_t>(j)] = active[static_cast<std::size_t>(j + 1)];
                mu[static_cast<std::size_t>(j)] = mu[static_cast<std::size_t>(j + 1)];
                normals.col(j) = normals.col(j + 1);
            }
            --num_active;
        }
        for (int j = 0; j < num_active; ++j) lambda_[static_cast<std::size_t>(active[static_cast<std::size_t>(j)])] = mu[static_cast<std::size_t>(j)];
    }
    if (p >= 0) {  // the step bound ran out with a row still violated: hold still
        solver_failed_ = true;
        return Vec6::Zero();
    }
    return y.cwiseProduct(w_inv_sqrt);
}

void ToolProxy::update(const std::vector<Vec3>& positions, const std::vector<std::array<int, 3>>& triangles,
                       const Bvh& bvh, const Vec3& device_m, const Quat& device_orientation, long surface_version) {
    const Quat goal_q = device_orientation.normalized();
    in_contact_ = false;
    iterations_ = 0;
    // First the pairs within first_reach_m, which a tool sliding or resting on the surface
    // seldom leaves in a tick (most ticks gather a fifth of the pairs the full reach would):
    // rows beyond the reach have gaps larger than any motion its budget allows
    // (|J Δ| <= |Δx| + |Δθ| extent), so they cannot bind, and a step that fits the budget is
    // the full search's (one the turn limit scaled down to fit is safe, but left-out rows
    // could have bent it). A step the reach holds back searches farther from there (below; a
    // fresh tick held back at its first step, by more than first_reach_m, is the full search).
    // On a surface that has not changed since the last search, that search's pairs are still
    // every pair within what is left of its budget (one it left out was farther than its
    // budget, which the tool's motion since has used up in part, at most point for point), so
    // the tick starts from them while enough of it is left; on a new surface it searches.
    double covered_m = settings_.first_reach_m;  // the tick's motion the pairs gathered so far cover
    const bool keep = surface_version >= 0 && surface_version == searched_version_ && !limited_ &&
                      budget_m_ >= 0.5 * settings_.first_reach_m;
    if (keep) {
        covered_m = budget_m_;
        restart_rows();
        ++kept_searches_;
    } else {
        gather(positions, triangles, bvh, covered_m);
    }
    searched_version_ = surface_version;
    double moved_m = 0.0;
    int widenings = 0;
    for (int it = 0; it < settings_.max_iterations; ++it) {
        evaluate(positions, triangles);
        Vec6 target;
        target << device_m - position_, quat_log_short(goal_q * orientation_.conjugate());
        Vec6 delta = solve(target);
        const bool failed = solver_failed_;
        if (failed) {
            // no pose clears every contact (a tool jammed where the surface closed in on it):
            // solve again with the penetrations held rather than undone, g_i -> max(g_i, 0),
            // which staying put satisfies, so the tool can slide out but goes no deeper
            ++solver_failures_;
            for (int i = 0; i < num_contacts(); ++i) {
                ToolContact& c = contacts_[static_cast<std::size_t>(i)];
                c.gap_m = std::max(c.gap_m, 0.0);
            }
            delta = solve(target);
        }
        // The rows are linear in the turn: a point at arm a moves by (exp(Δθ) - I) a, not Δθ × a,
        // off by up to |Δθ|² |a| / 2. A step turning by at most sqrt(skin / extent) keeps that
        // within half a skin, so a tool held back by a contact while the grip turns far ahead
        // does not dig in by the error of each step (the step stays feasible: it is scaled
        // towards the present pose, which is).
        const double turn = delta.tail<3>().norm();
        if (extent_m_ > 0.0 && turn * turn * extent_m_ > settings_.skin_m) delta *= std::sqrt(settings_.skin_m / extent_m_) / turn;
        double motion_m = delta.head<3>().norm() + delta.tail<3>().norm() * extent_m_;
        if (!std::isfinite(motion_m)) break;
        if (motion_m > budget_m_ && !limited_ && covered_m < settings_.reach_m) {
            // the reach holds the step back: search farther from here (not counted as an
            // iteration). A step no longer than first_reach_m (the tool following a surface a
            // physics step moved) first to twice first_reach_m; a longer one (a tool the
            // surface swept over, pushed out over several long steps) or one held back again
            // the rest of reach_m, whose rows the long steps need from the start
            const double rest_m = settings_.reach_m - moved_m;
            const double short_m = 2.0 * settings_.first_reach_m;
            const double reach_m = widenings == 0 && motion_m <= settings_.first_reach_m ? std::min(rest_m, short_m) : rest_m;
            gather(positions, triangles, bvh, reach_m);
            covered_m = reach_m < rest_m ? moved_m + reach_m : settings_.reach_m;
            if (widenings++ == 0) ++widened_ticks_;
            --it;
            continue;
        }
        if (motion_m > budget_m_) {
            delta *= budget_m_ / motion_m;
            motion_m = budget_m_;
        }
        // at the pose the rows were found at, from their true gaps: not after a failed solve,
        // whose gaps were clamped (the plane would move by the penetration)
        if (!failed) hold_pushing_rows(it);
        position_ += delta.head<3>();
        orientation_ = (quat_exp(delta.tail<3>()) * orientation_).normalized();
        budget_m_ -= motion_m;
        moved_m += motion_m;
        ++iterations_;
        // each re-linearised step is about a hundredth of the last on a curved surface: after
        // one under 1e-4 skin what is left (~1e-6 skin) is the next tick's (docs/tools.md)
        if (motion_m < 1e-4 * settings_.skin_m || budget_m_ <= 0.0) break;
    }
    evaluate(positions, triangles);  // the final pose's contacts, for the wrench's shares and the record
    for (int i = 0; i < num_contacts(); ++i) {
        ToolContact& c = contacts_[static_cast<std::size_t>(i)];
        // (a row its pair does not use carries nothing; one that pushed in the last solve is
        // kept in use by evaluate, so no push is dropped from the wrench with its row)
        c.force_N = unused_[static_cast<std::size_t>(i)] ? 0.0 : lambda_[static_cast<std::size_t>(i)];
        in_contact_ = in_contact_ || c.force_N > 0.0;
    }
    spread_shares();
    // the primary contact is the largest share, where the object is pushed hardest: with
    // redundant contacts the largest multiplier is the active set's pick (a capsule flat on the
    // box's top: an end one tick, the middle another, as the rows' order falls)
    double best = 0.0;
    for (int i = 0; i < num_contacts(); ++i)
        if (contacts_[static_cast<std::size_t>(i)].share > best) {
            best = contacts_[static_cast<std::size_t>(i)].share;
            primary_ = i;
        }
    release_if_stranded(positions, triangles, bvh, device_m, goal_q);  // after the tick's motion
}

// The active-set multipliers are one sparse choice among many when contacts are redundant (a
// capsule flat on a face: three rows carry it, picked by order). The object should be pushed
// where the tool rests on it, so each touching row (gap within a skin) gets the minimum-norm
// multipliers with the same wrench, w = Σ λ_i J_i: μ = J_Tᵀ (J_T J_Tᵀ)⁺ w, with J_T J_Tᵀ a
// 6x6 sum. Where one of them is negative (the wrench would pull there), the active set's own
// multipliers are kept instead: both give the wrench exactly.
bool ToolProxy::touching(int i) const {
    const auto k = static_cast<std::size_t>(i);
    if (unused_[k]) return false;
    return !behind_[k] && (contacts_[k].gap_m <= settings_.skin_m || contacts_[k].force_N > 0.0);
}

ToolContact ToolProxy::merged(int i) const {
    const int first = kRowsPerPair * i;
    ToolContact c = contacts_[static_cast<std::size_t>(first)];
    double force = 0.0, share = 0.0;
    Vec3 normal = Vec3::Zero(), point = Vec3::Zero(), axis_point = Vec3::Zero(), barycentric = Vec3::Zero();
    for (int r = first; r < first + kRowsPerPair; ++r) {
        const ToolContact& row = contacts_[static_cast<std::size_t>(r)];
        if (unused_[static_cast<std::size_t>(r)]) continue;
        force += row.force_N;
        share += row.share;
        c.gap_m = std::min(c.gap_m, row.gap_m);
        normal += row.share * row.normal;
        point += row.share * row.point_m;
        axis_point += row.share * row.axis_point_m;
        barycentric += row.share * row.barycentric;
    }
    const double primary = contacts_[static_cast<std::size_t>(first)].share;
    if (share > 0.0 && primary < share) {  // the share-weighted point and normal of several rows
        if (normal.norm() > 0.0) c.normal = normal.normalized();
        c.point_m = point / share;
        c.axis_point_m = axis_point / share;
        c.barycentric = barycentric / share;
    }
    c.force_N = force;
    c.share = share;
    return c;
}

void ToolProxy::spread_shares() {
    Vec6 wrench = Vec6::Zero();
    double total = 0.0;
    Eigen::Matrix<double, 6, 6> m = Eigen::Matrix<double, 6, 6>::Zero();
    for (int i = 0; i < num_contacts(); ++i) {
        const auto k = static_cast<std::size_t>(i);
        contacts_[k].share = 0.0;
        wrench += contacts_[k].force_N * rows_[k];
        total += contacts_[k].force_N;
        if (touching(i)) m.noalias() += rows_[k] * rows_[k].transpose();
    }
    if (!(total > 0.0)) return;
    // every touching row pushes: they are the solve's active rows, linearly independent, so
    // the active set's multipliers are the only ones giving the wrench (most ticks)
    bool all_push = true;
    for (int i = 0; i < num_contacts() && all_push; ++i) all_push = !touching(i) || contacts_[static_cast<std::size_t>(i)].force_N > 0.0;
    if (all_push) {
        for (int i = 0; i < num_contacts(); ++i) contacts_[static_cast<std::size_t>(i)].share = contacts_[static_cast<std::size_t>(i)].force_N;
        return;
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(m);
    Vec6 y = Vec6::Zero();  // (J_T J_Tᵀ)⁺ w
    const double top = eig.eigenvalues().maxCoeff();
    for (int j = 0; j < 6; ++j)
        if (eig.eigenvalues()[j] > 1e-12 * top) y += (eig.eigenvectors().col(j).dot(wrench) / eig.eigenvalues()[j]) * eig.eigenvectors().col(j);
    double kept = 0.0, most = 0.0, least = 0.0;
    for (int i = 0; i < num_contacts(); ++i) {
        const auto k = static_cast<std::size_t>(i);
        if (!touching(i)) continue;
        contacts_[k].share = rows_[k].dot(y);
        most = std::max(most, contacts_[k].share);
        least = std::min(least, contacts_[k].share);
        kept += contacts_[k].share;
    }
    // a negative one would pull the surface: then the active set's own multipliers, which are
    // >= 0 and give the same wrench exactly (the torque stays r × F of the shares)
    if (least < -1e-9 * most || !(kept > 0.0) || !std::isfinite(kept)) {
        for (int i = 0; i < num_contacts(); ++i) contacts_[static_cast<std::size_t>(i)].share = contacts_[static_cast<std::size_t>(i)].force_N;
        return;
    }
}

}  // namespace oph::haptics
