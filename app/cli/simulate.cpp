// `simulate`: steps a scene headless and reports per-phase timing and the final state; with
// a trajectory it runs the haptic loop (lockstep: 1 kHz ticks, a physics step every
// 1 / physics rate) and reports the haptic figures too.
//
// By role: the options (SimulateOptions, add_simulate), what to run (plan_run: the scene
// and the settings), the device (build_device), the runs (run_offline, run_lockstep,
// run_realtime) and the report (print_report, report_json and their real-time twins).
// With --json stdout holds one JSON object and nothing else; the text goes to stderr.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "app/cli/commands.hpp"
#include "app/cli/haptic_run.hpp"
#include "app/cli/json_output.hpp"
#include "app/cli/options.hpp"
#include "haptics/devices/registry/device_registry.hpp"
#include "haptics/devices/spidar/spidar_device.hpp"
#include "haptics/record/tick_log_writer.hpp"
#include "haptics/rt/stats.hpp"
#include "haptics/session/metrics.hpp"
#include "haptics/session/session.hpp"
#include "haptics/session/threaded_session.hpp"

namespace oph::cli {
namespace {

// ---- the options --------------------------------------------------------------------------

struct SimulateOptions {
    std::string scene = "bunny";
    std::optional<long long> steps;            ///< default 1000, or the trajectory's length
    bool no_blend = false;
    bool json = false;
    bool realtime = false;
    std::optional<std::string> trajectory;     ///< default the scene's
    std::optional<std::string> device;         ///< default the scene's SPIDAR, or trajectory
    std::optional<std::string> coupling;       ///< default the scene's, or constraint
    std::optional<long long> k_f;              ///< N/m; default the scene's
    std::optional<double> k_c;                 ///< default the scene's
    long long depth_mm = 5;
    std::optional<std::string> record;         ///< tick log CSV; default the scene's [record] csv
    std::optional<std::string> tool;           ///< sphere|capsule|FILE; default the scene's [tool]
};

const char* kSimulateAbout =
    "Steps the scene's objects and prints the median time per step of each phase (Deform:\n"
    "the OP step of method.md section 1; Blend: skinning the surface, section 2), then the\n"
    "particle and vertex counts, the largest particle displacement from rest over the run\n"
    "(m) and whether every value stayed finite.\n"
    "\n"
    "With a trajectory (or a scene whose [device] names one) the haptic loop runs too,\n"
    "in lockstep: ticks at the haptic rate (1 kHz), a physics step every 1/physics rate.\n"
    "\n"
    "--json: stdout holds one JSON object and nothing else (the text above goes to stderr):\n"
    "  scene, steps, dt_s, particles, vertices, deform_us, blend_us (medians per step, us),\n"
    "  max_displacement_m, finite, asleep_steps, guard_restores (physics steps the guard\n"
    "  undid: the object non-finite or deformed beyond its size, restored at rest); with a\n"
    "  device also coupling,\n"
    "  haptic_tick_p50_us, haptic_tick_p99_us, max_force_N, max_torque_Nm (a 6-DOF --tool's\n"
    "  largest torque on the user, 0 with the sphere), max_penetration_m, pop_through,\n"
    "  rejected_readings (device readings refused and held), nonfinite_readings (of those,\n"
    "  NaN or Inf), final_force_N (|F| at the last tick);\n"
    "  with --realtime instead scene, haptic_ticks, physics_steps, haptic_period_mean_us,\n"
    "  haptic_period_p50_us, haptic_period_p99_us, haptic_period_max_us, overruns,\n"
    "  realtime_granted and the haptic fields; with spidar-sim or spidar also spidar_frame,\n"
    "  spidar_pose_error_m and _rad (max over the run, solved pose against the simulated\n"
    "  grip), spidar_wrench_error_N and spidar_torque_error_Nm (max realised-wrench error),\n"
    "  spidar_tick_p50_us, spidar_tick_p99_us (pose + tensions), spidar_exchange_p50_us,\n"
    "  spidar_exchange_p99_us (the hardware exchange alone), spidar_infeasible_ticks,\n"
    "  spidar_pose_not_converged, and the safety counters spidar_pose_non_finite,\n"
    "  spidar_nan_guard_events, spidar_force_clamped_ticks, spidar_rate_limited_ticks,\n"
    "  spidar_slack_events, spidar_dropped_replies, spidar_resyncs, spidar_reconnects,\n"
    "  spidar_needs_calibration (any event is also a warning on stderr); with --record (or the\n"
    "  scene's [record] csv) also record_path, record_rows, record_dropped_ticks. A number that is not\n"
    "  finite is written as null. Percentiles interpolate between the closest ranks\n"
    "  (haptics/rt/stats.hpp; docs/app.md).\n"
    "\n"
    "Exit status: 0 on success, 1 when the scene cannot be built or a value became\n"
    "non-finite, 2 on a usage error.";

void add_options(CLI::App& s, SimulateOptions& o) {
    s.add_option("--scene", o.scene,
                 "a shipped scene (bunny, the default; paper-box; bunny-soft;\n"
                 "box-drop; bar-sag: see assets/scenes/) or a scene file (.toml)")
        ->type_name("NAME|FILE");
    s.add_option("--steps", o.steps, "physics steps to run (default 1000, or the trajectory's length)")
        ->type_name("N")
        ->check(integer_in(1, 10000000));
    s.add_flag("--no-blend", o.no_blend, "skip blending when no device touches the surface");
    s.add_option("--trajectory", o.trajectory,
                 "'press' (down over the object's top, hold, release) or a CSV of\n"
                 "time_s,x_m,y_m,z_m rows")
        ->type_name("press|FILE.csv");
    s.add_option("--device", o.device,
                 "trajectory (played exactly, default), hand (a simulated hand\n"
                 "holding the grip follows it and yields to the force), spidar-sim\n"
                 "(that hand holds the grip of a simulated SPIDAR-G6: counts, pose,\n"
                 "tensions and volts every tick; the frame is the scene's\n"
                 "device.frame, default X5) or spidar (the real one on device.port)")
        ->type_name("KIND")
        ->check(one_of(haptics::device_kinds()));
    s.add_option("--coupling", o.coupling,
                 "force (the paper's baseline), constraint (the paper's haptic\n"
                 "constraint, the default) or xpbd")
        ->type_name(coupling_choices("|"))
        ->check(accepted_by([](const std::string& v) { parse_coupling(v); }, ""));
    s.add_option("--k-f", o.k_f, "virtual-coupling spring k_f (N/m, default the scene's or 300)")
        ->type_name("N_PER_M")
        ->check(integer_in(1, 100000));
    s.add_option("--k-c", o.k_c, "haptic-constraint stiffness k_c (default the scene's, 0.225)")
        ->type_name("K")
        ->check(number_in(0.0, 1.0));
    s.add_option("--depth-mm", o.depth_mm, "press depth below the top (mm)")
        ->type_name("D")
        ->check(integer_in(0, 200))
        ->capture_default_str();
    s.add_flag("--realtime", o.realtime,
               "run the haptic loop and the physics on their own threads in real\n"
               "time (paced at 1 kHz and the physics rate) instead of lockstep, and\n"
               "report the haptic period p50/p99/max and overruns");
    s.add_option("--record", o.record,
                 "write every haptic tick (at the scene's [record] rate_hz) to this CSV,\n"
                 "with a JSON sidecar beside it (docs/recording.md); 'op-haptics-cli\n"
                 "replay FILE' re-runs it. Default: the scene's [record] csv")
        ->type_name("FILE.csv");
    s.add_option("--tool", o.tool,
                 "what the user holds: sphere (the 3-DOF proxy), capsule (a 30 mm stylus) or a tool FILE.toml "
                 "(docs/tools.md); default the scene's [tool]")
        ->type_name("sphere|capsule|FILE");
    s.add_flag("--json", o.json, "one JSON object on stdout, the text on stderr (fields below)");
}

// ---- what to run: the scene and the settings ------------------------------------------------

struct SimulatePlan {
    haptics::HapticScene scene;
    std::string trajectory;  ///< "" = no haptic loop
    bool haptic = false;
    CouplingDesc coupling;
    haptics::ToolDesc tool;
    PressPlan press;
    std::string record_path;  ///< "" = no tick log
    std::string device_kind;  ///< for the log's sidecar
};

CouplingDesc coupling_of(const SimulateOptions& o, const haptics::HapticScene& scene, bool haptic) {
    CouplingDesc coupling = scene.coupling;
    if (haptic && coupling.kind == CouplingDesc::Kind::None) coupling.kind = CouplingDesc::Kind::HapticConstraint;
    if (o.coupling) coupling.kind = parse_coupling(*o.coupling);
    if (o.k_f) coupling.k_f_N_per_m = static_cast<double>(*o.k_f);
    if (o.k_c) coupling.k_c = *o.k_c;
    return coupling;
}

SimulatePlan plan_run(const SimulateOptions& o) {
    SimulatePlan p;
    p.scene = haptics::find_haptic_scene(o.scene);
    p.trajectory = o.trajectory.value_or(p.scene.device.trajectory);
    p.haptic = !p.trajectory.empty() || !p.scene.device.none();
    if (p.haptic && p.trajectory.empty())
        throw UsageError("the scene's device '" + p.scene.device.kind +
                         "' needs a window or hardware; give --trajectory press|FILE to run it headless");
    p.coupling = coupling_of(o, p.scene, p.haptic);
    try {
        p.tool = o.tool ? haptics::resolve_tool(*o.tool) : p.scene.tool;
    } catch (const SceneError& e) {
        throw UsageError(std::string("--tool: ") + e.what());
    }
    if (const std::string e = haptics::tool_coupling_problem(p.tool, p.coupling); !e.empty()) throw UsageError(e);
    p.press.depth_m = 1e-3 * static_cast<double>(o.depth_mm);
    p.record_path = o.record.value_or(p.scene.record.csv_path);
    if (!p.record_path.empty() && !p.haptic)
        throw UsageError("--record '" + p.record_path + "': a tick log needs the haptic loop: give --trajectory press|FILE");
    p.device_kind = o.device.value_or(p.scene.device.none() ? "trajectory" : p.scene.device.kind);
    return p;
}

// ---- the device -----------------------------------------------------------------------------

// --device, else the kind the scene names, else the trajectory played exactly
std::unique_ptr<haptics::Device> build_device(const SimulatePlan& p, const Trajectory& path) {
    return make_device(p.device_kind, path, p.scene.device);
}

haptics::SessionSettings session_settings(const SimulatePlan& p) {
    haptics::SessionSettings ss;
    ss.coupling = p.coupling;
    ss.tool = p.tool;
    ss.haptic_rate_hz = p.scene.device.haptic_rate_hz;
    ss.publish_normals = false;  // headless: nothing draws them (force shading still blends them)
    return ss;
}

haptics::RunMetrics measure(const std::vector<haptics::TickRecord>& ticks, const SimulatePlan& p) {
    return haptics::measure_run(ticks, Vec3::UnitY(), p.tool.pop_through_radius_m(p.coupling.proxy_radius_m), press_hold_start(p.press),
                                press_hold_end(p.press));
}

// ---- the tick log ---------------------------------------------------------------------------

// A writer for the plan's log, or none; opened before the run, so an unwritable path fails
// before the first tick
std::unique_ptr<haptics::TickLogWriter> open_tick_log(const SimulatePlan& p, const World& world,
                                                      const haptics::SessionSettings& ss,
                                                      const haptics::DeviceSample& first,
                                                      const haptics::DeviceCapabilities& device, bool lockstep) {
    if (p.record_path.empty()) return nullptr;
    haptics::TickLogMeta meta = haptics::tick_log_meta_of(ss, first, device);
    meta.scene = p.scene.source_path;
    meta.scene_hash = haptics::file_hash(p.scene.source_path);
    haptics::record_solvers(meta, world);  // the command line's overrides included
    meta.device = p.device_kind;
    meta.mode = lockstep ? "lockstep" : "realtime";
    meta.rate_hz = std::min(p.scene.record.rate_hz, ss.haptic_rate_hz);
    // lockstep waits for the writer rather than lose a row; a real-time loop never waits
    return std::make_unique<haptics::TickLogWriter>(p.record_path, meta, lockstep);
}

struct RecordFigures {
    bool written = false;
    haptics::TickLogSummary summary;
};

RecordFigures close_tick_log(std::unique_ptr<haptics::TickLogWriter>& log) {
    RecordFigures r;
    if (!log) return r;
    r.summary = log->close();
    r.written = true;
    return r;
}

void print_record_line(std::FILE* out, const RecordFigures& r) {
    if (!r.written) return;
    std::fprintf(out, "tick log %s: %llu rows, %llu ticks dropped (ring full); sidecar %s\n", r.summary.csv_path.c_str(),
                 static_cast<unsigned long long>(r.summary.rows),
                 static_cast<unsigned long long>(r.summary.dropped_ticks), r.summary.sidecar_path.c_str());
}

void add_record_json(Json& j, const RecordFigures& r) {
    if (!r.written) return;
    j["record_path"] = r.summary.csv_path;
    j["record_rows"] = r.summary.rows;
    j["record_dropped_ticks"] = r.summary.dropped_ticks;
}

// ---- the runs -------------------------------------------------------------------------------

struct RunFigures {
    long long steps = 0;
    long long asleep = 0;             ///< object-steps skipped asleep
    std::vector<double> deform_us, blend_us, tick_us;
    haptics::RunMetrics metrics;
    long long guard_restores = 0;     ///< physics steps the session's guard undid (diverged)
    double max_disp = 0.0;            ///< largest displacement from rest over the run (m)
    RecordFigures record;
};

// No device: steps and blends, each timed.
RunFigures run_offline(World& world, long long steps) {
    using clock = std::chrono::steady_clock;
    RunFigures f;
    f.steps = steps;
    f.deform_us.reserve(static_cast<std::size_t>(steps));
    f.blend_us.reserve(static_cast<std::size_t>(steps));
    for (long long s = 0; s < steps; ++s) {
        const auto t0 = clock::now();
        f.asleep += step_world(world).asleep;
        const auto t1 = clock::now();
        blend_world(world);
        const auto t2 = clock::now();
        f.deform_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
        f.blend_us.push_back(std::chrono::duration<double, std::micro>(t2 - t1).count());
        for (const WorldObject& o : world.objects) f.max_disp = std::max(f.max_disp, max_displacement(o.model, o.state));
    }
    return f;
}

// The haptic loop in lockstep: --steps physics steps, or the trajectory and 0.2 s more.
RunFigures run_lockstep(World& world, haptics::Device& device, const SimulatePlan& p, const Trajectory& path,
                        std::optional<long long> steps) {
    haptics::HapticSession session(world, device, session_settings(p));
    auto log = open_tick_log(p, world, session.settings(), session.first_reading(), device.capabilities(), true);
    session.set_tick_sink(log.get());
    const double dt = world.objects.front().model.solver.dt_s;
    const double seconds = steps ? static_cast<double>(*steps) * dt : path.time_s.back() + 0.2;
    std::vector<haptics::TickRecord> ticks;
    std::vector<haptics::PhysicsStepReport> reports;
    RunFigures f;
    // one physics step's worth of ticks at a time, so the largest displacement over the run
    // is seen, not only the one at its end
    const long chunks = std::max(1L, std::lround(seconds / dt));
    ticks.reserve(static_cast<std::size_t>(std::ceil(seconds * session.settings().haptic_rate_hz)) + 8);
    reports.reserve(static_cast<std::size_t>(chunks) + 8);
    for (long c = 0; c < chunks; ++c) {
        session.run_lockstep(dt, &ticks, &reports);
        for (const WorldObject& o : world.objects) f.max_disp = std::max(f.max_disp, max_displacement(o.model, o.state));
    }
    f.steps = static_cast<long long>(reports.size());
    for (const auto& r : reports) {
        f.deform_us.push_back(r.deform_us);
        f.blend_us.push_back(r.blend_us + r.refit_us);
        f.asleep += r.world.asleep;
        f.guard_restores += r.restored ? 1 : 0;
    }
    for (const auto& t : ticks) f.tick_us.push_back(t.compute_us);
    f.metrics = measure(ticks, p);
    session.set_tick_sink(nullptr);
    f.record = close_tick_log(log);
    return f;
}

struct RealtimeFigures {
    haptics::RealtimeResult realtime;
    long haptic_ticks = 0, physics_steps = 0;
    haptics::TimingStats haptic, physics;
    std::vector<double> tick_us;      ///< compute time of each recorded tick
    haptics::RunMetrics metrics;
    RecordFigures record;
};

// The haptic and physics threads in real time, for the trajectory and 0.2 s more.
RealtimeFigures run_realtime(World& world, haptics::Device& device, const SimulatePlan& p, const Trajectory& path) {
    const haptics::SessionSettings ss = session_settings(p);
    haptics::ThreadedSession rt(world, device, ss);
    const double run_s = path.time_s.back() + 0.2;
    rt.record_ticks(static_cast<std::size_t>(std::ceil(1.5 * run_s * ss.haptic_rate_hz)) + 64);
    auto log = open_tick_log(p, world, ss, rt.first_reading(), device.capabilities(), false);  // before start(): world is still ours
    rt.set_tick_sink(log.get());
    rt.start();
    std::this_thread::sleep_for(std::chrono::duration<double>(run_s));
    rt.stop();
    RealtimeFigures f;
    f.record = close_tick_log(log);
    const std::vector<haptics::TickRecord> recorded = rt.recorded_ticks();
    for (const auto& r : recorded) f.tick_us.push_back(r.compute_us);
    f.metrics = measure(recorded, p);  // the device's clock starts at the first tick: the press's phases are on it
    f.realtime = rt.realtime();
    f.haptic_ticks = rt.haptic_ticks();
    f.physics_steps = rt.physics_steps();
    f.haptic = rt.haptic_stats();
    f.physics = rt.physics_stats();
    return f;
}

// ---- the report -----------------------------------------------------------------------------

struct Totals {
    int particles = 0, vertices = 0;
    double max_disp = 0.0;
    bool finite = true;
};

Totals totals_of(const World& world) {
    Totals t;
    for (const WorldObject& o : world.objects) {
        t.particles += o.model.num_particles();
        t.vertices += o.model.num_vertices();
        t.max_disp = std::max(t.max_disp, max_displacement(o.model, o.state));
        t.finite = t.finite && all_finite(o.state);
        for (const Vec3& v : o.surface.positions_m) t.finite = t.finite && v.allFinite();
    }
    return t;
}

unsigned long long u(std::uint64_t v) { return static_cast<unsigned long long>(v); }

// The SPIDAR-G6 chain's figures, a line for people.
void print_spidar_line(std::FILE* out, const haptics::SpidarDevice& spidar) {
    const haptics::SpidarDiagnostics& d = spidar.diagnostics();
    std::fprintf(out,
                 "SPIDAR-G6 %s (%s): %llu ticks, tick p50 %.2f us, p99 %.2f us; max pose error %.3g m, %.3g rad; "
                 "max wrench error %.3g N, %.3g N m; infeasible %llu, pose not converged %llu, lost replies %llu; "
                 "exchange p50 %.2f us, p99 %.2f us\n",
                 spidar.frame().name.c_str(), spidar.io().describe().c_str(), u(d.ticks),
                 spidar.tick_times().quantile(0.5), spidar.tick_times().quantile(0.99), d.max_pose_error_m,
                 d.max_pose_error_rad, d.max_force_error_N, d.max_torque_error_Nm, u(d.infeasible),
                 u(d.pose_not_converged), u(d.dropped_reads), spidar.exchange_times().quantile(0.5),
                 spidar.exchange_times().quantile(0.99));
}

// The same figures as JSON fields of `j`.
void add_spidar_json(Json& j, const haptics::SpidarDevice& spidar) {
    const haptics::SpidarDiagnostics& d = spidar.diagnostics();
    j["spidar_frame"] = spidar.frame().name;
    j["spidar_pose_error_m"] = json_number(d.max_pose_error_m);
    j["spidar_pose_error_rad"] = json_number(d.max_pose_error_rad);
    j["spidar_wrench_error_N"] = json_number(d.max_force_error_N);
    j["spidar_torque_error_Nm"] = json_number(d.max_torque_error_Nm);
    j["spidar_tick_p50_us"] = json_number(spidar.tick_times().quantile(0.5));
    j["spidar_tick_p99_us"] = json_number(spidar.tick_times().quantile(0.99));
    j["spidar_exchange_p50_us"] = json_number(spidar.exchange_times().quantile(0.5));
    j["spidar_exchange_p99_us"] = json_number(spidar.exchange_times().quantile(0.99));
    j["spidar_infeasible_ticks"] = d.infeasible;
    j["spidar_pose_not_converged"] = d.pose_not_converged;
    j["spidar_pose_non_finite"] = d.pose_non_finite;
    j["spidar_nan_guard_events"] = d.nan_guard_events;
    j["spidar_force_clamped_ticks"] = d.force_clamped_ticks;
    j["spidar_rate_limited_ticks"] = d.rate_limited_ticks;
    j["spidar_slack_events"] = d.slack_events;
    j["spidar_dropped_replies"] = d.dropped_replies;
    j["spidar_resyncs"] = d.resyncs;
    j["spidar_reconnects"] = d.reconnects;
    j["spidar_needs_calibration"] = d.needs_calibration;
}

// One line on stderr when the device's safety acted or the hardware misbehaved during the run.
void warn_spidar_events(const haptics::SpidarDevice& spidar) {
    const haptics::SpidarDiagnostics& d = spidar.diagnostics();
    if (!haptics::any_safety_event(d)) return;
    std::fprintf(stderr,
                 "op-haptics-cli simulate: warning: SPIDAR-G6 safety events: NaN guard %llu, force clamped %llu "
                 "ticks, rate limited %llu ticks, slack strings %llu, pose not finite %llu, lost replies %llu, "
                 "resyncs %llu, reconnects %llu%s\n",
                 u(d.nan_guard_events), u(d.force_clamped_ticks), u(d.rate_limited_ticks), u(d.slack_events),
                 u(d.pose_non_finite), u(d.dropped_replies), u(d.resyncs), u(d.reconnects),
                 d.needs_calibration ? "; the hardware reconnected: forces are off until it is recalibrated" : "");
}

// The haptic figures every run with a device reports, as JSON fields of `j`.
void add_haptic_json(Json& j, const CouplingDesc& c, const std::vector<double>& tick_us, const haptics::RunMetrics& m) {
    j["coupling"] = to_string(c.kind);
    j["haptic_tick_p50_us"] = json_number(haptics::percentile(tick_us, 0.5));
    j["haptic_tick_p99_us"] = json_number(haptics::percentile(tick_us, 0.99));
    j["max_force_N"] = json_number(m.max_force_N);
    j["max_penetration_m"] = json_number(m.max_penetration_m);
    j["pop_through"] = m.pop_through;
    j["rejected_readings"] = m.rejected_readings;  // device readings refused in the tick (held)
    j["nonfinite_readings"] = m.nonfinite_readings;
    j["final_force_N"] = json_number(m.final_force_N);
    j["max_torque_Nm"] = json_number(m.max_torque_Nm);
}

void print_report(std::FILE* out, const SimulatePlan& p, const World& world, const RunFigures& f) {
    const double dt = world.objects.front().model.solver.dt_s;
    const double d_med = haptics::percentile(f.deform_us, 0.5), b_med = haptics::percentile(f.blend_us, 0.5);
    std::fprintf(out, "scene %s: %s\n", p.scene.name.c_str(), p.scene.description.c_str());
    std::fprintf(out, "steps %lld of %.4g s (%.4g s simulated)\n", f.steps, dt, static_cast<double>(f.steps) * dt);
    std::fprintf(out, "median per step: Deform %.2f us, Blend %.2f us%s, total %.2f us\n", d_med, b_med,
                 world.needs_surface ? "" : " (skipped)", d_med + b_med);
    if (world.sleep.enabled) std::fprintf(out, "object-steps skipped asleep: %lld\n", f.asleep);
    if (p.haptic) {
        const CouplingDesc& c = p.coupling;
        const std::string k_c = c.kind == CouplingDesc::Kind::HapticConstraint ? ", k_c " + std::to_string(c.k_c) : "";
        std::fprintf(out,
                     "haptic (%s coupling, k_f %.4g N/m%s): tick p50 %.2f us, p99 %.2f us; max force %.4g N, "
                     "max penetration %.3g m, pop-through %d\n",
                     to_string(c.kind), c.k_f_N_per_m, k_c.c_str(), haptics::percentile(f.tick_us, 0.5),
                     haptics::percentile(f.tick_us, 0.99), f.metrics.max_force_N, f.metrics.max_penetration_m,
                     f.metrics.pop_through);
    }
}

void print_totals(std::FILE* out, const Totals& t) {
    std::fprintf(out, "particles %d, vertices %d, max displacement from rest over the run %.6g m, finite %s\n", t.particles,
                 t.vertices, t.max_disp, t.finite ? "yes" : "NO");
}

Json report_json(const SimulatePlan& p, const World& world, const RunFigures& f, const Totals& t) {
    Json j;
    j["scene"] = p.scene.name;
    j["steps"] = f.steps;
    j["dt_s"] = json_number(world.objects.front().model.solver.dt_s);
    j["particles"] = t.particles;
    j["vertices"] = t.vertices;
    j["deform_us"] = json_number(haptics::percentile(f.deform_us, 0.5));
    j["blend_us"] = json_number(haptics::percentile(f.blend_us, 0.5));
    j["max_displacement_m"] = json_number(t.max_disp);
    j["finite"] = t.finite;
    j["asleep_steps"] = f.asleep;
    j["guard_restores"] = f.guard_restores;
    if (p.haptic) add_haptic_json(j, p.coupling, f.tick_us, f.metrics);
    return j;
}

void print_realtime_report(std::FILE* out, const SimulatePlan& p, const RealtimeFigures& f) {
    const haptics::TimingStats& h = f.haptic;
    std::fprintf(out, "haptic loop: %ld ticks, period p50 %.1f us, p99 %.1f us, max %.1f us, overruns %llu; "
                      "compute p99 %.2f us\n",
                 f.haptic_ticks, 1e6 * h.period_p50_s, 1e6 * h.period_p99_s, 1e6 * h.period_max_s, u(h.overruns),
                 1e6 * h.compute_p99_s);
    std::fprintf(out, "physics loop: %ld steps, period p50 %.1f us, p99 %.1f us; compute p50 %.1f us\n",
                 f.physics_steps, 1e6 * f.physics.period_p50_s, 1e6 * f.physics.period_p99_s,
                 1e6 * f.physics.compute_p50_s);
    std::fprintf(out, "haptic (%s coupling): max force %.4g N, max penetration %.3g m, pop-through %d\n",
                 to_string(p.coupling.kind), f.metrics.max_force_N, f.metrics.max_penetration_m, f.metrics.pop_through);
}

Json realtime_json(const SimulatePlan& p, const RealtimeFigures& f) {
    Json j;
    j["scene"] = p.scene.name;
    j["haptic_ticks"] = f.haptic_ticks;
    j["physics_steps"] = f.physics_steps;
    j["haptic_period_mean_us"] = json_number(1e6 * f.haptic.period_mean_s);
    j["haptic_period_p50_us"] = json_number(1e6 * f.haptic.period_p50_s);
    j["haptic_period_p99_us"] = json_number(1e6 * f.haptic.period_p99_s);
    j["haptic_period_max_us"] = json_number(1e6 * f.haptic.period_max_s);
    j["overruns"] = f.haptic.overruns;
    j["realtime_granted"] = f.realtime.granted;
    add_haptic_json(j, p.coupling, f.tick_us, f.metrics);
    return j;
}

// ---- the command ----------------------------------------------------------------------------

int realtime_command(const SimulateOptions& o, const SimulatePlan& p, World& world, haptics::Device& device,
                     const Trajectory& path) {
    std::FILE* text = o.json ? stderr : stdout;
    const auto* spidar = dynamic_cast<const haptics::SpidarDevice*>(&device);
    const RealtimeFigures f = run_realtime(world, device, p, path);
    std::fprintf(text, "real time: %s\n", f.realtime.message.c_str());
    if (!f.realtime.granted)
        std::fprintf(stderr, "op-haptics-cli simulate: warning: the haptic (device) thread ran without real-time "
                             "scheduling: %s\n", f.realtime.message.c_str());
    if (spidar) print_spidar_line(text, *spidar);
    print_realtime_report(text, p, f);
    print_record_line(text, f.record);
    if (o.json) {
        Json j = realtime_json(p, f);
        add_record_json(j, f.record);
        if (spidar) add_spidar_json(j, *spidar);
        print_json(j);
    }
    if (spidar) warn_spidar_events(*spidar);
    return all_finite(world.objects.front().state) ? 0 : 1;
}

int run_simulate(const SimulateOptions& o) {
    const SimulatePlan p = plan_run(o);
    World world = haptics::make_haptic_world(p.scene, p.haptic || !o.no_blend);
    std::unique_ptr<haptics::Device> device;
    RunFigures f;
    if (!p.haptic) {
        f = run_offline(world, o.steps.value_or(1000));
    } else {
        const Trajectory path = resolve_trajectory(p.trajectory, world.objects.front().model, p.press);
        device = build_device(p, path);
        if (o.realtime) return realtime_command(o, p, world, *device, path);
        f = run_lockstep(world, *device, p, path, o.steps);
    }
    const auto* spidar = dynamic_cast<const haptics::SpidarDevice*>(device.get());
    Totals t = totals_of(world);
    t.max_disp = std::max(t.max_disp, f.max_disp);
    std::FILE* text = o.json ? stderr : stdout;
    print_report(text, p, world, f);
    if (spidar) print_spidar_line(text, *spidar);
    print_totals(text, t);
    print_record_line(text, f.record);
    if (o.json) {
        Json j = report_json(p, world, f, t);
        add_record_json(j, f.record);
        if (spidar) add_spidar_json(j, *spidar);
        print_json(j);
    }
    if (spidar) warn_spidar_events(*spidar);
    return t.finite ? 0 : 1;
}

}  // namespace

void add_simulate(CLI::App& app, int& status) {
    auto o = std::make_shared<SimulateOptions>();
    CLI::App* s = app.add_subcommand("simulate", "step a scene with no device and report timing and state");
    add_options(*s, *o);
    s->footer(kSimulateAbout);
    s->callback([o, &status] { status = run_simulate(*o); });
}

}  // namespace oph::cli
