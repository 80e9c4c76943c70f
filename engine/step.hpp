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
struct ProjectionHook {
    void (*project)(void* user, const Model& model, State& state, int iteration,
                    int iterations) = nullptr;
    void* user = nullptr;
};

/// Inputs that change from step to step (MuJoCo's mj_step1/mj_step2 input window).
struct StepInput {
    /// Optional external force per particle (N), applied in the prediction (the
    /// force-based coupling of method.md §4a). Empty: none.
    std::span<const Vec3> external_force_N;
    ProjectionHook hook;
};

/// Per-phase counters, cheap enough to keep on: how much work the step did.
struct StepStats {
    int rotation_iterations = 0;  ///< total extraction iterations over the step
    int projections = 0;          ///< projection iterations run
};

/// Advances the state by model.solver.dt_s. Allocates nothing when `workspace` was sized
/// for `model`. Deterministic: the same inputs give bit-identical states.
StepStats step(const Model& model, State& state, Workspace& workspace,
               const StepInput& input = {});

}  // namespace oph
