// The study's named scenarios (issue 7) and one run of a scenario at one configuration:
// a press of the paper box, a poke of the bunny (both through haptics::HapticSession with a
// scripted trajectory device, deterministic lockstep), and the gravity sag of the clamped
// bar (no device). A run records what the accuracy measures need inside its measurement
// window, and the time of each physics step.
#pragma once

#include <string>
#include <vector>

#include "engine/scenes.hpp"
#include "haptics/coupling/coupling.hpp"
#include "haptics/scene/haptic_scene.hpp"
#include "haptics/devices/trajectory_device.hpp"

namespace oph::study {

struct Scenario {
    enum class Kind { Press, Sag };
    std::string name;           ///< "paper-box-press", "bunny-poke", "bar-sag"
    std::string scene;          ///< shipped scene (assets/scenes/<scene>.toml)
    Kind kind = Kind::Press;
    double depth_m = 0.003;     ///< Press: device depth below the touched point at the bottom (m)
    /// Press: where the device comes down. Top: haptics::top_of (the highest, most central
    /// point: the box's top face). Centroid: the highest surface point on the vertical line
    /// through the rest surface's vertex centroid (the bunny's back; its top is an ear tip,
    /// which bends away and lets the frictionless proxy slide off).
    enum class Target { Top, Centroid };
    Target target = Target::Top;
    haptics::PressTiming timing;  ///< Press: the motion (release is never reached)
    double window_start_s = 0.0;  ///< measurement window [start, end] (s)
    double end_s = 0.0;           ///< the run stops here
    std::vector<int> particles;   ///< particle counts swept; the first is the scene's own
    /// Substeps S of the converged reference in the full study (reference_trace runs S/4,
    /// S/2 and S and extrapolates in the step): presses 128, the sag 256.
    int reference_substeps = 128;
    /// Press: what presses (haptics/tool/tool.hpp): "sphere" (the 3-DOF proxy) or a built-in
    /// 6-DOF tool ("capsule"), held at the calibration pose.
    std::string tool = "sphere";
    bool coupled() const { return kind == Kind::Press; }
};

/// The four scenarios:
///   paper-box-press  paper box (25 particles), 3 mm press in 0.2 s, held; window: the hold
///                    0.25-0.40 s;
///   bunny-poke       bunny (80 particles; swept 40, 80, 160, 320), 5 mm poke down on its
///                    back (Target::Centroid) in 0.2 s, held; window 0.25-0.40 s;
///   bar-sag          the 10 cm cantilever (60 particles) under gravity from rest, no
///                    device; window 0.40-0.50 s;
///   paper-box-capsule  the paper-box press with the built-in capsule (a 30 mm stylus lying
///                    across the top, 6-DOF): the force and the torque at the grip compared.
const std::vector<Scenario>& builtin_scenarios();
/// By name; std::invalid_argument listing the names otherwise.
const Scenario& find_scenario(const std::string& name);

/// One configuration of the sweep.
struct Config {
    std::string scenario;
    CouplingDesc::Kind coupling = CouplingDesc::Kind::None;  ///< None for bar-sag
    int iterations = 10;  ///< n_s
    int substeps = 1;
    int particles = 0;    ///< 0: the scenario's own count
};

/// What one run produced.
struct Trace {
    /// Blended surface at every physics step inside the window (m).
    std::vector<std::vector<Vec3>> surfaces;
    /// Device force after the last haptic tick before each of those steps (N); zeros for Sag.
    std::vector<Vec3> forces_N;
    /// The torque on the user after the same ticks (N m); zeros but for a 6-DOF tool.
    std::vector<Vec3> torques_Nm;
    double energy_start_J = 0.0;  ///< mechanical_energy at the window's first step
    double energy_end_J = 0.0;    ///< ... at its last
    double residual_m = 0.0;      ///< shape_matching_residual after the last step
    std::vector<double> step_us;  ///< every physics step: OP step with coupling + blend + refit
    int particles = 0;            ///< the count actually placed
};

/// Runs `config` on `scenario`. Throws std::invalid_argument / ModelError / SceneError
/// naming the field for a configuration the engine refuses.
Trace run_config(const Scenario& scenario, const Config& config);

/// Where the press of `scenario` starts on `model`'s rest surface (its Target).
Vec3 press_point(const Scenario& scenario, const Model& model);


}  // namespace oph::study
