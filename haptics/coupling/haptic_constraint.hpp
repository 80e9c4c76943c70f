// The paper's haptic constraint (method.md section 4b, equations P1-P19) and its XPBD form
// (section 4c): the virtual coupling solved as a PBD constraint inside the projection loop.
#pragma once

#include <array>
#include <cstdint>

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

/// One contact of a tool's constraint (docs/tools.md, T1-T7): the part's axis point a_i,
/// carried by the surface as l_i = the bound contact point + offset_m, should go where the
/// device's pose takes it, u_i = a_i + t + ρ_i: t = u - l (the translation, k_c) and
/// ρ_i = (R_u R_lᵀ - I)(a_i - l) (the turn, k_r, its own constraint).
struct ToolConstraintContact {
    ContactBinding binding;
    Vec3 offset_m = Vec3::Zero();     ///< o_i = a_i - contact point (m)
    Vec3 translated_m = Vec3::Zero(); ///< g_i = a_i + t: the translational constraint's goal (m)
    Vec3 turn_m = Vec3::Zero();       ///< ρ_i (m)
    Vec3 turned_m = Vec3::Zero();     ///< s_i: the part of ρ_i pushed so far this step (m)
    double arm_m = 0.0;               ///< |a_i - l| (m): the rotational compliance's lever
    /// Σ_p w_p²: the fraction of its own push the bound point moves (each particle's contact
    /// point moves by w_p of it, P16-P17, where the contacts pushing it agree), by which s_i
    /// counts what the turn has achieved
    double carried = 1.0;
    double share = 1.0;               ///< σ_i, the contact's fraction of the push (XPBD compliance)
    double lambda_t = 0.0;            ///< XPBD multipliers of this substep (N s²)
    double lambda_r = 0.0;
};

inline constexpr int kMaxToolPushes = kMaxMessageToolContacts * kMaxBoundParticles;

/// The particles a tool's contacts push, each once. Each iteration finds every contact's push
/// from the same positions (Jacobi) and moves a particle by the mean of its contacts' pushes,
/// weighted by how much of each contact it carries, so the contacts' order does not matter (a
/// symmetric press stays symmetric).
struct ToolPushes {
    int count = 0;                                   ///< distinct particles pushed
    std::array<int, kMaxToolPushes> particle{};
    std::array<Vec3, kMaxToolPushes> translation{};  ///< Σ_i w_ip × P16 push, this iteration (m)
    std::array<Vec3, kMaxToolPushes> rotation{};     ///< Σ_i w_ip × P17 push, this iteration (rad)
    std::array<double, kMaxToolPushes> weight_sum{}; ///< Σ_i w_ip over the contacts that pushed
    /// slot[i][j]: the entry of contact i's j-th bound particle p
    std::array<std::array<std::uint16_t, kMaxBoundParticles>, kMaxMessageToolContacts> slot{};
};

/// A tool's constraint for one physics step: every contact of the latest tick.
struct ToolConstraint {
    CouplingConstraint::Kind kind = CouplingConstraint::Kind::HapticConstraint;
    int count = 0;
    std::array<ToolConstraintContact, kMaxMessageToolContacts> contacts{};
    double k_c = 0.225, k_r = 0.225;        ///< the haptic constraint's, in [0, 1]
    double k_f_N_per_m = 300.0;             ///< XPBD: translational compliance 1 / (σ_i k_f)
    double k_t_Nm_per_rad = 0.1;            ///< XPBD: rotational compliance |a_i|² / (σ_i k_t)
    double dt_s = 0.01;                     ///< XPBD: the substep (s)
    ToolPushes pushes;
};

/// The haptic constraint for a tool, one iteration: for each contact, with k' = 1 - (1 - k)^(1/n_s),
///   rot_i = k_r' (ρ_i - s_i),   tr_i = k_c' (g_i - (l_i - s_i)),   P_i = tr_i + rot_i,
/// s_i += Σ w_p² rot_i (what the bound point moves of it), and the contact's particles are
/// pushed by P_i as P16-P19 push them by k' d n (only while P_i points into the surface), all
/// contacts at once (ToolPushes). One sphere on the grip: ρ = 0, g = u, so
/// P = k_c' (u - l): the 3-DOF haptic constraint.
void project_tool_haptic_constraint(const Model& model, Predicted& predicted, ToolConstraint& c, int iterations);

/// XPBD for a tool: per contact, C_t = |g_i - (l_i - s_i)| with compliance 1 / (σ_i k_f) and
/// C_r = |ρ_i - s_i| with compliance |a_i|² / (σ_i k_t), each with its own multiplier.
void project_tool_xpbd(const Model& model, Predicted& predicted, ToolConstraint& c);

/// The haptic constraint and XPBD kinds behind the Coupling interface: in contact, the
/// constraint bound to the contact point, projected every iteration through the hook.
class ConstraintCoupling final : public Coupling {
public:
    explicit ConstraintCoupling(CouplingConstraint::Kind kind) { constraint_.kind = kind; }
    void prepare(const Model& model, const CouplingDesc& desc, const ContactMessage& contact,
                 StepInput& in) override;
    const CouplingConstraint& constraint() const { return constraint_; }
    const ToolConstraint& tool_constraint() const { return tool_; }

private:
    void prepare_tool(const Model& model, const CouplingDesc& desc, const ContactMessage& contact, StepInput& in);
    CouplingConstraint constraint_;
    ToolConstraint tool_;
};

}  // namespace oph::haptics
