#include "engine/step.hpp"

#include <cmath>

#include "engine/rotation.hpp"

namespace oph {

double linearised_stiffness(double k, int iterations) {
    if (k >= 1.0) return 1.0;
    if (k <= 0.0 || iterations <= 0) return 0.0;
    return 1.0 - std::pow(1.0 - k, 1.0 / iterations);
}

namespace {

// ---- 1. prediction ---------------------------------------------------------------------
void predict(const Model& m, State& s, double h, const StepInput& in) {
    const int n = m.num_particles();
    for (const UniformAcceleration& a : m.effects.accelerations) {
        const Vec3 dv = h * a.acceleration_mps2;
        for (int i = 0; i < n; ++i) s.velocity_mps[i] += dv;
    }
    if (!in.external_force_N.empty()) {
        for (int i = 0; i < n; ++i)
            s.velocity_mps[i] += (h / m.mass_kg[i]) * in.external_force_N[i];  // v += h f / m
    }
    for (const VelocityDamping& d : m.effects.dampings) {
        const double f = std::exp(-d.rate_per_s * h);
        for (int i = 0; i < n; ++i) {
            s.velocity_mps[i] *= f;
            s.angular_velocity[i] *= f;
        }
    }
    for (int i = 0; i < n; ++i) {
        s.predicted_m[i] = s.position_m[i] + h * s.velocity_mps[i];  // p = x + h v
        // q* = exp(h ω) ⊗ q
        s.predicted_orientation[i] =
            (quat_exp(h * s.angular_velocity[i]) * s.orientation[i]).normalized();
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
void project_shape_matching(const Model& m, State& s, Workspace& w, double k_lin,
                            StepStats& stats) {
    const int n = m.num_particles();
    // A_i = (w_i/5) R_i diag(a², b², c²) R̄_iᵀ = R_i * moment_rest_i
    for (int i = 0; i < n; ++i) {
        w.moment[i].noalias() = s.predicted_orientation[i].toRotationMatrix() * m.moment_rest[i];
        w.goal_sum_m[i].setZero();
    }
    const int groups = m.num_groups();
    for (int g = 0; g < groups; ++g) {
        const int begin = m.group_offsets[g];
        const int end = m.group_offsets[g + 1];
        // c = Σ w_i p_i / M  (w_i = m_i / n_i, so momentum is conserved across groups)
        Vec3 c = Vec3::Zero();
        for (int k = begin; k < end; ++k) c += m.member_weight_kg[k] * s.predicted_m[m.group_members[k]];
        c /= m.group_mass_kg[g];
        // A = Σ (A_i + w_i (p_i - c)(x̄_i - c̄)ᵀ), accumulated in nine scalars: a Mat3
        // accumulator round-trips through the stack and stalls on store forwarding
        double a[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};  // column-major, as Eigen
        for (int k = begin; k < end; ++k) {
            const int i = m.group_members[k];
            const double* Ai = w.moment[i].data();
            const Vec3 d = m.member_weight_kg[k] * (s.predicted_m[i] - c);
            const Vec3& r = m.member_rest_offset_m[k];
            for (int col = 0; col < 3; ++col)
                for (int row = 0; row < 3; ++row) a[3 * col + row] += Ai[3 * col + row] + d[row] * r[col];
        }
        const Mat3 A = Eigen::Map<const Mat3>(a);
        Quat& qg = s.group_rotation[g];
        stats.rotation_iterations +=
            extract_rotation_iterative(A, qg, m.solver.rotation_iterations).iterations;
        const Mat3 R = qg.toRotationMatrix();
        // goals g_i = R (x̄_i - c̄) + c
        for (int k = begin; k < end; ++k)
            w.goal_sum_m[m.group_members[k]] += R * m.member_rest_offset_m[k] + c;
        // the centre particle's goal orientation R_G R̄_c
        const int ci = m.group_center[g];
        const Quat goal = qg * m.rest_orientation[ci];
        Quat& qc = s.predicted_orientation[ci];
        qc = k_lin >= 1.0 ? goal : toward(qc, goal, k_lin);
    }
    for (int i = 0; i < n; ++i)  // p_i += k' (ḡ_i - p_i)
        s.predicted_m[i] += k_lin * (m.inv_group_count[i] * w.goal_sum_m[i] - s.predicted_m[i]);
}

// ---- 2b. planes: the ellipsoid's support distance along n ---------------------------------
void project_planes(const Model& m, State& s) {
    const int n = m.num_particles();
    for (const PlaneCollider& pl : m.effects.planes) {
        for (int i = 0; i < n; ++i) {
            // support of the ellipsoid along -n: sqrt(nᵀ R D² Rᵀ n)
            const Vec3 nb = s.predicted_orientation[i].conjugate() * pl.normal;
            const double support = nb.cwiseProduct(m.radii_m[i]).norm();
            const double gap = pl.normal.dot(s.predicted_m[i]) - pl.offset_m - support;
            if (gap >= 0.0) continue;
            s.predicted_m[i] -= gap * pl.normal;
            if (pl.friction > 0.0) {
                // positional Coulomb friction: cancel tangential travel up to mu * depth
                Vec3 travel = s.predicted_m[i] - s.position_m[i];
                travel -= travel.dot(pl.normal) * pl.normal;
                const double t = travel.norm();
                const double limit = pl.friction * (-gap);
                s.predicted_m[i] -= (t <= limit ? 1.0 : limit / t) * travel;
            }
        }
    }
}

void project_anchors(const Model& m, State& s) {
    for (const Anchor& a : m.effects.anchors) s.predicted_m[a.particle] = a.position_m;
}

// ---- 3. integration ------------------------------------------------------------------------
void integrate(const Model& m, State& s, double h) {
    const int n = m.num_particles();
    const double inv_h = 1.0 / h;
    for (int i = 0; i < n; ++i) {
        s.velocity_mps[i] = (s.predicted_m[i] - s.position_m[i]) * inv_h;  // v = (p - x)/h
        s.position_m[i] = s.predicted_m[i];
        // r = q* q⁻¹ taken on the short arc; ω = axis(r) angle(r) / h
        const Quat r = s.predicted_orientation[i] * s.orientation[i].conjugate();
        s.angular_velocity[i] = quat_log_short(r) * inv_h;
        s.orientation[i] = s.predicted_orientation[i];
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
        predict(m, s, h, in);
        for (int it = 0; it < iterations; ++it) {
            project_shape_matching(m, s, w, k_lin, stats);
            if (!m.effects.planes.empty()) project_planes(m, s);
            if (!m.effects.anchors.empty()) project_anchors(m, s);
            if (in.hook.project) in.hook.project(in.hook.user, m, s, it, iterations);
            ++stats.projections;
        }
        integrate(m, s, h);
        s.time_s += h;
    }
    ++s.steps;
    return stats;
}

}  // namespace oph
