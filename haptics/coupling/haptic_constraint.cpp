#include "haptics/coupling/haptic_constraint.hpp"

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

// Moves particle p's contact point by `dist` along n, split between translation and
// rotation by their inverse masses (P16, P17), scaled by k.
void push_particle(const Model& m, Predicted& pred, int p, const Vec3& r, const Vec3& n, double dist,
                   double k) {
    const double inv_m = 1.0 / m.mass_kg[p];
    const Vec3 rxn = r.cross(n);
    const Vec3 Iinv_rxn = inverse_inertia_times(m, pred, p, rxn);
    const double m_eff = 1.0 / (inv_m + rxn.dot(Iinv_rxn));    // 1/m_eff = 1/m + (r×n)ᵀI⁻¹(r×n)
    const Vec3 t = (dist * m_eff * inv_m) * n;                  // P16
    const Vec3 a = (dist * m_eff) * Iinv_rxn;                   // P17
    pred.position_m[p] += k * t;                                // P18
    Quat& q = pred.orientation[p];
    q = (quat_exp(k * a) * q).normalized();                     // P19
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

void ConstraintCoupling::prepare(const Model& model, const CouplingDesc& desc, const ContactMessage& m,
                                 StepInput& in) {
    CouplingConstraint& c = constraint_;
    c.active = false;
    if (!m.contact) return;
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
