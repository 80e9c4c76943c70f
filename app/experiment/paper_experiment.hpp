// The paper's evaluation (method.md section 6), headless: presses of the paper box with
// the force-based coupling and with the haptic constraint, the identification of k_c
// against k_f, and the two stability tests. Plots and files are the CLI's business.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "haptics/scene/haptic_scene.hpp"
#include "haptics/session/metrics.hpp"
#include "haptics/devices/trajectory_device.hpp"

namespace oph::haptics {

struct PressSpec {
    CouplingDesc::Kind coupling = CouplingDesc::Kind::HapticConstraint;
    double k_f_N_per_m = 300.0;
    double k_c = 0.225;
    double stiffness = 0.5;        ///< the box's shape-matching k
    double depth_m = 0.005;        ///< device depth below the top at the bottom of the press
    PressTiming timing;
    /// The rest-surface point pressed straight down; empty: the object's top (top_of). A
    /// curved object's highest point may be a tip the proxy slides off.
    std::optional<Vec3> press_point_m;
};

struct PressRun {
    PressSpec spec;
    std::vector<TickRecord> records;  ///< every haptic tick
    std::vector<PhysicsStepReport> steps;  ///< every physics step (its Deform, Blend, refit times)
    RunMetrics metrics;
    double surface_depth_m = 0.0;     ///< how far the touched surface went down in the hold
    double hold_start_s = 0.0, hold_end_s = 0.0;
};

/// Called after each physics step of a press with the touched object (its state and blended
/// surface just after the step) and the tick that preceded the step.
using PressObserver = std::function<void(const WorldObject& object, const TickRecord& tick)>;

/// One press of `scene`'s first object (the paper box) with the device playing the press,
/// in lockstep; `after_step`, when given, sees every physics step (the run is the same with
/// or without it).
PressRun run_press(const haptics::HapticScene& scene, const PressSpec& spec, const PressObserver& after_step = {});

/// The static equilibrium of a press: the device held at spec.depth_m below the top until
/// nothing moves. It is the fixed point x* = Step(x*) of a physics step with zero velocity,
/// found by under-relaxed fixed-point iteration
///     x_{n+1} = x_n + beta (Step(x_n) - x_n),  v = 0 after each step,
/// (orientations by slerp with the same beta), with `ticks_per_step` haptic ticks between
/// steps so the proxy settles on each surface. Relaxation changes the path, never the fixed
/// point, so the force-based coupling, whose dynamics never settle at these gains (the
/// explicit loop gain k_f dt^2 / m_eff is 8-23 on the paper box, m_eff ~ 1.3 g), has a well-defined
/// depth that can be compared with the haptic constraint's.
struct Equilibrium {
    double depth_m = 0.0;          ///< surface depth under the proxy (m), as PressRun's
    double force_N = 0.0;          ///< |F_user| at the fixed point (N)
    int iterations = 0;            ///< relaxation iterations used
    bool converged = false;        ///< depth changed < tolerance_m over the last 50 iterations
    double spread_m = 0.0;         ///< max - min of the depth over the last 50 iterations (m)
};
struct EquilibriumSettings {
    double relaxation = 0.02;      ///< beta in (0, 1]: stable while beta (1 + loop gain) < 2
    int max_iterations = 6000;
    double tolerance_m = 1e-9;
};
Equilibrium equilibrium_press(const haptics::HapticScene& scene, const PressSpec& spec, const EquilibriumSettings& settings = {});

/// h_c matches h_f when they differ by at most this fraction of h_f.
inline constexpr double kIdentificationMatchTolerance = 0.01;

struct Identification {
    double k_f_N_per_m = 0.0;
    double k_c = 0.0;              ///< ours: the k_c whose equilibrium depth equals the force-based one
    double k_c_per_iteration = 0.0;   ///< k_c' = 1 - (1 - k_c)^(1/n_s), the variable bisected
    double paper_k_c = 0.0;        ///< the paper's value for this k_f
    double depth_force_m = 0.0;    ///< h_f, static equilibrium of the force-based coupling
    double depth_constraint_m = 0.0;  ///< h_c at our k_c
    double force_force_N = 0.0;    ///< |F_user| at the force-based equilibrium
    double dynamic_depth_force_m = 0.0;  ///< mean depth over the hold of the dynamic force-based press
    /// Which equilibria settled (Equilibrium::converged), and by how much each still moved.
    bool force_converged = false;        ///< h_f
    bool full_converged = false;         ///< h_c(k_c = 1)
    bool constraint_converged = false;   ///< h_c at our k_c (the same as full when saturated)
    double force_spread_m = 0.0, full_spread_m = 0.0, constraint_spread_m = 0.0;
    bool converged = false;        ///< the two depths compared, h_f and h_c, converged
    bool saturated = false;        ///< h_f >= h_c(k_c = 1): no k_c reaches h_f, k_c = 1 reported
    /// Not saturated, converged, and |h_c - h_f| <= kIdentificationMatchTolerance h_f.
    bool matched = false;
    double depth_constraint_full_m = 0.0;   ///< h_c at k_c = 1, the deepest the constraint goes
    double depth_constraint_paper_m = 0.0;  ///< h_c at the paper's k_c
    /// The object stiffness under which the paper's pair would match: a linear object K
    /// pressed through a spring k_f settles at h = h_full k_f / (k_f + K), so with h = h_c at
    /// the paper's k_c, K = k_f (h_full / h - 1) (N/m). Equal across the three pairs when the
    /// paper's pairs are consistent with one object.
    double paper_implied_stiffness_N_per_m() const {
        return depth_constraint_paper_m > 0.0 ? k_f_N_per_m * (depth_constraint_full_m / depth_constraint_paper_m - 1.0) : 0.0;
    }
    /// The object's static stiffness as the force-based coupling meets it, F_f / h_f (N/m).
    double object_stiffness_N_per_m() const { return depth_force_m > 0.0 ? force_force_N / depth_force_m : 0.0; }
};

/// The paper's identification for one k_f (method.md section 6): the force-based press's
/// depth h_f, then bisection until the haptic constraint's h_c = h_f. The depths are static
/// equilibria (equilibrium_press), the "same spring effect" the paper asks for; the dynamic
/// force-based press oscillates about a deeper mean (reported too). The bisection runs on
/// the per-iteration k_c' in [0, 1], on which h_c grows smoothly: on k_c itself every
/// k_c' above 0.4 lies beyond k_c = 0.99 (n_s = 10), out of a bisection's reach.
Identification identify_k_c(const haptics::HapticScene& scene, double k_f_N_per_m, double paper_k_c, const PressSpec& base);

/// What an identification found, in words, each said only when its flag says so: "matched";
/// "h_c = h_f within 1 %" (not every equilibrium converged); "not matched: h_c - h_f = ..."; or
/// "saturated at k_c = 1: h_f >= h_c(1)"; then "not converged: ..." naming each of the two
/// compared equilibria (h_f; h_c, which is h_c(1) when saturated) that did not settle and how
/// far it still moved over the convergence window.
std::string identification_note(const Identification& id);

}  // namespace oph::haptics
