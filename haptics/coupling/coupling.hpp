// How the user is coupled to the model (method.md section 4): the coupling's settings, the
// message the haptic side sends the physics side every tick, the interface every coupling
// kind implements, and the one table that lists the kinds. Adding a coupling is one file
// (a class behind `Coupling` and its factory) and one row in coupling_table.cpp
// (docs/architecture.md, "A new coupling").
#pragma once

#include <array>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "engine/step.hpp"

namespace oph {

/// A coupling's settings (SI units), from a scene's [coupling] table, the CLI or the panel.
struct CouplingDesc {
    /// One value per row of the coupling table (coupling_table.cpp).
    enum class Kind { None, ForceBased, HapticConstraint, Xpbd };
    Kind kind = Kind::None;
    double k_f_N_per_m = 300.0;   ///< virtual-coupling spring k_f
    double b_f_Ns_per_m = 0.0;    ///< virtual-coupling damper b_f
    double k_c = 0.225;           ///< haptic-constraint stiffness in [0, 1] (P1, P18)
    /// A tool's rotational haptic-constraint stiffness in [0, 1]: the fraction of the turn
    /// between the proxy's and the device's pose a step closes (docs/tools.md, T5)
    double k_r = 0.225;
    double proxy_radius_m = 0.001;
    bool force_shading = false;   ///< interpolated normals (Morgenbesser & Srinivasan 1996)
    double friction_static = 0.0; ///< μ_s of the proxy's friction cone
    double friction_dynamic = 0.0;///< μ_d <= μ_s
    double max_force_N = 20.0;    ///< clamp on the rendered force (never zeroed)
    /// A tool's rotational spring and damper (docs/tools.md): the torque on the user is
    /// τ = k_t log(q_proxy q_device⁻¹) - b_t (ω_device - ω_proxy), clamped to max_torque_Nm.
    /// Read only with a 6-DOF tool (the built-in sphere has no orientation to couple).
    double k_t_Nm_per_rad = 0.1;
    double b_t_Nms_per_rad = 0.0;
    double max_torque_Nm = 0.2;
    /// The force-based coupling's mass scale s (dimensionless, > 0): its prediction moves a
    /// particle by h^2 F / (s m) instead of h^2 F / m, as if the contact's particles were s
    /// times heavier, the object's own dynamics unchanged. 1 is the physical coupling. The
    /// paper's pairs imply s ~ 190 on its box (method.md 6.1); the authors' later code sets
    /// every particle's mass to 1 kg (s = 3125 on the 0.32 g particles of the box). Read by
    /// the force-based coupling only.
    double force_mass_scale = 1.0;
};

/// The key of a kind in scenes and on the command line ("none", "force", "constraint", "xpbd").
const char* to_string(CouplingDesc::Kind kind);

}  // namespace oph

namespace oph::haptics {

/// The most contacts of a tool a message carries (haptics/tool/tool_proxy.hpp keeps as many).
inline constexpr int kMaxMessageToolContacts = 48;

/// One contact of a 6-DOF tool as the physics side needs it: where on the surface, and its
/// share of the force on the user (the object feels the opposite).
struct ToolContactShare {
    int triangle = -1;
    Vec3 barycentric = Vec3::Zero();
    Vec3 point_m = Vec3::Zero();       ///< on the surface
    Vec3 axis_point_m = Vec3::Zero();  ///< the tool part's axis point closest to it (proxy pose)
    double share = 0.0;                ///< its fraction of the push, sum 1 over the contacts
    Vec3 force_N = Vec3::Zero();       ///< its push along its normal (N): the proxy's contact force, scaled by the clamp and gain
};

/// Haptic side -> physics side, every tick (plain data).
struct ContactMessage {
    bool contact = false;
    int triangle = -1;
    Vec3 barycentric = Vec3::Zero();
    Vec3 point_m = Vec3::Zero();      ///< contact point on the surface
    Vec3 proxy_m = Vec3::Zero();      ///< l
    Vec3 device_m = Vec3::Zero();     ///< u
    Vec3 force_N = Vec3::Zero();      ///< F_user, on the user
    /// A 6-DOF tool's contacts (0 for the 3-DOF sphere): the fields above then describe the
    /// primary one, and force_N is the sum of the shares.
    int tool_contacts = 0;
    std::array<ToolContactShare, kMaxMessageToolContacts> tool{};
    Quat proxy_orientation = Quat::Identity();   ///< a tool's proxy pose (with proxy_m)
    Quat device_orientation = Quat::Identity();  ///< the device's (with device_m)
};

/// One coupling kind on the physics side: what it adds to the touched object's step.
class Coupling {
public:
    virtual ~Coupling() = default;
    /// Before one physics step of `model` (its solver gives dt and the substeps): fills `in`
    /// (external forces, a projection hook) from the latest tick's contact. Allocates nothing:
    /// buffers are sized for the model when the coupling is made.
    virtual void prepare(const Model& model, const CouplingDesc& desc, const ContactMessage& contact,
                         StepInput& in) = 0;
};

/// One row of the coupling table.
struct CouplingKindInfo {
    CouplingDesc::Kind kind;
    const char* key;     ///< scenes, CLI, CSV columns
    const char* label;   ///< the panel, reports
    bool uses_k_c;       ///< reads k_c (the others couple through k_f and b_f)
    std::unique_ptr<Coupling> (*make)(const Model& model);
};

/// Every coupling kind, in the order of CouplingDesc::Kind.
const std::vector<CouplingKindInfo>& coupling_table();
/// The row of a kind.
const CouplingKindInfo& coupling_info(CouplingDesc::Kind kind);
/// The row with this key, or nullptr.
const CouplingKindInfo* find_coupling(std::string_view key);
/// "'none', 'force', 'constraint', 'xpbd'" (for messages).
std::string coupling_keys_text();
/// The kind with this key; std::invalid_argument "coupling = 'KEY': expected one of ..."
/// otherwise.
CouplingDesc::Kind coupling_kind_of(std::string_view key);

/// One coupling of every kind, made once for a model, so a live change of kind allocates
/// nothing.
class CouplingSet {
public:
    explicit CouplingSet(const Model& model);
    Coupling& of(CouplingDesc::Kind kind) { return *couplings_[static_cast<std::size_t>(kind)]; }

private:
    std::vector<std::unique_ptr<Coupling>> couplings_;
};

// The factories of the rows, one file each.
std::unique_ptr<Coupling> make_no_coupling(const Model& model);
std::unique_ptr<Coupling> make_force_based_coupling(const Model& model);
std::unique_ptr<Coupling> make_haptic_constraint_coupling(const Model& model);
std::unique_ptr<Coupling> make_xpbd_coupling(const Model& model);

}  // namespace oph::haptics

namespace oph {
class TableReader;
}

namespace oph::haptics {

/// Reads a scene's [coupling] table (docs/scenes.md). Throws SceneError naming the file,
/// line, key and value.
CouplingDesc read_coupling_table(TableReader& table);

}  // namespace oph::haptics
