// The paper's evaluation (method.md section 6), headless: presses of the paper box with
// the force-based coupling and with the haptic constraint, the identification of k_c
// against k_f, and the two stability tests. Plots and files are the CLI's business.
#pragma once

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "haptics/scene/haptic_scene.hpp"
#include "haptics/session/metrics.hpp"
#include "haptics/devices/trajectory_device.hpp"
#include "haptics/tool/tool.hpp"

namespace oph::haptics {

/// The three springs of the paper's identification and test 1 (N/m) and its pairs.
inline constexpr std::array<double, 3> kPaperKf{100.0, 200.0, 300.0};
inline constexpr std::array<double, 3> kPaperKc{0.075, 0.15, 0.225};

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
    /// What presses (haptics/tool/tool.hpp): the built-in sphere (the paper's 3-DOF proxy,
    /// of the scene's proxy radius) or a 6-DOF tool, held at the calibration pose.
    ToolDesc tool;
};

/// How a press behaved (method.md section 8): the proxy and every particle stayed in the
/// frame and the hold's force is steady, or it oscillates, or the run left the frame.
enum class PressState {
    Stable,    ///< hold p2p force within kChatterFraction of the hold's mean force (or 1 mN)
    Chatter,   ///< in the frame, but the hold's force oscillates more than that
    Diverged,  ///< the proxy or a particle left the frame, a value was not finite, or the
               ///< proxy popped through the surface: its p2p force is no oscillation
};
const char* to_string(PressState state);
/// Chatter: p2p force in the hold above this fraction of the hold's mean |F|.
inline constexpr double kChatterFraction = 0.1;
/// The frame: the object's rest bounds grown by the press's clearance plus this (m).
inline constexpr double kFrameMargin_m = 0.005;

struct PressRun {
    PressSpec spec;
    std::vector<TickRecord> records;  ///< every haptic tick
    std::vector<PhysicsStepReport> steps;  ///< every physics step (its Deform, Blend, refit times)
    RunMetrics metrics;
    double surface_depth_m = 0.0;     ///< how far the proxy went down in the hold (m)
    /// The paper's h: how far the particle nearest the pressed point (at rest) went down,
    /// averaged over the second half of the hold (m)
    double particle_depth_m = 0.0;
    int pressed_particle = -1;        ///< that particle's index
    double mean_hold_force_N = 0.0;   ///< mean |F| over the hold after its first 0.3 s
    bool left_frame = false;          ///< the proxy or a particle left the frame
    PressState state = PressState::Stable;
    std::string device;               ///< what moved the end-point ("scripted path", "simulated SPIDAR-G6 in a simulated hand")
    double hold_start_s = 0.0, hold_end_s = 0.0;
    /// The p2p force when it measures an oscillation (not diverged), else NaN.
    double oscillation_p2p_N() const;
};

/// Called after each physics step of a press with the touched object (its state and blended
/// surface just after the step) and the tick that preceded the step.
using PressObserver = std::function<void(const WorldObject& object, const TickRecord& tick)>;

/// The particle nearest `point_m` in the object's rest state: the paper's "nearest particle".
int nearest_particle(const WorldObject& object, const Vec3& point_m);

/// The contact's translational effective mass under the force-based coupling (kg): the
/// force F at the pressed point of the rest surface is shared among the bound particles as
/// w_p F / s, so the point accelerates by F sum_p w_p^2 / (s m_p): m_eff = s / sum_p w_p^2 / m_p.
double force_effective_mass_kg(const WorldObject& object, const Vec3& point_m, double mass_scale);

/// The explicit loop gain g = k_f dt^2 / m_eff (method.md 6.1): the force-based coupling
/// diverges linearly at g = (4 - 3k) / (1 - k); on the paper box under a scripted press it is
/// stable up to g = 2.8 and chatters or diverges from 5.6 (the sensitivity study).
double loop_gain(double k_f_N_per_m, double dt_s, double m_eff_kg);

/// One press of `scene`'s first object (the paper box), in lockstep. The end-point plays the
/// press exactly, or, when the scene's device is "hand" or "spidar-sim", a simulated hand
/// (the scene's hand_* keys) holding that device follows it: the hand in the loop; `after_step`, when given, sees every physics step (the run is the same with
/// or without it).
PressRun run_press(const haptics::HapticScene& scene, const PressSpec& spec, const PressObserver& after_step = {});

/// The static equilibrium of a press: the device held at spec.depth_m below the top until
/// nothing moves. It is the fixed point x* = Step(x*) of a physics step with zero velocity,
/// found by under-relaxed fixed-point iteration
///     x_{n+1} = x_n + beta (Step(x_n) - x_n),  v = 0 after each step,
/// (orientations by slerp with the same beta), with `ticks_per_step` haptic ticks between
/// steps so the proxy settles on each surface. Relaxation changes the path, never the fixed
/// point, so the force-based coupling, whose dynamics never settle at these gains (the
/// explicit loop gain k_f dt^2 / m_eff is 17-50 on the real paper box, m_eff ~ 0.59 g), has a well-defined
/// depth that can be compared with the haptic constraint's.
struct Equilibrium {
    double depth_m = 0.0;          ///< the paper's h: drop of the particle nearest the pressed point (m)
    double proxy_drop_m = 0.0;     ///< how far the proxy went down (m), as PressRun's surface_depth_m
    double force_N = 0.0;          ///< |F_user| at the fixed point (N)
    int iterations = 0;            ///< relaxation iterations used
    bool converged = false;        ///< settled (EquilibriumSettings: tolerance_m, relative_tolerance)
    double spread_m = 0.0;         ///< max - min of the depth over the last 50 iterations (m)
};
struct EquilibriumSettings {
    /// beta in (0, 1]: stable while beta (1 + loop gain) < 2. 0: automatic, 1 for the
    /// haptic constraint (a positional, implicit push) and 0.5 / (1 + g) for the force-based
    /// coupling, g its loop gain at the pressed point (0.01 on the real 8 g box, 0.4 at s = 190).
    double relaxation = 0.0;
    int max_iterations = 6000;
    double tolerance_m = 1e-9;
    /// Also settled when the last 50 iterations span at most this fraction of the depth: a
    /// millimetre press whose force-based equilibrium jitters by nanometres (1e-5 of it).
    double relative_tolerance = 1e-5;
};
Equilibrium equilibrium_press(const haptics::HapticScene& scene, const PressSpec& spec, const EquilibriumSettings& settings = {});

/// The bisection's smallest k_c' (per iteration).
inline constexpr double kSmallestKcPerIteration = 1e-8;

/// h_c matches h_f when they differ by at most this fraction of h_f.
inline constexpr double kIdentificationMatchTolerance = 0.01;

struct Identification {
    double k_f_N_per_m = 0.0;
    double k_c = 0.0;              ///< ours: the k_c whose equilibrium depth equals the force-based one
    double k_c_per_iteration = 0.0;   ///< k_c' = 1 - (1 - k_c)^(1/n_s), the variable bisected
    double paper_k_c = 0.0;        ///< the paper's value for this k_f
    double depth_force_m = 0.0;    ///< h_f, static equilibrium of the force-based coupling
    double depth_constraint_m = 0.0;  ///< h_c at our k_c
    double proxy_drop_force_m = 0.0;       ///< the proxy's drop at the force-based equilibrium (m)
    double proxy_drop_constraint_m = 0.0;  ///< the proxy's drop at h_c (m)
    /// The single-particle model's k_c (method.md 6.1, predicted_k_c) for the K the
    /// force-based coupling meets, and the shape-matching stiffness the pressed particle
    /// shows under it.
    double k_c_predicted = 0.0;
    double k_effective = 0.0;
    /// The dynamic force-based press (the scene's device) and how it behaved.
    double force_p2p_N = 0.0;
    PressState force_state = PressState::Stable;
    double force_force_N = 0.0;    ///< |F_user| at the force-based equilibrium
    double dynamic_depth_force_m = 0.0;  ///< mean depth over the hold of the dynamic force-based press
    /// Which equilibria settled (Equilibrium::converged), and by how much each still moved.
    bool force_converged = false;        ///< h_f
    bool full_converged = false;         ///< h_c(k_c = 1)
    bool constraint_converged = false;   ///< h_c at our k_c (the same as full when saturated)
    double force_spread_m = 0.0, full_spread_m = 0.0, constraint_spread_m = 0.0;
    bool converged = false;        ///< the two depths compared, h_f and h_c, converged
    bool saturated = false;        ///< h_f >= h_c(k_c = 1): no k_c reaches h_f, k_c = 1 reported
    /// Not saturated, |h_c - h_f| <= kIdentificationMatchTolerance h_f, and both depths
    /// known ten times finer than that: converged, or still jittering over the convergence
    /// window by at most a tenth of the tolerance (the force-based equilibrium of a heavy box
    /// jitters by ~0.2 um on a 1 mm press: 2e-4 of it).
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
/// log k_c' (the per-iteration k_c') in [1e-8, 1], on which h_c grows smoothly: on k_c
/// itself every k_c' above 0.4 lies beyond k_c = 0.99 (n_s = 10), out of a bisection's
/// reach, and a linear bisection cannot resolve the k_c ~ 1e-4 of a heavy box.
Identification identify_k_c(const haptics::HapticScene& scene, double k_f_N_per_m, double paper_k_c, const PressSpec& base);

/// The single-particle model of method.md 6.1. One PBD particle of mass m held to its goal
/// with a shape-matching stiffness k per step (a = 1 - (1 - k)^(1/n_s) per iteration) meets a
/// force with K = k m / ((1 - k) dt^2); the haptic constraint's fixed point equals the
/// force-based one when b / (1 - b) = a k_f / K, b = k_c', k_c = 1 - (1 - b)^n_s.
/// On an object the pressed particle's goal moves with it (it is a member of its own
/// groups), so it shows a smaller k than the solver's: k_effective inverts K = k m / ((1 -
/// k) dt^2) for the measured K (the particle's mass m times the force's mass scale).
double effective_stiffness(double K_N_per_m, double mass_kg, double dt_s);
double predicted_k_c(double k_f_N_per_m, double K_N_per_m, double k_effective, int iterations);

/// What an identification found, in words, each said only when its flag says so: "matched";
/// "h_c = h_f within 1 %" (not every equilibrium converged); "not matched: h_c - h_f = ..."; or
/// "saturated at k_c = 1: h_f >= h_c(1)"; then "not converged: ..." naming each of the two
/// compared equilibria (h_f; h_c, which is h_c(1) when saturated) that did not settle and how
/// far it still moved over the convergence window.
std::string identification_note(const Identification& id);

}  // namespace oph::haptics
