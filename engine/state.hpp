// Everything that persists from step to step. Copying a State gives a snapshot; two equal
// States step to bit-identical results (there is no hidden state elsewhere: what a step
// needs only while it runs, the predicted configuration among it, is its Workspace).
#pragma once

#include <cstdint>
#include <vector>

#include "engine/group_layout.hpp"
#include "engine/model.hpp"
#include "engine/simd_path.hpp"

namespace oph {

struct State {
    std::vector<Vec3> position_m;        ///< x_i
    std::vector<Vec3> velocity_mps;      ///< v_i
    std::vector<Quat> orientation;       ///< q_i
    std::vector<Vec3> angular_velocity;  ///< ω_i (rad/s, world frame)
    std::vector<Quat> group_rotation;    ///< R_G per group: warm start of the extraction
    double time_s = 0.0;
    std::uint64_t steps = 0;
};

/// The rest configuration at rest.
State make_rest_state(const Model& model);

/// The predicted configuration of a step (method.md section 1): p_i = x_i + h v_i and
/// q_i* = exp(h ω_i) ⊗ q_i, moved by every projection, then integrated into the State.
/// Valid only inside a step; every step overwrites it before reading it.
struct Predicted {
    std::vector<Vec3> position_m;   ///< p_i
    std::vector<Quat> orientation;  ///< q_i*
};

/// Scratch memory of the step, sized once for a model (no allocation while stepping).
/// Its contents never carry from one step to the next.
struct Workspace {
    Predicted predicted;           ///< p_i and q_i* (at rest after resize_for)
    std::vector<Mat3> moment;      ///< A_i of each particle for the current iteration (the group solve gathers it)
    SimdPath path = SimdPath::Scalar;   ///< the group solve's kernels (engine/simd_path.hpp)
    GroupLayout groups;                 ///< the model's groups laid out for path's lanes
    std::vector<double> group_scratch;  ///< the group solve's p_i and goal of every member
    /// Sizes everything for the model, the group solve on `path` (throws
    /// std::invalid_argument naming it when this CPU or build cannot run it). The group
    /// layout copies the model's group constants: call it again after editing a model.
    /// Reuses its storage: no allocation for a model of the same size.
    void resize_for(const Model& model, SimdPath path = default_simd_path());
};

/// FNV-1a hash of every byte of the state's arrays and counters (for determinism tests).
std::uint64_t state_hash(const State& state);

/// Σ m v (kg m/s).
Vec3 linear_momentum(const Model& model, const State& state);
/// Σ m x × v + R I0 Rᵀ ω about the origin (kg m²/s): orbital plus particle spin.
Vec3 angular_momentum(const Model& model, const State& state);
/// Σ ½ m v² + ½ ωᵀ I ω (J).
double kinetic_energy(const Model& model, const State& state);
/// max_i |x_i - x̄_i| (m).
double max_displacement(const Model& model, const State& state);
/// How far the object is from a rigid motion of its rest shape (m): max_i |x_i - (c + R (x̄_i - c̄))|
/// with c, c̄ the current and rest centres of mass and R the polar rotation of the whole
/// object's mass-weighted moment matrix (shape matching of one group of every particle,
/// Müller et al. 2005). Unlike max_displacement it ignores a fall or a throw. O(n), no
/// allocation; infinity when a position is not finite.
double max_deformation(const Model& model, const State& state);
/// Every position, velocity, orientation and angular velocity finite.
bool all_finite(const State& state);

}  // namespace oph

namespace oph {
/// Sets every group's warm-start rotation from the current positions with the cold-start
/// safe extraction. Call after placing a state by hand (a teleport, a loaded snapshot),
/// so the bounded per-step extraction starts near its answer.
void reset_group_rotations(const Model& model, State& state);
}  // namespace oph
