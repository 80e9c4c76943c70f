#include "engine/step.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "engine/group_kernel.hpp"
#include "engine/rotation.hpp"
#include "engine/simd.hpp"

namespace oph {

double linearised_stiffness(double k, int iterations) {
    if (k >= 1.0) return 1.0;
    if (k <= 0.0 || iterations <= 0) return 0.0;
    return 1.0 - std::pow(1.0 - k, 1.0 / iterations);
}

namespace {

// ---- 1. prediction ---------------------------------------------------------------------
void predict(const Model& m, State& s, Predicted& p, double h, const StepInput& in, StepStats& stats) {
    const int n = m.num_particles();
    for (const UniformAcceleration& a : m.effects.accelerations) {
        const Vec3 dv = h * a.acceleration_mps2;  // v += h g
        for (int i = 0; i < n; ++i) s.velocity_mps[i] += dv;
        stats.gravity_visits += n;
    }
    if (!in.external_force_N.empty()) {
        for (int i = 0; i < n; ++i)
            s.velocity_mps[i] += (h / m.mass_kg[i]) * in.external_force_N[i];  // v += h f / m
        stats.force_visits += n;
    }
    for (const VelocityDamping& d : m.effects.dampings) {
        const double f = std::exp(-d.rate_per_s * h);  // v <- v exp(-rate h)
        for (int i = 0; i < n; ++i) {
            s.velocity_mps[i] *= f;
            s.angular_velocity[i] *= f;
        }
        stats.damping_visits += n;
    }
    for (int i = 0; i < n; ++i) {
        p.position_m[i] = s.position_m[i] + h * s.velocity_mps[i];  // p = x + h v
        // q* = exp(h ω) ⊗ q
        p.orientation[i] = (quat_exp(h * s.angular_velocity[i]) * s.orientation[i]).normalized();
    }
}

// Slerp from a toward b by t in [0, 1], on the short arc. Below 1.6 degrees apart the
// normalised lerp equals it to 1e-8 of the angle and costs no acos or sin.
Quat toward(const Quat& a, Quat b, double t) {
    double d = a.dot(b);
    if (d < 0.0) {
        b.coeffs() = -b.coeffs();
        d = -d;
    }
    if (d > 0.9999) {
        Quat r;
        r.coeffs() = (1.0 - t) * a.coeffs() + t * b.coeffs();
        return r.normalized();
    }
    return a.slerp(t, b).normalized();
}

// ---- 2a. generalized shape matching, Jacobi over overlapping groups ----------------------
//
// Groups are independent within one projection (Jacobi: every group reads the same p_i and
// A_i, and only adds into its members' goal sums). The group solve (c, A, R_G and the
// goals, engine/group_kernel.hpp) runs on the Workspace's SIMD path, L groups at a time;
// every path adds the goals in group order and gives bit-identical sums. The centres are
// then turned toward their groups' rotations, four at a time.

constexpr int kLanes = 4;

// The group solve reads the particle arrays as plain doubles.
static_assert(sizeof(Vec3) == 3 * sizeof(double) && sizeof(Mat3) == 9 * sizeof(double) && sizeof(Quat) == 4 * sizeof(double));

/// The group rotations R_G of a batch of four, as (x, y, z, w) lanes.
struct GroupBatch {
    double q[4][kLanes];
};

/// The centre particles of groups g0 .. g0+lanes-1 turned toward their goal orientations
/// R_G R̄_c by k' (method.md section 1), the four lanes at once: q_c <- toward(q_c, goal, k').
/// Each lane is bit-identical to the scalar `toward` of one group after another: the
/// quaternion product, the dot product and the normalisation sum in Eigen's SSE2 order, and a
/// lane whose turn is too large for the normalised lerp takes the scalar slerp.
void turn_centres(const Model& m, Predicted& p, double k_lin, int g0, int lanes, const GroupBatch& b) {
    using simd::F4;
    using simd::M4;
    int ci[kLanes];
    for (int l = 0; l < kLanes; ++l) ci[l] = m.group_center[g0 + std::min(l, lanes - 1)];
    // a lane reading the orientation another lane writes must go after it: one at a time
    bool shared = false;
    for (int l = 1; l < lanes; ++l)
        for (int e = 0; e < l; ++e) shared = shared || ci[l] == ci[e];
    if (shared || k_lin >= 1.0) {
        for (int l = 0; l < lanes; ++l) {
            const Quat qg(b.q[3][l], b.q[0][l], b.q[1][l], b.q[2][l]);
            const Quat goal = qg * m.rest_orientation[ci[l]];
            Quat& qc = p.orientation[ci[l]];
            qc = k_lin >= 1.0 ? goal : toward(qc, goal, k_lin);
        }
        return;
    }
    // gather R̄_c and q_c as (x, y, z, w) lanes
    double rest[4][kLanes], cur[4][kLanes];
    for (int l = 0; l < kLanes; ++l) {
        const double* r = m.rest_orientation[ci[l]].coeffs().data();
        const double* c = p.orientation[ci[l]].coeffs().data();
        for (int j = 0; j < 4; ++j) {
            rest[j][l] = r[j];
            cur[j][l] = c[j];
        }
    }
    // goal = R_G ⊗ R̄_c, as Eigen's SSE2 quaternion product orders it
    const F4 ax = F4::load(b.q[0]), ay = F4::load(b.q[1]), az = F4::load(b.q[2]), aw = F4::load(b.q[3]);
    const F4 bx = F4::load(rest[0]), by = F4::load(rest[1]), bz = F4::load(rest[2]), bw = F4::load(rest[3]);
    F4 gx = (aw * bx + ay * bz) - (az * by - ax * bw);
    F4 gy = (aw * by + ay * bw) + (az * bx - ax * bz);
    F4 gz = (aw * bz - ay * bx) + (az * bw + ax * by);
    F4 gw = (aw * bw - ay * by) - (az * bz + ax * bx);
    const F4 qx = F4::load(cur[0]), qy = F4::load(cur[1]), qz = F4::load(cur[2]), qw = F4::load(cur[3]);
    // toward(): the short arc (flip the goal where q_c · goal < 0), then the normalised lerp
    F4 d = (qx * gx + qz * gz) + (qy * gy + qw * gw);
    const M4 flip = d < F4(0.0);
    gx = simd::select(flip, -gx, gx);
    gy = simd::select(flip, -gy, gy);
    gz = simd::select(flip, -gz, gz);
    gw = simd::select(flip, -gw, gw);
    d = simd::select(flip, -d, d);
    const M4 near = d > F4(0.9999);
    const F4 t(k_lin), u(1.0 - k_lin);
    const F4 rx = u * qx + t * gx, ry = u * qy + t * gy, rz = u * qz + t * gz, rw = u * qw + t * gw;
    const F4 n2 = (rx * rx + rz * rz) + (ry * ry + rw * rw);
    const F4 n = simd::sqrt_lanes(n2);
    const M4 scaled = n2 > F4(0.0);
    double out[4][kLanes];
    simd::select(scaled, rx / n, rx).store(out[0]);
    simd::select(scaled, ry / n, ry).store(out[1]);
    simd::select(scaled, rz / n, rz).store(out[2]);
    simd::select(scaled, rw / n, rw).store(out[3]);
    for (int l = 0; l < lanes; ++l) {
        Quat& qc = p.orientation[ci[l]];
        if (simd::lane(near, l)) {
            qc = Quat(out[3][l], out[0][l], out[1][l], out[2][l]);
        } else {  // more than 1.6 degrees apart: the slerp
            const Quat qg(b.q[3][l], b.q[0][l], b.q[1][l], b.q[2][l]);
            qc = toward(qc, qg * m.rest_orientation[ci[l]], k_lin);
        }
    }
}

void project_shape_matching(const Model& m, State& s, Workspace& w, double k_lin,
                            StepStats& stats) {
    const int n = m.num_particles();
    const GroupKernel& kernel = group_kernel(w.path);
    // A_i = (w_i/5) R_i diag(a², b², c²) R̄_iᵀ = R_i * moment_rest_i, once per particle, for
    // the paths that gather it (the wide paths form it in each member's lane instead)
    if (!kernel.in_lane_moments)
        kernel.moments(n, w.predicted.orientation.data()->coeffs().data(), m.moment_rest.data()->data(),
                       w.moment.data()->data());
    GroupSolveArgs args;
    args.p = w.predicted.position_m.data()->data();
    args.orientation = w.predicted.orientation.data()->coeffs().data();
    args.moment = w.moment.data()->data();
    args.goal_sum = w.goal_sum_m.data()->data();
    args.group_q = s.group_rotation.data()->coeffs().data();
    args.scratch = w.group_scratch.data();
    args.rotation_iterations = m.solver.rotation_iterations;
    args.tolerance_rad = kRotationTolerance_rad;
    stats.rotation_iterations += static_cast<int>(kernel.solve(w.groups.view(), args));
    const int groups = m.num_groups();
    GroupBatch b;
    for (int g0 = 0; g0 < groups; g0 += kLanes) {
        const int lanes = std::min(kLanes, groups - g0);
        for (int l = 0; l < kLanes; ++l) {
            const double* q = s.group_rotation[static_cast<std::size_t>(g0 + std::min(l, lanes - 1))].coeffs().data();
            for (int c = 0; c < 4; ++c) b.q[c][l] = q[c];
        }
        turn_centres(m, w.predicted, k_lin, g0, lanes, b);
    }
    std::vector<Vec3>& p = w.predicted.position_m;
    for (int i = 0; i < n; ++i)  // p_i += k' (ḡ_i - p_i)
        p[i] += k_lin * (m.inv_group_count[i] * w.goal_sum_m[i] - p[i]);
}

// Support distance of particle i's ellipsoid along the unit direction n: sqrt(nᵀ R D² Rᵀ n).
double support(const Model& m, const Predicted& p, int i, const Vec3& n) {
    return (p.orientation[i].conjugate() * n).cwiseProduct(m.radii_m[i]).norm();
}

// Pushes particle i out along n by `depth` (> 0), with positional Coulomb friction that
// cancels its tangential travel of this step up to mu * depth.
void resolve_contact(const State& s, Predicted& p, int i, const Vec3& n, double depth, double mu) {
    p.position_m[i] += depth * n;
    if (mu <= 0.0) return;
    Vec3 travel = p.position_m[i] - s.position_m[i];
    travel -= travel.dot(n) * n;
    const double t = travel.norm();
    const double limit = mu * depth;
    p.position_m[i] -= (t <= limit ? 1.0 : limit / t) * travel;
}

// ---- 2b. planes: the ellipsoid stays on the outer side of n·x = offset --------------------
void project_planes(const Model& m, const State& s, Predicted& p, StepStats& stats) {
    const int n = m.num_particles();
    for (const PlaneCollider& pl : m.effects.planes) {
        for (int i = 0; i < n; ++i) {
            const double gap = pl.normal.dot(p.position_m[i]) - pl.offset_m - support(m, p, i, pl.normal);
            if (gap < 0.0) resolve_contact(s, p, i, pl.normal, -gap, pl.friction);
        }
        stats.plane_visits += n;
    }
}

// ---- 2c. spheres: the ellipsoid stays outside |x - c| = R ----------------------------------
void project_spheres(const Model& m, const State& s, Predicted& p, StepStats& stats) {
    const int n = m.num_particles();
    for (const SphereCollider& sp : m.effects.spheres) {
        for (int i = 0; i < n; ++i) {
            const Vec3 d = p.position_m[i] - sp.center_m;
            const double dist = d.norm();
            // a centre exactly at the sphere's centre is pushed up (any direction is right)
            const Vec3 dir = dist > 1e-12 * sp.radius_m ? Vec3(d / dist) : Vec3::UnitY();
            const double gap = dist - sp.radius_m - support(m, p, i, dir);
            if (gap < 0.0) resolve_contact(s, p, i, dir, -gap, sp.friction);
        }
        stats.sphere_visits += n;
    }
}

void project_anchors(const Model& m, Predicted& p, StepStats& stats) {
    for (const Anchor& a : m.effects.anchors) p.position_m[a.particle] = a.position_m;
    stats.anchor_visits += static_cast<long>(m.effects.anchors.size());
}

// ---- 3. integration ------------------------------------------------------------------------
void integrate(const Model& m, State& s, const Predicted& p, double h) {
    const int n = m.num_particles();
    const double inv_h = 1.0 / h;
    for (int i = 0; i < n; ++i) {
        s.velocity_mps[i] = (p.position_m[i] - s.position_m[i]) * inv_h;  // v = (p - x)/h
        s.position_m[i] = p.position_m[i];
        // r = q* q⁻¹ taken on the short arc; ω = axis(r) angle(r) / h
        const Quat r = p.orientation[i] * s.orientation[i].conjugate();
        s.angular_velocity[i] = quat_log_short(r) * inv_h;
        s.orientation[i] = p.orientation[i];
    }
}

}  // namespace

StepStats step(const Model& m, State& s, Workspace& w, const StepInput& in) {
    // a Workspace sized for another model would index its groups out of bounds
    if (!w.groups.fits(m) || w.moment.size() != static_cast<std::size_t>(m.num_particles()) ||
        w.group_scratch.size() != w.groups.scratch_size() || s.group_rotation.size() != static_cast<std::size_t>(m.num_groups()))
        throw std::logic_error("step: the Workspace or State was sized for another model (Workspace::resize_for)");
    StepStats stats;
    const int substeps = m.solver.substeps;
    const int iterations = m.solver.iterations;
    const double h = m.solver.dt_s / substeps;
    const double k_lin = linearised_stiffness(m.solver.stiffness, iterations);
    for (int sub = 0; sub < substeps; ++sub) {
        Predicted& p = w.predicted;
        predict(m, s, p, h, in, stats);
        for (int it = 0; it < iterations; ++it) {
            // one loop per present effect kind, in a fixed order; an absent kind is skipped
            project_shape_matching(m, s, w, k_lin, stats);
            if (!m.effects.planes.empty()) project_planes(m, s, p, stats);
            if (!m.effects.spheres.empty()) project_spheres(m, s, p, stats);
            if (!m.effects.anchors.empty()) project_anchors(m, p, stats);
            if (in.hook.project) {
                in.hook.project(in.hook.user, m, s, p, it, iterations);
                ++stats.hook_calls;
            }
            ++stats.projections;
        }
        integrate(m, s, p, h);
        s.time_s += h;
    }
    ++s.steps;
    return stats;
}

}  // namespace oph
