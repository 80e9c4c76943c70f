// The paper's haptic constraint (method.md section 4b, equations P1-P19) and its XPBD form
// (section 4c): the virtual coupling solved as a PBD constraint inside the projection loop.
#pragma once

#include "engine/step.hpp"
#include "haptics/coupling/coupling.hpp"
#include "haptics/proxy/contact_binding.hpp"

namespace oph::haptics {

/// What the constraint needs during one physics step: set before the step, read after.
struct CouplingConstraint {
    enum class Kind { HapticConstraint, Xpbd };
    Kind kind = Kind::HapticConstraint;
    bool active = false;          ///< the proxy is in contact and the device is beyond it
    ContactBinding binding;       ///< the contact point in the particles' frames
    Vec3 proxy_offset_m = Vec3::Zero();  ///< proxy centre minus contact point (r_p ν)
    Vec3 device_m = Vec3::Zero(); ///< u, the device end-point (m)
    double k_c = 0.225;           ///< haptic constraint stiffness in [0, 1], linearised
    double k_f_N_per_m = 300.0;   ///< XPBD: compliance 1 / k_f
    double dt_s = 0.01;           ///< XPBD: the substep length
    double lambda = 0.0;          ///< XPBD: accumulated multiplier of this substep (N s²)
    double last_depth_m = 0.0;    ///< d = |u - l| at the last iteration (diagnostics)
};

/// One haptic-constraint projection (P2-P19) on the predicted configuration: with
/// l = the bound contact point + proxy offset, d = |u - l|, n = (u - l)/d, each bound
/// particle p gets, with r its lever arm to the contact point,
///   1/m_eff = 1/m + (r×n)ᵀ I⁻¹ (r×n)
///   t_p = w_p d n m_eff / m          (P16)     a_p = w_p d m_eff I⁻¹ (r×n)   (P17)
///   p_p += k' t_p                    (P18)     q_p <- exp(k' a_p) ⊗ q_p      (P19)
/// so its contact point moves by k' w_p d along n. k' = 1 - (1 - k_c)^(1/n_s).
void project_haptic_constraint(const Model& model, Predicted& predicted, CouplingConstraint& c,
                               int iterations);

/// One XPBD projection of C = n·(l - u) = -d with compliance α = 1/k_f (Macklin et al. 2016):
/// Δλ = (-C - α̃ λ) / (Σ_p w_p² / m_eff,p + α̃), α̃ = α / Δt²; each particle's contact point
/// moves by w_p Δλ / m_eff,p along n.
void project_xpbd_coupling(const Model& model, Predicted& predicted, CouplingConstraint& c);

/// A ProjectionHook that projects `c` (a CouplingConstraint*) every iteration.
ProjectionHook coupling_hook(CouplingConstraint& c);

/// The haptic constraint and XPBD kinds behind the Coupling interface: in contact, the
/// constraint bound to the contact point, projected every iteration through the hook.
class ConstraintCoupling final : public Coupling {
public:
    explicit ConstraintCoupling(CouplingConstraint::Kind kind) { constraint_.kind = kind; }
    void prepare(const Model& model, const CouplingDesc& desc, const ContactMessage& contact,
                 StepInput& in) override;
    const CouplingConstraint& constraint() const { return constraint_; }

private:
    CouplingConstraint constraint_;
};

}  // namespace oph::haptics
