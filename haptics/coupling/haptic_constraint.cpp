#include "haptics/coupling/haptic_constraint.hpp"

#include <algorithm>
#include <cmath>

namespace oph::haptics {
namespace {

// World inverse inertia of particle p applied to v: R I0⁻¹ Rᵀ v (predicted orientation).
Vec3 inverse_inertia_times(const Model& m, const Predicted& pred, int p, const Vec3& v) {
    const Quat& q = pred.orientation[p];
    const Vec3 vb = q.conjugate() * v;
    return q * vb.cwiseQuotient(m.body_inertia_kgm2[p]);
}

struct Push {
    Vec3 l = Vec3::Zero();  // proxy centre carried by the predicted particles
    Vec3 n = Vec3::Zero();  // unit push direction (u - l)/d
    double d = 0.0;
};

bool current_push(const Predicted& pred, CouplingConstraint& c, Push& out) {
    out.l = bound_point(c.binding, pred) + c.proxy_offset_m;
    const Vec3 diff = c.device_m - out.l;                       // u - l
    out.d = diff.norm();                                        // P3
    c.last_depth_m = out.d;
    // pushing only into the surface: the device beyond the proxy along the contact normal
    if (!(out.d > 0.0) || diff.dot(c.proxy_offset_m) >= 0.0) return false;
    out.n = diff / out.d;                                       // P2
    return true;
}

// The translation and rotation (a rotation vector, rad) that move particle p's contact point
// by `dist` along n, split between them by their inverse masses (P16, P17).
struct ParticlePush {
    Vec3 t, a;
};
ParticlePush particle_push(const Model& m, const Predicted& pred, int p, const Vec3& r, const Vec3& n, double dist) {
    const double inv_m = 1.0 / m.mass_kg[p];
    const Vec3 rxn = r.cross(n);
    const Vec3 Iinv_rxn = inverse_inertia_times(m, pred, p, rxn);
    const double m_eff = 1.0 / (inv_m + rxn.dot(Iinv_rxn));    // 1/m_eff = 1/m + (r×n)ᵀI⁻¹(r×n)
    return {(dist * m_eff * inv_m) * n,                         // P16
            (dist * m_eff) * Iinv_rxn};                         // P17
}

// Moves particle p by k of a push (P18, P19).
void apply_push(Predicted& pred, int p, const Vec3& t, const Vec3& a, double k) {
    pred.position_m[p] += k * t;                                // P18
    Quat& q = pred.orientation[p];
    q = (quat_exp(k * a) * q).normalized();                     // P19
}

// Moves particle p's contact point by `dist` along n (P16-P19), scaled by k.
void push_particle(const Model& m, Predicted& pred, int p, const Vec3& r, const Vec3& n, double dist,
                   double k) {
    const ParticlePush push = particle_push(m, pred, p, r, n, dist);
    apply_push(pred, p, push.t, push.a, k);
}

double effective_inverse_mass(const Model& m, const Predicted& pred, int p, const Vec3& r, const Vec3& n) {
    const Vec3 rxn = r.cross(n);
    return 1.0 / m.mass_kg[p] + rxn.dot(inverse_inertia_times(m, pred, p, rxn));
}

Vec3 lever_arm(const ContactBinding& b, const Predicted& pred, int k) {
    return pred.orientation[b.particle[k]] * b.offset_body_m[k];  // contact - centre
}

}  // namespace

void project_haptic_constraint(const Model& m, Predicted& pred, CouplingConstraint& c, int iterations) {
    if (!c.active) return;
    Push push;
    if (!current_push(pred, c, push)) return;
    const double k = linearised_stiffness(c.k_c, iterations);   // k_c' = 1 - (1 - k_c)^(1/n_s)
    for (int j = 0; j < c.binding.count; ++j) {
        const Vec3 r = lever_arm(c.binding, pred, j);
        push_particle(m, pred, c.binding.particle[j], r, push.n, c.binding.weight[j] * push.d, k);
    }
}

void project_xpbd_coupling(const Model& m, Predicted& pred, CouplingConstraint& c) {
    if (!c.active) return;
    Push push;
    if (!current_push(pred, c, push)) return;
    const double alpha_tilde = 1.0 / (c.k_f_N_per_m * c.dt_s * c.dt_s);  // α̃ = α / Δt²
    double w_sum = 0.0;
    for (int j = 0; j < c.binding.count; ++j) {
        const double w = c.binding.weight[j];
        w_sum += w * w * effective_inverse_mass(m, pred, c.binding.particle[j], lever_arm(c.binding, pred, j),
                                                push.n);
    }
    const double C = -push.d;                                    // C = n·(l - u)
    const double dlambda = (-C - alpha_tilde * c.lambda) / (w_sum + alpha_tilde);
    c.lambda += dlambda;
    for (int j = 0; j < c.binding.count; ++j) {
        const int p = c.binding.particle[j];
        const Vec3 r = lever_arm(c.binding, pred, j);
        const double w = c.binding.weight[j];
        // contact point of p moves by w Δλ / m_eff,p: push_particle moves it by `dist`
        const double dist = w * dlambda * effective_inverse_mass(m, pred, p, r, push.n);
        push_particle(m, pred, p, r, push.n, dist, 1.0);
    }
}

namespace {

// ---- a tool's contacts, Jacobi ------------------------------------------------------------------
//
// Every contact's push is found from the positions at the start of the iteration, as if it were
// alone; a particle then moves by the mean of the pushes it was given, each weighted by how much
// of the contact the particle carries (w_ip / Σ_k w_kp, over the contacts that pushed), so the
// result does not depend on the contacts' order (a symmetric press stays symmetric) and a contact
// that barely touches a particle barely counts. One contact alone is the 3-DOF constraint's push
// (to round-off: w Δp / w).

// Adds contact i's push on its j-th particle p, weighted by w_ip, to p's sums.
void add_to_slot(ToolPushes& P, int i, const ContactBinding& b, int j, const ParticlePush& push) {
    const std::size_t s = P.slot[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
    const double w = b.weight[j];
    P.translation[s] += w * push.t;
    P.rotation[s] += w * push.a;
    P.weight_sum[s] += w;
}

// Adds the push that moves a contact's bound point by `dist` along n, its particles' shares split
// by P16-P17, to the particles' sums.
void add_contact_push(const Model& m, const Predicted& pred, ToolPushes& P, int contact, const ContactBinding& b,
                      const Vec3& n, double dist) {
    for (int j = 0; j < b.count; ++j) {
        const ParticlePush push = particle_push(m, pred, b.particle[j], lever_arm(b, pred, j), n, b.weight[j] * dist);
        add_to_slot(P, contact, b, j, push);
    }
}

// Σ_p w_p² / m_eff,p along n: how far the bound point moves per unit of XPBD multiplier, the
// contact's push taken alone (the mean over a particle's contacts moves it as far when they agree).
double bound_inverse_mass(const Model& m, const Predicted& pred, const ContactBinding& b, const Vec3& n) {
    double w_sum = 0.0;
    for (int j = 0; j < b.count; ++j)
        w_sum += b.weight[j] * b.weight[j] * effective_inverse_mass(m, pred, b.particle[j], lever_arm(b, pred, j), n);
    return w_sum;
}

// One XPBD step of |e| -> 0 with compliance alpha (m/N) on a contact, added to the sums; returns
// the distance its bound point will move along e.
double add_xpbd_push(const Model& m, const Predicted& pred, ToolPushes& P, int contact, const ContactBinding& b,
                     const Vec3& e, double alpha, double dt, double& lambda) {
    const double d = e.norm();
    if (!(d > 0.0)) return 0.0;
    const Vec3 n = e / d;
    const double alpha_tilde = alpha / (dt * dt);
    const double w = bound_inverse_mass(m, pred, b, n);
    const double dlambda = (d - alpha_tilde * lambda) / (w + alpha_tilde);
    lambda += dlambda;
    for (int j = 0; j < b.count; ++j) {
        const Vec3 r = lever_arm(b, pred, j);
        const int p = b.particle[j];
        const ParticlePush push =
            particle_push(m, pred, p, r, n, b.weight[j] * dlambda * effective_inverse_mass(m, pred, p, r, n));
        add_to_slot(P, contact, b, j, push);
    }
    return dlambda * w;
}

void clear_pushes(ToolPushes& P) {
    for (int s = 0; s < P.count; ++s) {
        P.translation[static_cast<std::size_t>(s)].setZero();
        P.rotation[static_cast<std::size_t>(s)].setZero();
        P.weight_sum[static_cast<std::size_t>(s)] = 0.0;
    }
}

// Each pushed particle moves by the weighted mean of the pushes it was given this iteration
// (P18, P19): Σ_i w_ip Δp_i / Σ_i w_ip over the contacts that pushed (one that did not push
// into the surface this iteration does not dilute the others).
void apply_pushes(Predicted& pred, const ToolPushes& P) {
    for (int s = 0; s < P.count; ++s) {
        const std::size_t i = static_cast<std::size_t>(s);
        if (!(P.weight_sum[i] > 0.0)) continue;
        const double mean = 1.0 / P.weight_sum[i];
        apply_push(pred, P.particle[i], mean * P.translation[i], mean * P.rotation[i], 1.0);
    }
}

// The distinct particles the contacts push, and each contact's j-th particle's slot.
void index_pushes(ToolConstraint& c) {
    ToolPushes& P = c.pushes;
    std::array<std::pair<int, int>, kMaxToolPushes> pairs;  // (particle, contact * kMaxBoundParticles + j)
    int n = 0;
    for (int i = 0; i < c.count; ++i) {
        const ContactBinding& b = c.contacts[static_cast<std::size_t>(i)].binding;
        for (int j = 0; j < b.count; ++j) pairs[static_cast<std::size_t>(n++)] = {b.particle[j], i * kMaxBoundParticles + j};
    }
    std::sort(pairs.begin(), pairs.begin() + n);
    P.count = 0;
    for (int a = 0; a < n;) {
        int e = a;
        while (e < n && pairs[static_cast<std::size_t>(e)].first == pairs[static_cast<std::size_t>(a)].first) ++e;
        const std::size_t s = static_cast<std::size_t>(P.count++);
        P.particle[s] = pairs[static_cast<std::size_t>(a)].first;
        for (int k = a; k < e; ++k) {
            const int key = pairs[static_cast<std::size_t>(k)].second;
            P.slot[static_cast<std::size_t>(key / kMaxBoundParticles)][static_cast<std::size_t>(key % kMaxBoundParticles)] =
                static_cast<std::uint16_t>(s);
        }
        a = e;
    }
}

}  // namespace

void project_tool_haptic_constraint(const Model& m, Predicted& pred, ToolConstraint& c, int iterations) {
    const double kc = linearised_stiffness(c.k_c, iterations), kr = linearised_stiffness(c.k_r, iterations);
    clear_pushes(c.pushes);
    for (int i = 0; i < c.count; ++i) {
        ToolConstraintContact& k = c.contacts[static_cast<std::size_t>(i)];
        const Vec3 l = bound_point(k.binding, pred) + k.offset_m;           // T1
        const Vec3 rot = kr * (k.turn_m - k.turned_m);                       // T3
        const Vec3 tr = kc * (k.translated_m - (l - k.turned_m));            // T4
        const Vec3 push = tr + rot;                                          // T5
        const double d = push.norm();
        if (!(d > 0.0) || push.dot(k.offset_m) >= 0.0) continue;            // into the surface only
        k.turned_m += k.carried * rot;  // what the bound point will move of it: Σ w_p² (P16-P17)
        add_contact_push(m, pred, c.pushes, i, k.binding, push / d, d);      // T6 (P16-P17)
    }
    apply_pushes(pred, c.pushes);                                            // (P18-P19)
}

void project_tool_xpbd(const Model& m, Predicted& pred, ToolConstraint& c) {
    clear_pushes(c.pushes);
    for (int i = 0; i < c.count; ++i) {
        ToolConstraintContact& k = c.contacts[static_cast<std::size_t>(i)];
        const Vec3 l = bound_point(k.binding, pred) + k.offset_m;
        const Vec3 e_t = k.translated_m - (l - k.turned_m);
        if (e_t.dot(k.offset_m) < 0.0)
            add_xpbd_push(m, pred, c.pushes, i, k.binding, e_t, 1.0 / (k.share * c.k_f_N_per_m), c.dt_s, k.lambda_t);
        const Vec3 e_r = k.turn_m - k.turned_m;
        if (k.arm_m > 0.0 && e_r.squaredNorm() > 0.0 && (e_t + e_r).dot(k.offset_m) < 0.0) {
            const double moved = add_xpbd_push(m, pred, c.pushes, i, k.binding, e_r,
                                               k.arm_m * k.arm_m / (k.share * c.k_t_Nm_per_rad), c.dt_s, k.lambda_r);
            k.turned_m += moved * e_r.normalized();
        }
    }
    apply_pushes(pred, c.pushes);
}

ProjectionHook coupling_hook(CouplingConstraint& c) {
    ProjectionHook h;
    h.user = &c;
    h.project = [](void* user, const Model& m, const State&, Predicted& pred, int iteration, int iterations) {
        auto& cc = *static_cast<CouplingConstraint*>(user);
        if (iteration == 0) cc.lambda = 0.0;  // XPBD: λ starts at zero each (sub)step
        if (cc.kind == CouplingConstraint::Kind::HapticConstraint)
            project_haptic_constraint(m, pred, cc, iterations);
        else
            project_xpbd_coupling(m, pred, cc);
    };
    return h;
}

namespace {

ProjectionHook tool_hook(ToolConstraint& c) {
    ProjectionHook h;
    h.user = &c;
    h.project = [](void* user, const Model& m, const State&, Predicted& pred, int iteration, int iterations) {
        auto& tc = *static_cast<ToolConstraint*>(user);
        if (iteration == 0)  // XPBD: the multipliers start at zero each (sub)step
            for (int i = 0; i < tc.count; ++i) tc.contacts[static_cast<std::size_t>(i)].lambda_t = tc.contacts[static_cast<std::size_t>(i)].lambda_r = 0.0;
        if (tc.kind == CouplingConstraint::Kind::HapticConstraint)
            project_tool_haptic_constraint(m, pred, tc, iterations);
        else
            project_tool_xpbd(m, pred, tc);
    };
    return h;
}

}  // namespace

void ConstraintCoupling::prepare_tool(const Model& model, const CouplingDesc& desc, const ContactMessage& m,
                                      StepInput& in) {
    ToolConstraint& c = tool_;
    c.kind = constraint_.kind;
    c.k_c = desc.k_c;
    c.k_r = desc.k_r;
    c.k_f_N_per_m = desc.k_f_N_per_m;
    c.k_t_Nm_per_rad = desc.k_t_Nm_per_rad;
    c.dt_s = model.solver.dt_s / model.solver.substeps;
    const Vec3 t = m.device_m - m.proxy_m;                                   // the device's translation
    const Quat turn = m.device_orientation * m.proxy_orientation.conjugate();  // R_u R_lᵀ
    c.count = std::min(m.tool_contacts, kMaxMessageToolContacts);
    for (int i = 0; i < c.count; ++i) {
        const ToolContactShare& s = m.tool[static_cast<std::size_t>(i)];
        ToolConstraintContact& k = c.contacts[static_cast<std::size_t>(i)];
        k.binding = bind_contact(model, s.triangle, s.barycentric);
        k.offset_m = s.axis_point_m - s.point_m;
        const Vec3 arm = s.axis_point_m - m.proxy_m;
        k.translated_m = s.axis_point_m + t;
        k.turn_m = turn * arm - arm;
        k.turned_m.setZero();
        k.arm_m = arm.norm();
        k.carried = 0.0;
        for (int j = 0; j < k.binding.count; ++j) k.carried += k.binding.weight[j] * k.binding.weight[j];
        k.share = 1.0 / c.count;  // XPBD: k_f and k_t split evenly, springs in parallel
        k.lambda_t = k.lambda_r = 0.0;
    }
    index_pushes(c);
    in.hook = tool_hook(c);
}

void ConstraintCoupling::prepare(const Model& model, const CouplingDesc& desc, const ContactMessage& m,
                                 StepInput& in) {
    CouplingConstraint& c = constraint_;
    c.active = false;
    tool_.count = 0;
    if (!m.contact) return;
    if (m.tool_contacts > 0) {
        prepare_tool(model, desc, m, in);
        return;
    }
    c.active = true;
    c.binding = bind_contact(model, m.triangle, m.barycentric);
    c.proxy_offset_m = m.proxy_m - m.point_m;  // r_p ν
    c.device_m = m.device_m;
    c.k_c = desc.k_c;
    c.k_f_N_per_m = desc.k_f_N_per_m;
    c.dt_s = model.solver.dt_s / model.solver.substeps;  // XPBD: the substep (s)
    c.lambda = 0.0;
    in.hook = coupling_hook(c);
}

std::unique_ptr<Coupling> make_haptic_constraint_coupling(const Model&) {
    return std::make_unique<ConstraintCoupling>(CouplingConstraint::Kind::HapticConstraint);
}

}  // namespace oph::haptics
