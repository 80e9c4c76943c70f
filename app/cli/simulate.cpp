// `simulate`: steps a scene headless and reports per-phase timing and the final state; with
// a trajectory it runs the haptic loop (lockstep: 1 kHz ticks, a physics step every
// 1 / physics rate) and reports the haptic figures too.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "app/cli/args.hpp"
#include "app/cli/commands.hpp"
#include "app/cli/haptic_run.hpp"
#include "haptics/devices/registry/device_registry.hpp"
#include "haptics/session/metrics.hpp"
#include "haptics/session/session.hpp"
#include "haptics/devices/spidar/spidar_device.hpp"
#include "haptics/session/threaded_session.hpp"
#include <thread>

namespace oph::cli {
namespace {

double percentile(std::vector<double> v, double p) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    const std::size_t k = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5);
    return v[std::min(k, v.size() - 1)];
}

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

// The SPIDAR-G6 chain's figures: a line for people, a JSON fragment (",\"key\":value...").
void print_spidar_line(const haptics::SpidarDevice& spidar) {
    const haptics::SpidarDiagnostics& d = spidar.diagnostics();
    std::printf("SPIDAR-G6 %s (%s): %llu ticks, tick p50 %.2f us, p99 %.2f us; max pose error %.3g m, %.3g rad; "
                "max wrench error %.3g N, %.3g N m; infeasible %llu, pose not converged %llu, lost replies %llu; "
                "exchange p50 %.2f us, p99 %.2f us\n",
                spidar.frame().name.c_str(), spidar.io().describe().c_str(), static_cast<unsigned long long>(d.ticks),
                spidar.tick_times().quantile(0.5), spidar.tick_times().quantile(0.99), d.max_pose_error_m,
                d.max_pose_error_rad, d.max_force_error_N, d.max_torque_error_Nm,
                static_cast<unsigned long long>(d.infeasible), static_cast<unsigned long long>(d.pose_not_converged),
                static_cast<unsigned long long>(d.dropped_reads), spidar.exchange_times().quantile(0.5),
                spidar.exchange_times().quantile(0.99));
}

std::string spidar_json(const haptics::SpidarDevice& spidar) {
    const haptics::SpidarDiagnostics& d = spidar.diagnostics();
    auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
    char buf[1280];
    std::snprintf(buf, sizeof buf,
                  ",\"spidar_frame\":\"%s\",\"spidar_pose_error_m\":%.9g,\"spidar_pose_error_rad\":%.9g,"
                  "\"spidar_wrench_error_N\":%.9g,\"spidar_torque_error_Nm\":%.9g,\"spidar_tick_p50_us\":%.4f,"
                  "\"spidar_tick_p99_us\":%.4f,\"spidar_exchange_p50_us\":%.4f,\"spidar_exchange_p99_us\":%.4f,"
                  "\"spidar_infeasible_ticks\":%llu,\"spidar_pose_not_converged\":%llu,"
                  "\"spidar_pose_non_finite\":%llu,\"spidar_nan_guard_events\":%llu,"
                  "\"spidar_force_clamped_ticks\":%llu,\"spidar_rate_limited_ticks\":%llu,"
                  "\"spidar_slack_events\":%llu,\"spidar_dropped_replies\":%llu,\"spidar_resyncs\":%llu,"
                  "\"spidar_reconnects\":%llu,\"spidar_needs_calibration\":%s",
                  spidar.frame().name.c_str(), d.max_pose_error_m, d.max_pose_error_rad, d.max_force_error_N,
                  d.max_torque_error_Nm, spidar.tick_times().quantile(0.5), spidar.tick_times().quantile(0.99),
                  spidar.exchange_times().quantile(0.5), spidar.exchange_times().quantile(0.99), u(d.infeasible),
                  u(d.pose_not_converged), u(d.pose_non_finite), u(d.nan_guard_events), u(d.force_clamped_ticks),
                  u(d.rate_limited_ticks), u(d.slack_events), u(d.dropped_replies), u(d.resyncs), u(d.reconnects),
                  d.needs_calibration ? "true" : "false");
    return buf;
}

// One line on stderr when the device's safety acted or the hardware misbehaved during the run.
void warn_spidar_events(const haptics::SpidarDevice& spidar) {
    const haptics::SpidarDiagnostics& d = spidar.diagnostics();
    if (!haptics::any_safety_event(d)) return;
    auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
    std::fprintf(stderr,
                 "op-haptics-cli simulate: warning: SPIDAR-G6 safety events: NaN guard %llu, force clamped %llu "
                 "ticks, rate limited %llu ticks, slack strings %llu, pose not finite %llu, lost replies %llu, "
                 "resyncs %llu, reconnects %llu%s\n",
                 u(d.nan_guard_events), u(d.force_clamped_ticks), u(d.rate_limited_ticks), u(d.slack_events),
                 u(d.pose_non_finite), u(d.dropped_replies), u(d.resyncs), u(d.reconnects),
                 d.needs_calibration ? "; the hardware reconnected: forces are off until it is recalibrated" : "");
}

}  // namespace

void print_simulate_help() {
    std::printf(
        "usage: op-haptics-cli simulate [--scene NAME|FILE] [--steps N] [--no-blend] [--json]\n"
        "                               [--trajectory press|FILE.csv]\n"
        "                               [--device trajectory|hand|spidar-sim|spidar]\n"
        "                               [--coupling force|constraint|xpbd] [--k-f N_PER_M] [--k-c K]\n"
        "                               [--depth-mm D] [--realtime]\n"
        "\n"
        "Steps the scene's objects and prints the median time per step of each phase (Deform:\n"
        "the OP step of method.md section 1; Blend: skinning the surface, section 2), then the\n"
        "particle and vertex counts, the largest particle displacement from rest (m) and\n"
        "whether every value stayed finite.\n"
        "\n"
        "With a trajectory (or a scene whose [device] names one) the haptic loop runs too,\n"
        "in lockstep: ticks at the haptic rate (1 kHz), a physics step every 1/physics rate.\n"
        "\n"
        "  --scene S        a shipped scene (bunny, the default; paper-box; bunny-soft;\n"
        "                   box-drop; bar-sag: see assets/scenes/) or a scene file (.toml)\n"
        "  --steps N        physics steps to run (default 1000, or the trajectory's length)\n"
        "  --no-blend       skip blending when no device touches the surface\n"
        "  --trajectory T   'press' (down over the object's top, hold, release) or a CSV of\n"
        "                   time_s,x_m,y_m,z_m rows\n"
        "  --device D       trajectory (played exactly, default), hand (a simulated hand\n"
        "                   holding the grip follows it and yields to the force), spidar-sim\n"
        "                   (that hand holds the grip of a simulated SPIDAR-G6: counts, pose,\n"
        "                   tensions and volts every tick; the frame is the scene's\n"
        "                   device.frame, default X5) or spidar (the real one on device.port)\n"
        "  --coupling C     force (the paper's baseline), constraint (the paper's haptic\n"
        "                   constraint, the default) or xpbd\n"
        "  --k-f K          virtual-coupling spring k_f (N/m, default the scene's or 300)\n"
        "  --k-c K          haptic-constraint stiffness k_c in [0, 1] (default 0.225)\n"
        "  --depth-mm D     press depth below the top (default 5 mm)\n"
        "  --realtime       run the haptic loop and the physics on their own threads in real\n"
        "                   time (paced at 1 kHz and the physics rate) instead of lockstep, and\n"
        "                   report the haptic period p50/p99/max and overruns\n"
        "  --json           one JSON object on the last line: scene, steps, dt_s, particles,\n"
        "                   vertices, deform_us, blend_us (medians per step, us),\n"
        "                   max_displacement_m, finite, asleep_steps; with a device also\n"
        "                   coupling, haptic_tick_p50_us, haptic_tick_p99_us, max_force_N,\n"
        "                   max_penetration_m, pop_through; with spidar-sim also spidar_frame,\n"
        "                   spidar_pose_error_m and _rad (max over the run, solved pose\n"
        "                   against the simulated grip), spidar_wrench_error_N and\n"
        "                   spidar_torque_error_Nm (max realised-wrench error),\n"
        "                   spidar_tick_p50_us, spidar_tick_p99_us (pose + tensions),\n"
        "                   spidar_exchange_p50_us, spidar_exchange_p99_us (the hardware\n"
        "                   exchange alone), spidar_infeasible_ticks, spidar_pose_not_converged,\n"
        "                   and the safety counters spidar_pose_non_finite,\n"
        "                   spidar_nan_guard_events, spidar_force_clamped_ticks,\n"
        "                   spidar_rate_limited_ticks, spidar_slack_events,\n"
        "                   spidar_dropped_replies, spidar_resyncs, spidar_reconnects,\n"
        "                   spidar_needs_calibration (any event is also a warning on stderr)\n"
        "\n"
        "Exit status: 0 on success, 1 when the scene cannot be built or a value became\n"
        "non-finite, 2 on a usage error.\n");
}

int run_simulate(int argc, char** argv, int first) {
    if (wants_help(argc, argv, first)) {
        print_simulate_help();
        return 0;
    }
    const Args args(argc, argv, first,
                    {"scene", "steps", "trajectory", "device", "coupling", "k-f", "k-c", "depth-mm"},
                    {"json", "no-blend", "realtime"});
    haptics::HapticScene scene = haptics::find_haptic_scene(args.str("scene", "bunny"));
    std::string trajectory = args.str("trajectory", scene.device.trajectory);
    const bool haptic = !trajectory.empty() || !scene.device.none();
    if (haptic && trajectory.empty())
        throw UsageError("the scene's device '" + scene.device.kind +
                         "' needs a window or hardware; give --trajectory press|FILE to run it headless");
    CouplingDesc coupling = scene.coupling;
    if (haptic && coupling.kind == CouplingDesc::Kind::None) coupling.kind = CouplingDesc::Kind::HapticConstraint;
    if (args.has("coupling")) coupling.kind = parse_coupling(args.str("coupling", ""));
    if (args.has("k-f")) coupling.k_f_N_per_m = static_cast<double>(args.integer("k-f", 300, 1, 100000));
    if (args.has("k-c")) {
        const std::string v = args.str("k-c", "");
        char* end = nullptr;
        coupling.k_c = std::strtod(v.c_str(), &end);
        if (end == v.c_str() || *end || !(coupling.k_c >= 0.0 && coupling.k_c <= 1.0))
            throw UsageError("--k-c = '" + v + "': expected a number in [0, 1]");
    }
    PressPlan plan;
    plan.depth_m = 1e-3 * static_cast<double>(args.integer("depth-mm", 5, 0, 200));

    World world = make_world(scene, haptic || !args.flag("no-blend"));
    const double dt = world.objects.front().model.solver.dt_s;
    std::vector<double> deform_us, blend_us, tick_us;
    long long asleep = 0;
    long long steps = 0;
    haptics::RunMetrics metrics;
    std::unique_ptr<haptics::Device> device;
    const haptics::SpidarDevice* spidar = nullptr;
    if (!haptic) {
        steps = args.integer("steps", 1000, 1, 10000000);
        deform_us.resize(static_cast<std::size_t>(steps));
        blend_us.resize(static_cast<std::size_t>(steps));
        using clock = std::chrono::steady_clock;
        for (long long s = 0; s < steps; ++s) {
            const auto t0 = clock::now();
            asleep += step_world(world).asleep;
            const auto t1 = clock::now();
            blend_world(world);
            const auto t2 = clock::now();
            deform_us[static_cast<std::size_t>(s)] = std::chrono::duration<double, std::micro>(t1 - t0).count();
            blend_us[static_cast<std::size_t>(s)] = std::chrono::duration<double, std::micro>(t2 - t1).count();
        }
    } else {
        const Trajectory path = resolve_trajectory(trajectory, world.objects.front().model, plan);
        device = make_device(args.str("device", scene.device.none() ? "trajectory" : scene.device.kind), path,
                             scene.device);
        spidar = dynamic_cast<const haptics::SpidarDevice*>(device.get());
        haptics::SessionSettings ss;
        ss.coupling = coupling;
        ss.haptic_rate_hz = scene.device.haptic_rate_hz;
        if (args.flag("realtime")) {
            haptics::ThreadedSession rt(world, *device, ss);
            const double run_s = path.time_s.back() + 0.2;
            rt.record_ticks(static_cast<std::size_t>(std::ceil(1.5 * run_s * ss.haptic_rate_hz)) + 64);
            rt.start();
            std::this_thread::sleep_for(std::chrono::duration<double>(run_s));
            rt.stop();
            const std::vector<haptics::TickRecord> recorded = rt.recorded_ticks();
            std::vector<double> compute_us;
            compute_us.reserve(recorded.size());
            for (const auto& r : recorded) compute_us.push_back(r.compute_us);
            // the device's clock starts at the first tick, so the press's phases are on it
            metrics = haptics::measure_run(recorded, Vec3::UnitY(), coupling.proxy_radius_m, press_hold_start(plan),
                                           press_hold_end(plan));
            const haptics::TimingStats h = rt.haptic_stats(), p = rt.physics_stats();
            std::printf("real time: %s\n", rt.realtime().message.c_str());
            if (!rt.realtime().granted)
                std::fprintf(stderr, "op-haptics-cli simulate: warning: the haptic (device) thread ran without real-time "
                                     "scheduling: %s\n", rt.realtime().message.c_str());
            if (spidar) print_spidar_line(*spidar);
            std::printf("haptic loop: %ld ticks, period p50 %.1f us, p99 %.1f us, max %.1f us, overruns %llu; "
                        "compute p99 %.2f us\n",
                        rt.haptic_ticks(), 1e6 * h.period_p50_s, 1e6 * h.period_p99_s, 1e6 * h.period_max_s,
                        static_cast<unsigned long long>(h.overruns), 1e6 * h.compute_p99_s);
            std::printf("physics loop: %ld steps, period p50 %.1f us, p99 %.1f us; compute p50 %.1f us\n",
                        rt.physics_steps(), 1e6 * p.period_p50_s, 1e6 * p.period_p99_s, 1e6 * p.compute_p50_s);
            std::printf("haptic (%s coupling): max force %.4g N, max penetration %.3g m, pop-through %d\n",
                        to_string(coupling.kind), metrics.max_force_N, metrics.max_penetration_m, metrics.pop_through);
            if (args.flag("json"))
                std::printf("{\"scene\":\"%s\",\"haptic_ticks\":%ld,\"physics_steps\":%ld,\"haptic_period_mean_us\":%.3f,"
                            "\"haptic_period_p50_us\":%.3f,\"haptic_period_p99_us\":%.3f,\"haptic_period_max_us\":%.3f,"
                            "\"overruns\":%llu,\"realtime_granted\":%s,\"coupling\":\"%s\",\"haptic_tick_p50_us\":%.4f,"
                            "\"haptic_tick_p99_us\":%.4f,\"max_force_N\":%.9g,\"max_penetration_m\":%.9g,"
                            "\"pop_through\":%d%s}\n",
                            scene.name.c_str(), rt.haptic_ticks(), rt.physics_steps(), 1e6 * h.period_mean_s,
                            1e6 * h.period_p50_s, 1e6 * h.period_p99_s, 1e6 * h.period_max_s,
                            static_cast<unsigned long long>(h.overruns), rt.realtime().granted ? "true" : "false",
                            to_string(coupling.kind), percentile(compute_us, 0.5), percentile(compute_us, 0.99),
                            metrics.max_force_N, metrics.max_penetration_m, metrics.pop_through,
                            spidar ? spidar_json(*spidar).c_str() : "");
            if (spidar) warn_spidar_events(*spidar);
            return all_finite(world.objects.front().state) ? 0 : 1;
        }
        haptics::HapticSession session(world, *device, ss);
        const double seconds = args.has("steps") ? static_cast<double>(args.integer("steps", 1, 1, 10000000)) * dt
                                                 : path.time_s.back() + 0.2;
        std::vector<haptics::TickRecord> ticks;
        std::vector<haptics::PhysicsStepReport> reports;
        session.run_lockstep(seconds, &ticks, &reports);
        steps = static_cast<long long>(reports.size());
        for (const auto& r : reports) {
            deform_us.push_back(r.deform_us);
            blend_us.push_back(r.blend_us + r.refit_us);
            asleep += r.world.asleep;
        }
        for (const auto& t : ticks) tick_us.push_back(t.compute_us);
        metrics = haptics::measure_run(ticks, Vec3::UnitY(), coupling.proxy_radius_m, press_hold_start(plan),
                                       press_hold_end(plan));
    }

    const Totals t = totals_of(world);
    const double d_med = percentile(deform_us, 0.5), b_med = percentile(blend_us, 0.5);
    std::printf("scene %s: %s\n", scene.name.c_str(), scene.description.c_str());
    std::printf("steps %lld of %.4g s (%.4g s simulated)\n", steps, dt, static_cast<double>(steps) * dt);
    std::printf("median per step: Deform %.2f us, Blend %.2f us%s, total %.2f us\n", d_med, b_med,
                world.needs_surface ? "" : " (skipped)", d_med + b_med);
    if (world.sleep.enabled) std::printf("object-steps skipped asleep: %lld\n", asleep);
    if (haptic)
        std::printf("haptic (%s coupling, k_f %.4g N/m%s): tick p50 %.2f us, p99 %.2f us; max force %.4g N, "
                    "max penetration %.3g m, pop-through %d\n",
                    to_string(coupling.kind), coupling.k_f_N_per_m,
                    coupling.kind == CouplingDesc::Kind::HapticConstraint ? (", k_c " + std::to_string(coupling.k_c)).c_str() : "",
                    percentile(tick_us, 0.5), percentile(tick_us, 0.99), metrics.max_force_N,
                    metrics.max_penetration_m, metrics.pop_through);
    if (spidar) print_spidar_line(*spidar);
    std::printf("particles %d, vertices %d, max displacement from rest %.6g m, finite %s\n", t.particles,
                t.vertices, t.max_disp, t.finite ? "yes" : "NO");
    if (args.flag("json")) {
        std::printf("{\"scene\":\"%s\",\"steps\":%lld,\"dt_s\":%.17g,\"particles\":%d,\"vertices\":%d,"
                    "\"deform_us\":%.4f,\"blend_us\":%.4f,\"max_displacement_m\":%.17g,\"finite\":%s,"
                    "\"asleep_steps\":%lld",
                    scene.name.c_str(), steps, dt, t.particles, t.vertices, d_med, b_med, t.max_disp,
                    t.finite ? "true" : "false", asleep);
        if (haptic)
            std::printf(",\"coupling\":\"%s\",\"haptic_tick_p50_us\":%.4f,\"haptic_tick_p99_us\":%.4f,"
                        "\"max_force_N\":%.9g,\"max_penetration_m\":%.9g,\"pop_through\":%d",
                        to_string(coupling.kind), percentile(tick_us, 0.5), percentile(tick_us, 0.99),
                        metrics.max_force_N, metrics.max_penetration_m, metrics.pop_through);
        if (spidar) std::printf("%s", spidar_json(*spidar).c_str());
        std::printf("}\n");
    }
    if (spidar) warn_spidar_events(*spidar);
    return t.finite ? 0 : 1;
}

}  // namespace oph::cli
