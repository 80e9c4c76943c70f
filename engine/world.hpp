// A compiled scene: every object's constant model, its state and scratch, and the
// decisions about work the scene does not need (sleeping objects, unused blending).
#pragma once

#include <span>
#include <vector>

#include "engine/blend.hpp"
#include "engine/scenes.hpp"
#include "engine/step.hpp"

namespace oph {

struct WorldObject {
    Model model;
    State state;
    Workspace workspace;
    Surface surface;
    int resting_steps = 0;  ///< consecutive steps below the sleep threshold
    bool asleep = false;
    bool surface_stale = true;  ///< stepped (or reset) since the surface was last blended
};

struct World {
    std::vector<WorldObject> objects;
    SleepDesc sleep;
    /// Something renders, records or touches the surface: blend_world() does work.
    bool needs_surface = false;
    /// ... and its normals (drawn, or force shading): off, blend_world() skips them.
    bool needs_normals = true;
};

/// Compiles the scene (throws SceneError). `surface_wanted`: the caller renders or
/// measures the surface even if the scene itself does not need it.
World make_world(const Scene& scene, bool surface_wanted);

struct WorldStepReport {
    int stepped = 0;  ///< objects stepped
    int asleep = 0;   ///< objects skipped because they sleep
    StepStats stats;  ///< summed over the stepped objects
};

/// Steps every awake object by its dt. `inputs` is empty or has one entry per object; an
/// input with a force or a projection hook is contact and wakes a sleeping object.
/// Allocates nothing.
WorldStepReport step_world(World& world, std::span<const StepInput> inputs = {});

/// Blends every object's surface when world.needs_surface; returns the objects blended.
int blend_world(World& world);

/// Wakes an object (after a parameter change, a teleport, a contact).
void wake(WorldObject& object);

/// Changes an object's solver settings live (stiffness, n_s, substeps, dt): validated
/// (ModelError naming the field) and the object woken.
void set_solver(WorldObject& object, const SolverSettings& solver);

}  // namespace oph
