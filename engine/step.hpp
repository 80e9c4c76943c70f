// One physics step of oriented particles under position based dynamics (method.md §1).
#pragma once

#include <span>

#include "engine/model.hpp"
#include "engine/state.hpp"

namespace oph {

/// A constraint projected inside the loop by a caller (the haptic constraint of
/// method.md §4b lives in haptics/ and plugs in here). Called once per projection
/// iteration, after shape matching and the scene's own constraints, with the linearised
/// iteration count so it can form k' itself. One indirect call per iteration, never per
/// particle.
///
/// It projects `predicted` (p_i, q_i*: the step's Workspace). `state` is read-only: x_i
/// and q_i at the start of the substep (v_i and ω_i already carry its prediction).
struct ProjectionHook {
    void (*project)(void* user, const Model& model, const State& state, Predicted& predicted,
                    int iteration, int iterations) = nullptr;
    void* user = nullptr;
};

/// Inputs that change from step to step (MuJoCo's mj_step1/mj_step2 input window).
struct StepInput {
    /// Optional external force per particle (N), applied in the prediction (the
    /// force-based coupling of method.md §4a). Empty: none.
    std::span<const Vec3> external_force_N;
    ProjectionHook hook;
};

/// Counters of the work a step did, cheap enough to keep on (one add per loop, not per
/// particle). Each effect kind counts the particles its loop visited: a kind the model
/// does not have stays at zero, which the tests use to prove it was never evaluated.
struct StepStats {
    int rotation_iterations = 0;  ///< total extraction iterations over the step
    int projections = 0;          ///< projection iterations run
    long gravity_visits = 0;      ///< UniformAcceleration
    long force_visits = 0;        ///< external forces (force-based coupling)
    long damping_visits = 0;      ///< VelocityDamping
    long plane_visits = 0;        ///< PlaneCollider
    long sphere_visits = 0;       ///< SphereCollider
    long anchor_visits = 0;       ///< Anchor
    long hook_calls = 0;          ///< ProjectionHook

    StepStats& operator+=(const StepStats& o) {
        rotation_iterations += o.rotation_iterations;
        projections += o.projections;
        gravity_visits += o.gravity_visits;
        force_visits += o.force_visits;
        damping_visits += o.damping_visits;
        plane_visits += o.plane_visits;
        sphere_visits += o.sphere_visits;
        anchor_visits += o.anchor_visits;
        hook_calls += o.hook_calls;
        return *this;
    }
};

/// Advances the state by model.solver.dt_s. Allocates nothing when `workspace` was sized
/// for `model`. Deterministic: the same inputs give bit-identical states.
StepStats step(const Model& model, State& state, Workspace& workspace,
               const StepInput& input = {});

}  // namespace oph
