#include "app/experiment/paper_experiment.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "engine/blend.hpp"
#include "haptics/session/session.hpp"

namespace oph::haptics {

PressRun run_press(const haptics::HapticScene& scene, const PressSpec& spec, const PressObserver& after_step) {
    haptics::HapticScene s = scene;
    for (ObjectDesc& o : s.objects) o.solver.stiffness = spec.stiffness;
    World world = make_haptic_world(s, true);
    const Vec3 top = spec.press_point_m.value_or(top_of(world.objects.front().model));
    DeviceCapabilities caps;
    caps.name = "press";
    caps.max_force_N = 20.0;
    TrajectoryDevice device(make_press_trajectory(top, spec.depth_m, spec.timing), caps);
    SessionSettings ss;
    ss.passivity.enabled = false;  // the paper's baseline as the paper ran it: no passivity controller
    ss.physics_guard = false;      // and no physics guard
    ss.coupling = scene.coupling;
    ss.coupling.kind = spec.coupling;
    ss.coupling.k_f_N_per_m = spec.k_f_N_per_m;
    ss.coupling.k_c = spec.k_c;
    HapticSession session(world, device, ss);
    PressRun run;
    run.spec = spec;
    const PressTiming& t = spec.timing;
    run.hold_start_s = t.approach_s + t.press_s;
    run.hold_end_s = run.hold_start_s + t.hold_s;
    // one physics step's ticks at a time (the same ticks and steps as one call: the session
    // counts both), so the observer sees each step
    const long ticks = std::lround((run.hold_end_s + t.release_s + 0.2) * ss.haptic_rate_hz);
    const long per_step = session.ticks_per_step();
    run.records.reserve(static_cast<std::size_t>(ticks));
    run.steps.reserve(static_cast<std::size_t>(ticks / per_step + 1));
    for (long done = 0; done < ticks; done += per_step) {
        const long n = std::min(per_step, ticks - done);
        const std::size_t before = run.steps.size();
        session.run_lockstep(static_cast<double>(n) * session.tick_period_s(), &run.records, &run.steps);
        if (after_step && run.steps.size() > before) after_step(session.object(), run.records.back());
    }
    run.metrics = measure_run(run.records, Vec3::UnitY(), ss.coupling.proxy_radius_m, run.hold_start_s, run.hold_end_s);
    // the surface under the proxy: its rest height is the top (the proxy rests radius +
    // skin above it); average over the second half of the hold
    const double rest_proxy_y = top.y() + ss.coupling.proxy_radius_m;
    double sum = 0.0;
    int n = 0;
    for (const TickRecord& r : run.records)
        if (r.time_s >= 0.5 * (run.hold_start_s + run.hold_end_s) && r.time_s <= run.hold_end_s) {
            sum += rest_proxy_y - r.proxy_m.y();
            ++n;
        }
    run.surface_depth_m = n ? sum / n : 0.0;
    return run;
}

Equilibrium equilibrium_press(const haptics::HapticScene& scene, const PressSpec& spec, const EquilibriumSettings& es) {
    haptics::HapticScene s = scene;
    for (ObjectDesc& o : s.objects) o.solver.stiffness = spec.stiffness;
    World world = make_haptic_world(s, true);
    const Vec3 top = spec.press_point_m.value_or(top_of(world.objects.front().model));
    // the device comes down from above (so the proxy meets the surface from outside) and
    // is then held at the press depth
    Trajectory path;
    const double descend_s = 0.05;
    path.time_s = {0.0, descend_s};
    path.position_m = {top + Vec3(0.0, spec.timing.clearance_m, 0.0), top - Vec3(0.0, spec.depth_m, 0.0)};
    DeviceCapabilities caps;
    caps.name = "equilibrium";
    caps.max_force_N = 20.0;
    TrajectoryDevice device(path, caps);
    SessionSettings ss;
    ss.passivity.enabled = false;  // the paper's baseline as the paper ran it: no passivity controller
    ss.physics_guard = false;      // and no physics guard
    ss.coupling = scene.coupling;
    ss.coupling.kind = spec.coupling;
    ss.coupling.k_f_N_per_m = spec.k_f_N_per_m;
    ss.coupling.k_c = spec.k_c;
    PhysicsSide physics(world, ss);
    SurfaceSnapshot surface = physics.make_snapshot();
    WorldObject& o = physics.object();
    HapticSide haptic(o.model, device, ss, surface);
    const int tps = ticks_per_step(world, ss);
    const double tick_s = 1.0 / ss.haptic_rate_hz;
    const double rest_proxy_y = top.y() + ss.coupling.proxy_radius_m;
    const double beta = es.relaxation;
    std::vector<Vec3> previous_x = o.state.position_m;
    std::vector<Quat> previous_q = o.state.orientation;
    ContactMessage msg;
    Equilibrium eq;
    double t = 0.0, last_depth = 0.0;
    int quiet = 0;
    constexpr int kWindow = 50;  // the convergence window (iterations)
    double recent[kWindow] = {};
    for (int it = 0; it < es.max_iterations; ++it) {
        for (int k = 0; k < tps; ++k, t += tick_s) haptic.tick(t, surface, msg);
        previous_x = o.state.position_m;
        previous_q = o.state.orientation;
        physics.step(msg, surface);
        for (std::size_t i = 0; i < previous_x.size(); ++i) {
            o.state.position_m[i] = previous_x[i] + beta * (o.state.position_m[i] - previous_x[i]);
            o.state.orientation[i] = previous_q[i].slerp(beta, o.state.orientation[i]).normalized();
            o.state.velocity_mps[i].setZero();
            o.state.angular_velocity[i].setZero();
        }
        blend(o.model, o.state, o.surface);
        o.surface_stale = false;
        surface.positions_m = o.surface.positions_m;
        surface.normals = o.surface.normals;
        surface.particles_m = o.state.position_m;
        surface.bvh.refit(surface.positions_m);
        const double depth = rest_proxy_y - haptic.proxy().position().y();
        eq.iterations = it + 1;
        eq.depth_m = depth;
        eq.force_N = haptic.force_N().norm();
        recent[it % kWindow] = depth;
        const int n = std::min(it + 1, kWindow);
        const auto [lo, hi] = std::minmax_element(recent, recent + n);
        eq.spread_m = *hi - *lo;
        if (t > descend_s && std::abs(depth - last_depth) < es.tolerance_m) {
            if (++quiet >= kWindow) {
                eq.converged = true;
                break;
            }
        } else {
            quiet = 0;
        }
        last_depth = depth;
    }
    return eq;
}

Identification identify_k_c(const haptics::HapticScene& scene, double k_f, double paper_k_c, const PressSpec& base) {
    Identification id;
    id.k_f_N_per_m = k_f;
    id.paper_k_c = paper_k_c;
    PressSpec f = base;
    f.coupling = CouplingDesc::Kind::ForceBased;
    f.k_f_N_per_m = k_f;
    const Equilibrium ef = equilibrium_press(scene, f);
    id.depth_force_m = ef.depth_m;
    id.force_force_N = ef.force_N;
    id.force_converged = ef.converged;
    id.force_spread_m = ef.spread_m;
    id.dynamic_depth_force_m = run_press(scene, f).surface_depth_m;
    PressSpec c = base;
    c.coupling = CouplingDesc::Kind::HapticConstraint;
    c.k_f_N_per_m = k_f;
    c.k_c = paper_k_c;
    id.depth_constraint_paper_m = equilibrium_press(scene, c).depth_m;
    c.k_c = 1.0;
    const Equilibrium full = equilibrium_press(scene, c);
    id.depth_constraint_full_m = full.depth_m;
    id.full_converged = full.converged;
    id.full_spread_m = full.spread_m;
    Equilibrium ec = full;
    if (id.depth_force_m >= full.depth_m) {
        // the constraint cannot push deeper than the device: k_c = 1 is the closest match
        id.saturated = true;
        id.k_c = id.k_c_per_iteration = 1.0;
    } else {
        // h_c grows with k_c' = 1 - (1 - k_c)^(1/n_s): bisection on k_c' to 2^-14
        const int n_s = scene.objects.front().solver.iterations;
        const auto k_c_of = [n_s](double per_iteration) { return 1.0 - std::pow(1.0 - per_iteration, n_s); };
        double lo = 0.0, hi = 1.0;
        for (int it = 0; it < 14; ++it) {
            const double mid = 0.5 * (lo + hi);
            c.k_c = k_c_of(mid);
            (equilibrium_press(scene, c).depth_m < id.depth_force_m ? lo : hi) = mid;
        }
        id.k_c_per_iteration = 0.5 * (lo + hi);
        id.k_c = c.k_c = k_c_of(id.k_c_per_iteration);
        ec = equilibrium_press(scene, c);
    }
    id.depth_constraint_m = ec.depth_m;
    id.constraint_converged = ec.converged;
    id.constraint_spread_m = ec.spread_m;
    id.converged = id.force_converged && id.constraint_converged;
    id.matched = !id.saturated && id.converged &&
                 std::abs(id.depth_constraint_m - id.depth_force_m) <= kIdentificationMatchTolerance * id.depth_force_m;
    return id;
}

std::string identification_note(const Identification& id) {
    std::string note;
    char buf[128];
    if (id.saturated) {
        note = "saturated at k_c = 1: h_f >= h_c(1)";
    } else if (std::abs(id.depth_constraint_m - id.depth_force_m) <= kIdentificationMatchTolerance * id.depth_force_m) {
        std::snprintf(buf, sizeof buf, "h_c = h_f within %.0f %%", 100.0 * kIdentificationMatchTolerance);
        note = id.matched ? "matched" : buf;
    } else {
        std::snprintf(buf, sizeof buf, "not matched: h_c - h_f = %+.3f mm", 1e3 * (id.depth_constraint_m - id.depth_force_m));
        note = buf;
    }
    std::string unsettled;
    const auto add = [&](bool converged, const char* what, double spread_m) {
        if (converged) return;
        std::snprintf(buf, sizeof buf, "%s%s still moves by %.2g um", unsettled.empty() ? "" : ", ", what, 1e6 * spread_m);
        unsettled += buf;
    };
    add(id.force_converged, "h_f", id.force_spread_m);
    add(id.constraint_converged, id.saturated ? "h_c(1)" : "h_c", id.constraint_spread_m);
    if (!unsettled.empty()) note += "; not converged: " + unsettled;
    return note;
}

}  // namespace oph::haptics
