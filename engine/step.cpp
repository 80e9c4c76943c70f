#include "engine/step.hpp"

#include <algorithm>
#include <cmath>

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
// A_i, and only adds into its members' goal sums), so they are taken four at a time: the
// four A matrices are accumulated one group after another, their rotations extracted
// together in SIMD lanes (extract_rotation_iterative_x4, the long divide/square-root chain
// of one group overlapping the others'), and the goals then added group by group in group
// order, so every sum is formed in the same order as one group at a time would form it.

constexpr int kLanes = 4;

/// A rotation matrix held in registers: rows 0-1 of column j as one SSE2 pair xy[j], row 2
/// as the scalar z[j]. Products with it sum in the order of the Eigen Mat3 * Vec3 they
/// replace (rows 0-1 column by column, left to right; row 2 as Eigen's scalar reduction
/// x + (y + z)), so the results are bit-identical to that Eigen code, without building a
/// Mat3 on the stack (its 8-byte stores read back as 16-byte loads stall on forwarding).
struct RotationRegs {
    simd::D2 xy[3];
    double z[3];

    /// R v
    void apply(const double* v, simd::D2& out_xy, double& out_z) const {
        using simd::splat2;
        out_xy = (xy[0] * splat2(v[0]) + xy[1] * splat2(v[1])) + xy[2] * splat2(v[2]);
        out_z = z[0] * v[0] + (z[1] * v[1] + z[2] * v[2]);
    }
};

/// R(q) of a unit quaternion, term by term as Eigen's toRotationMatrix forms it.
RotationRegs rotation_regs(const Quat& q) {
    const double tx = 2.0 * q.x(), ty = 2.0 * q.y(), tz = 2.0 * q.z();
    const double twx = tx * q.w(), twy = ty * q.w(), twz = tz * q.w();
    const double txx = tx * q.x(), txy = ty * q.x(), txz = tz * q.x();
    const double tyy = ty * q.y(), tyz = tz * q.y(), tzz = tz * q.z();
    RotationRegs R;
    R.xy[0] = simd::D2{1.0 - (tyy + tzz), txy + twz};
    R.xy[1] = simd::D2{txy - twz, 1.0 - (txx + tzz)};
    R.xy[2] = simd::D2{txz + twy, tyz - twx};
    R.z[0] = txz - twy;
    R.z[1] = tyz + twx;
    R.z[2] = 1.0 - (txx + tyy);
    return R;
}

/// One batch of up to kLanes groups, lane l = group g0 + l.
struct GroupBatch {
    double A[9][kLanes];   ///< shape-matching matrix, column-major entry j (kg m²)
    double q[4][kLanes];   ///< R_G as (x, y, z, w): warm start in, extracted rotation out
    double R[9][kLanes];   ///< R(q) of the extracted rotation, column-major
    double c[3][kLanes];   ///< centre of mass c of the predicted positions (m)
    int iterations[kLanes];
    bool converged[kLanes];
};

/// c = Σ w_i p_i / M and A = Σ (A_i + w_i (p_i - c)(x̄_i - c̄)ᵀ) of group g into lane l
/// (method.md section 1, with w_i = m_i / n_i so momentum is conserved across groups).
///
/// Rows 0-1 of every vector and of every column of A go through one SSE2 pair, row 2 as a
/// scalar; each entry is still summed member by member in order, exactly as the Eigen
/// expressions this replaced did. The accumulators stay in registers (a Mat3 accumulator
/// round-trips through the stack and stalls on store forwarding).
void accumulate_group(const Model& m, const State& s, const Workspace& w, int g, int l,
                      GroupBatch& b) {
    using simd::D2;
    using simd::load2;
    using simd::splat2;
    const int begin = m.group_offsets[g];
    const int end = m.group_offsets[g + 1];
    const int* member = m.group_members.data();
    const double* weight = m.member_weight_kg.data();
    const Vec3* p = w.predicted.position_m.data();
    // c = Σ w_i p_i / M (m)
    D2 cxy = splat2(0.0);
    double cz = 0.0;
    for (int k = begin; k < end; ++k) {
        const double* pi = p[member[k]].data();
        cxy += splat2(weight[k]) * load2(pi);
        cz += weight[k] * pi[2];
    }
    const double M_kg = m.group_mass_kg[g];
    cxy /= splat2(M_kg);
    cz /= M_kg;
    // A, column j = (a_j01, a_j2): Σ A_i[:, j] + d r_j with d = w_i (p_i - c), r = x̄_i - c̄
    D2 a001 = splat2(0.0), a101 = splat2(0.0), a201 = splat2(0.0);
    double a02 = 0.0, a12 = 0.0, a22 = 0.0;
    for (int k = begin; k < end; ++k) {
        const int i = member[k];
        const double* Ai = w.moment[i].data();  // column-major
        const double* pi = p[i].data();
        const double* r = m.member_rest_offset_m[k].data();
        const D2 dxy = splat2(weight[k]) * (load2(pi) - cxy);
        const double dz = weight[k] * (pi[2] - cz);
        a001 += load2(Ai + 0) + dxy * splat2(r[0]);
        a02 += Ai[2] + dz * r[0];
        a101 += load2(Ai + 3) + dxy * splat2(r[1]);
        a12 += Ai[5] + dz * r[1];
        a201 += load2(Ai + 6) + dxy * splat2(r[2]);
        a22 += Ai[8] + dz * r[2];
    }
    b.A[0][l] = a001[0];
    b.A[1][l] = a001[1];
    b.A[2][l] = a02;
    b.A[3][l] = a101[0];
    b.A[4][l] = a101[1];
    b.A[5][l] = a12;
    b.A[6][l] = a201[0];
    b.A[7][l] = a201[1];
    b.A[8][l] = a22;
    b.c[0][l] = cxy[0];
    b.c[1][l] = cxy[1];
    b.c[2][l] = cz;
    const Quat& qg = s.group_rotation[g];
    b.q[0][l] = qg.x();
    b.q[1][l] = qg.y();
    b.q[2][l] = qg.z();
    b.q[3][l] = qg.w();
}

/// Lane l's results back into group g: R_G, and the goals g_i = R (x̄_i - c̄) + c added
/// to the members' sums.
void apply_group(const Model& m, State& s, Workspace& w, int g, int l, const GroupBatch& b) {
    using simd::D2;
    using simd::load2;
    using simd::splat2;
    Quat& qg = s.group_rotation[g];
    qg = Quat(b.q[3][l], b.q[0][l], b.q[1][l], b.q[2][l]);
    RotationRegs R;
    for (int j = 0; j < 3; ++j) {
        R.xy[j] = D2{b.R[3 * j][l], b.R[3 * j + 1][l]};
        R.z[j] = b.R[3 * j + 2][l];
    }
    const D2 cxy = D2{b.c[0][l], b.c[1][l]};
    const double cz = b.c[2][l];
    const int begin = m.group_offsets[g];
    const int end = m.group_offsets[g + 1];
    for (int k = begin; k < end; ++k) {
        const double* r = m.member_rest_offset_m[k].data();
        double* sum = w.goal_sum_m[m.group_members[k]].data();
        D2 gxy;
        double gz;
        R.apply(r, gxy, gz);
        simd::store2(sum, load2(sum) + (gxy + cxy));
        sum[2] += gz + cz;
    }
}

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
    // A_i = (w_i/5) R_i diag(a², b², c²) R̄_iᵀ = R_i * moment_rest_i, column by column
    for (int i = 0; i < n; ++i) {
        const RotationRegs R = rotation_regs(w.predicted.orientation[i]);
        const double* rest = m.moment_rest[i].data();  // column-major
        double* Ai = w.moment[i].data();
        for (int j = 0; j < 3; ++j) {
            simd::D2 xy;
            R.apply(rest + 3 * j, xy, Ai[3 * j + 2]);
            simd::store2(Ai + 3 * j, xy);
        }
        w.goal_sum_m[i].setZero();
    }
    const int groups = m.num_groups();
    // Large models: members are scattered over arrays larger than the caches, so the next
    // batch's particle data is requested one batch ahead (a hint only; results unchanged).
    // Small models stay in L1/L2 and skip it.
    const bool prefetch = static_cast<std::size_t>(n) * (sizeof(Mat3) + 2 * sizeof(Vec3)) > (256u << 10);
    GroupBatch b;
    for (int g0 = 0; g0 < groups; g0 += kLanes) {
        const int lanes = std::min(kLanes, groups - g0);
        if (prefetch && g0 + kLanes < groups) {
            const int end = m.group_offsets[std::min(groups, g0 + 2 * kLanes)];
            for (int k = m.group_offsets[g0 + kLanes]; k < end; ++k) {
                const int i = m.group_members[k];
                const char* Ai = reinterpret_cast<const char*>(w.moment[i].data());
                __builtin_prefetch(Ai);
                __builtin_prefetch(Ai + sizeof(Mat3) - 1);
                __builtin_prefetch(w.predicted.position_m[i].data());
                __builtin_prefetch(w.goal_sum_m[i].data(), 1);
            }
        }
        for (int l = 0; l < lanes; ++l) accumulate_group(m, s, w, g0 + l, l, b);
        for (int l = lanes; l < kLanes; ++l) {  // unused lanes: a zero A is skipped
            for (int j = 0; j < 9; ++j) b.A[j][l] = 0.0;
            for (int j = 0; j < 4; ++j) b.q[j][l] = j == 3 ? 1.0 : 0.0;
        }
        extract_rotation_iterative_x4(b.A, b.q, m.solver.rotation_iterations, b.R, b.iterations,
                                      b.converged);
        for (int l = 0; l < lanes; ++l) {
            stats.rotation_iterations += b.iterations[l];
            apply_group(m, s, w, g0 + l, l, b);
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
