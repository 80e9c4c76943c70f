#include "engine/step.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "engine/group_kernel.hpp"
#include "engine/rotation.hpp"

namespace oph {

double linearised_stiffness(double k, int iterations) {
    if (k >= 1.0) return 1.0;
    if (k <= 0.0 || iterations <= 0) return 0.0;
    return 1.0 - std::pow(1.0 - k, 1.0 / iterations);
}

namespace {

// The particle arrays as the kernels read them: plain doubles.
static_assert(sizeof(Vec3) == 3 * sizeof(double) && sizeof(Mat3) == 9 * sizeof(double) && sizeof(Quat) == 4 * sizeof(double));

struct MotionContext {
    State* s;
    Predicted* p;
    double h;
};

/// Particle i predicted by the scalar code: p = x + h v, q* = exp(h ω) ⊗ q normalised (the
/// kernels' lanes perform these operations; they hand a particle here where quat_exp needs
/// libm's sin and cos).
void predict_particle(void* user, int i) {
    const MotionContext& c = *static_cast<const MotionContext*>(user);
    c.p->position_m[i] = c.s->position_m[i] + c.h * c.s->velocity_mps[i];
    c.p->orientation[i] = (quat_exp(c.h * c.s->angular_velocity[i]) * c.s->orientation[i]).normalized();
}

/// Particle i integrated by the scalar code: v = (p - x)/h, x = p; r = q* q⁻¹ taken on the
/// short arc, ω = axis(r) angle(r) / h, q = q*.
void integrate_particle(void* user, int i) {
    const MotionContext& c = *static_cast<const MotionContext*>(user);
    const double inv_h = 1.0 / c.h;
    c.s->velocity_mps[i] = (c.p->position_m[i] - c.s->position_m[i]) * inv_h;
    c.s->position_m[i] = c.p->position_m[i];
    const Quat r = c.p->orientation[i] * c.s->orientation[i].conjugate();
    c.s->angular_velocity[i] = quat_log_short(r) * inv_h;
    c.s->orientation[i] = c.p->orientation[i];
}

ParticleMotionArgs motion_args(State& s, Predicted& p, double h, MotionContext& context) {
    ParticleMotionArgs a;
    a.n = static_cast<int>(s.position_m.size());
    a.h = h;
    a.inv_h = 1.0 / h;
    a.x = s.position_m.data()->data();
    a.v = s.velocity_mps.data()->data();
    a.q = s.orientation.data()->coeffs().data();
    a.omega = s.angular_velocity.data()->data();
    a.p = p.position_m.data()->data();
    a.pq = p.orientation.data()->coeffs().data();
    a.scalar_predict = &predict_particle;
    a.user = &context;
    return a;
}

// ---- 1. prediction ---------------------------------------------------------------------
void predict(const Model& m, State& s, Predicted& p, double h, const StepInput& in, const GroupKernel& kernel,
             StepStats& stats) {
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
    // p = x + h v, q* = exp(h ω) ⊗ q, on the path's lanes where it has them
    MotionContext context{&s, &p, h};
    if (kernel.predict == nullptr) {
        for (int i = 0; i < n; ++i) predict_particle(&context, i);
        return;
    }
    kernel.predict(motion_args(s, p, h, context));
}

// ---- 2a. generalized shape matching, Jacobi over overlapping groups ----------------------
//
// Groups are independent within one projection (Jacobi: every group reads the same p_i and
// A_i, and only adds into its members' goal sums). The group solve (c, A, R_G and the
// goals, engine/group_kernel.hpp) runs on the Workspace's SIMD path, L groups at a time;
// every path adds the goals in group order and gives bit-identical sums, then moves each
// p_i toward their mean. The centres are then turned toward their groups' rotations on the
// same path's lanes.

/// What the centres' turn hands back to scalar code: a batch whose groups share a centre.
struct TurnContext {
    const Model* m;
    const State* s;
    Predicted* p;
    double k_lin;
};

/// Group g's centre particle turned toward its goal orientation R_G R̄_c by k' (method.md
/// section 1): q_c <- quat_toward(q_c, goal, k'), one group.
void turn_centre(void* user, int g) {
    const TurnContext& c = *static_cast<const TurnContext*>(user);
    const int i = c.m->group_center[g];
    const Quat goal = c.s->group_rotation[g] * c.m->rest_orientation[i];
    Quat& q = c.p->orientation[i];
    q = c.k_lin >= 1.0 ? goal : quat_toward(q, goal, c.k_lin);
}

/// Every group's centre turned, in group order: the path's lanes where k' < 1 (bit-identical
/// to turn_centre one group after another), else one at a time.
void turn_centres(const Model& m, const State& s, Predicted& p, double k_lin, const GroupKernel& kernel) {
    TurnContext context{&m, &s, &p, k_lin};
    const int groups = m.num_groups();
    if (k_lin >= 1.0 || kernel.turn == nullptr) {
        for (int g = 0; g < groups; ++g) turn_centre(&context, g);
        return;
    }
    CentreTurnArgs a;
    a.groups = groups;
    a.centre = m.group_center.data();
    a.group_q = s.group_rotation.data()->coeffs().data();
    a.rest_orientation = m.rest_orientation.data()->coeffs().data();
    a.orientation = p.orientation.data()->coeffs().data();
    a.k_lin = k_lin;
    a.scalar_turn = &turn_centre;
    a.user = &context;
    kernel.turn(a);
}

void project_shape_matching(const Model& m, State& s, Workspace& w, double k_lin,
                            StepStats& stats) {
    const int n = m.num_particles();
    const GroupKernel& kernel = group_kernel(w.path);
    // A_i = (w_i/5) R_i diag(a², b², c²) R̄_iᵀ = R_i * moment_rest_i, once per particle (the
    // group solve gathers it for each member)
    kernel.moments(n, w.predicted.orientation.data()->coeffs().data(), m.moment_rest.data()->data(),
                   w.moment.data()->data());
    GroupSolveArgs args;
    args.p = w.predicted.position_m.data()->data();
    args.moment = w.moment.data()->data();
    args.inv_group_count = m.inv_group_count.data();
    args.k_lin = k_lin;
    args.group_q = s.group_rotation.data()->coeffs().data();
    args.scratch = w.group_scratch.data();
    args.rotation_iterations = m.solver.rotation_iterations;
    args.tolerance_rad = kRotationTolerance_rad;
    stats.rotation_iterations += static_cast<int>(kernel.solve(w.groups.view(), args));
    turn_centres(m, s, w.predicted, k_lin, kernel);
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
// v = (p - x)/h, x = p; r = q* q⁻¹ taken on the short arc, ω = axis(r) angle(r) / h, q = q*
// (engine/math.hpp's quat_log_short), on the path's lanes where it has them
void integrate(State& s, Predicted& p, double h, const GroupKernel& kernel) {
    MotionContext context{&s, &p, h};
    if (kernel.integrate == nullptr) {
        for (int i = 0; i < static_cast<int>(s.position_m.size()); ++i) integrate_particle(&context, i);
        return;
    }
    kernel.integrate(motion_args(s, p, h, context));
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
    const GroupKernel& kernel = group_kernel(w.path);
    for (int sub = 0; sub < substeps; ++sub) {
        Predicted& p = w.predicted;
        predict(m, s, p, h, in, kernel, stats);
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
        integrate(s, p, h, kernel);
        s.time_s += h;
    }
    ++s.steps;
    return stats;
}

}  // namespace oph
