// The scenarios behind the catalogue's rows (hard_cases.hpp): haptic runs of a scene with a
// device that misbehaves on purpose, and engine-only runs of odd objects. Each returns every
// measure a row may ask of it; the catalogue picks one per row.
#pragma once

#include <functional>
#include <string>

#include "engine/scenes.hpp"
#include "haptics/coupling/coupling.hpp"
#include "haptics/devices/device.hpp"
#include "haptics/session/session.hpp"

namespace oph::hardcases {

/// What a device does wrong (or the plain press when None), on top of a press 3 mm deep.
enum class Fault {
    None,
    Teleport10cmInside,  ///< 3 ticks at 1.5 s read 10 cm below the top
    ZeroDistance,        ///< the reading comes down to exactly the top vertex and stays 1 s
    PlusInf,             ///< 10 ticks at 1.5 s read +Inf
    NaN,                 ///< 10 ticks at 1.5 s read NaN
    Huge,                ///< 10 ticks at 1.5 s read 1e30 m
    Frozen,              ///< from 1.2 s the same reading for 0.5 s, then it moves on
    Lost,                ///< valid = false for 100 ms from 1.5 s
    JumpThenLift,        ///< 5 cm below the top for 20 ms at 1.5 s, then 1 cm above
    Slide180,            ///< 2 mm in, sliding ±4 mm along x, turning 180° every 100 ms
};

const char* to_string(Fault f);

/// A 6-DOF tool's case instead of the plain press (the built-in capsule, 30 mm, r 3 mm, its grip
/// scripted in position and orientation; docs/tools.md): each ends lifted 3 cm clear and held.
enum class ToolMove {
    None,
    LeverOverEdge,  ///< over the top's edge, the grip 2 mm beyond the side, pressed 2 mm, levered ±0.6 rad
    Turn180InPit,   ///< pressed 2 mm into the top's centre, turned 180° about the vertical, then about a level axis
    NarrowGap,      ///< lowered into an 8 mm gap, pushed 2 mm into each wall, then turned ±0.6 rad there
};

const char* to_string(ToolMove m);

/// The measures of one haptic run.
struct HapticOutcome {
    long nonfinite = 0;             ///< ticks with a non-finite force, proxy or device point (+1: final state)
    double max_force_N = 0.0;       ///< largest |F| rendered
    double min_energy_J = 0.0;      ///< least passivity-observer energy (the user's input; < 0: created)
    double delivered_J = 0.0;       ///< RunMetrics::passivity_J: most energy delivered to the user
    int pop_through = 0;            ///< RunMetrics::pop_through
    double min_penetration_m = 0.0; ///< least TickRecord::penetration_m (< 0: the sphere below the surface)
    double release_s = 0.0;         ///< from the device clear of the object to |F| < 0.05 N for good (inf: never)
    double final_force_N = 0.0;
    double rest_deformation = 0.0;  ///< max_deformation at the end, over the object's size
    long rejected = 0;
    double zoh_bound_J = 0.0;       ///< ½ k_f Σ|Δu|² over the ticks: the most sampling a spring k_f can create
    double size_m = 0.0;            ///< the object's size (rest bounding-box diagonal)
    double max_torque_Nm = 0.0;     ///< largest |τ| rendered (a tool's run)
};

struct HapticSpec {
    std::function<Scene()> scene;   ///< the world's scene (object 0 is touched)
    CouplingDesc coupling;          ///< kind, k_f, k_c, radius; default k_f 300, k_c 0.225
    Fault fault = Fault::None;
    double depth_m = 0.003;         ///< the press's depth below the top
    double rate_hz = 1000.0;
    ToolMove tool = ToolMove::None; ///< a 6-DOF tool's case (then `fault` is not used)
};

HapticOutcome run_haptic(const HapticSpec& spec);

/// A shipped scene by name, as a scene factory.
std::function<Scene()> shipped(const std::string& name);

/// A scene of one object.
Scene scene_of(const ObjectDesc& d);

/// Engine-only measures of a run.
struct EngineOutcome {
    bool finite = true;
    double max_excursion = 0.0;  ///< max distance of a particle outside the rest box, over the size
    double min_plane_gap = 0.0;  ///< min over planes and particles of (n.x - offset) over the size
    double final_deformation = 0.0;  ///< max_deformation at the end over the size
    double shape_error_ratio = 0.0;  ///< final over initial shape error (particles' RMS after a rigid fit)
    double final_shape_error = 0.0;  ///< final shape error over the size
    double max_displacement = 0.0;   ///< max_displacement at the end over the size
    double surface_rigid_rms_m = 0.0;  ///< surface RMS residual after a rigid fit of rest -> current (m)
    bool normals_unit = true;
};

/// Steps `d` for `seconds` with the state given by `start` applied to the rest state first.
EngineOutcome run_engine(const ObjectDesc& d, double seconds,
                         const std::function<void(const Model&, State&)>& start = {});

/// RMS residual (m) of the best rigid (Kabsch) fit of `rest` onto `cur`, weighted by `w`.
double rigid_rms(const std::vector<Vec3>& rest, const std::vector<Vec3>& cur, const std::vector<double>& w);

}  // namespace oph::hardcases
