#include "app/experiment/paper_experiment.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "engine/blend.hpp"
#include "haptics/proxy/bvh.hpp"
#include "haptics/proxy/contact_binding.hpp"
#include "haptics/session/session.hpp"

namespace oph::haptics {

const char* to_string(PressState state) {
    switch (state) {
        case PressState::Stable: return "stable";
        case PressState::Chatter: return "chatter";
        case PressState::Diverged: return "diverged";
    }
    return "?";
}

double PressRun::oscillation_p2p_N() const {
    return state == PressState::Diverged ? std::nan("") : metrics.p2p_force_N;
}

int nearest_particle(const WorldObject& object, const Vec3& point_m) {
    int best = 0;
    double best_d = 1e300;
    for (std::size_t i = 0; i < object.state.position_m.size(); ++i) {
        const double d = (object.state.position_m[i] - point_m).squaredNorm();
        if (d < best_d) {
            best_d = d;
            best = static_cast<int>(i);
        }
    }
    return best;
}

double force_effective_mass_kg(const WorldObject& object, const Vec3& point_m, double mass_scale) {
    const Model& m = object.model;
    const TriMesh& rest = m.rest_surface;
    int best = 0;
    TriClosest best_hit;
    best_hit.distance_sq = 1e300;
    for (std::size_t t = 0; t < rest.triangles.size(); ++t) {
        const auto& tri = rest.triangles[t];
        const TriClosest c = closest_on_triangle(point_m, rest.positions[static_cast<std::size_t>(tri[0])],
                                                 rest.positions[static_cast<std::size_t>(tri[1])],
                                                 rest.positions[static_cast<std::size_t>(tri[2])]);
        if (c.distance_sq < best_hit.distance_sq) {
            best_hit = c;
            best = static_cast<int>(t);
        }
    }
    const ContactBinding b = bind_contact(m, best, best_hit.barycentric);
    double inv = 0.0;  // sum_p w_p^2 / m_p (1/kg)
    for (int k = 0; k < b.count; ++k)
        inv += b.weight[static_cast<std::size_t>(k)] * b.weight[static_cast<std::size_t>(k)] /
               m.mass_kg[static_cast<std::size_t>(b.particle[static_cast<std::size_t>(k)])];
    return inv > 0.0 ? mass_scale / inv : 0.0;
}


double loop_gain(double k_f, double dt_s, double m_eff_kg) { return m_eff_kg > 0.0 ? k_f * dt_s * dt_s / m_eff_kg : 0.0; }

namespace {

SessionSettings press_settings(const haptics::HapticScene& scene, const PressSpec& spec) {
    SessionSettings ss;
    ss.passivity.enabled = false;  // the paper's baseline as the paper ran it: no passivity controller
    ss.physics_guard = false;      // and no physics guard
    ss.coupling = scene.coupling;  // with its force_mass_scale
    ss.coupling.kind = spec.coupling;
    ss.coupling.k_f_N_per_m = spec.k_f_N_per_m;
    ss.coupling.k_c = spec.k_c;
    ss.tool = spec.tool;
    ss.haptic_rate_hz = scene.device.haptic_rate_hz;
    return ss;
}

/// The press's end-point: the path itself, or the scene's simulated hand following it.
std::unique_ptr<Device> press_device(const haptics::HapticScene& scene, Trajectory path) {
    const std::string& kind = scene.device.kind;
    if (kind == "hand" || kind == "spidar-sim") return make_device(device_request(scene.device, std::move(path)));
    DeviceCapabilities caps;
    caps.name = "scripted path";
    caps.max_force_N = 20.0;
    return std::make_unique<TrajectoryDevice>(std::move(path), caps);
}

bool inside(const Aabb& box, const Vec3& x) {
    return x.allFinite() && (x.array() >= box.lo.array()).all() && (x.array() <= box.hi.array()).all();
}

/// Whether every particle lies within `frame` (and is finite).
bool particles_within(const WorldObject& o, const Aabb& frame) {
    for (const Vec3& x : o.state.position_m)
        if (!inside(frame, x)) return false;
    return true;
}

PressState classify(const PressRun& run) {
    if (run.left_frame || run.metrics.pop_through > 0 || !std::isfinite(run.metrics.p2p_force_N)) return PressState::Diverged;
    const double allowed = std::max(1e-3, kChatterFraction * run.mean_hold_force_N);
    return run.metrics.p2p_force_N > allowed ? PressState::Chatter : PressState::Stable;
}

}  // namespace

PressRun run_press(const haptics::HapticScene& scene, const PressSpec& spec, const PressObserver& after_step) {
    haptics::HapticScene s = scene;
    for (ObjectDesc& o : s.objects) o.solver.stiffness = spec.stiffness;
    World world = make_haptic_world(s, true);
    const Vec3 top = spec.press_point_m.value_or(top_of(world.objects.front().model));
    PressRun run;
    run.spec = spec;
    run.pressed_particle = nearest_particle(world.objects.front(), top);
    const double rest_particle_y = world.objects.front().state.position_m[static_cast<std::size_t>(run.pressed_particle)].y();
    Aabb frame = bounds(world.objects.front().model.rest_surface.positions);
    const double grow = spec.timing.clearance_m + kFrameMargin_m;
    frame.lo -= Vec3::Constant(grow);
    frame.hi += Vec3::Constant(grow);
    std::unique_ptr<Device> device = press_device(scene, make_press_trajectory(top, spec.depth_m, spec.timing));
    const DeviceKindInfo* row = find_device_kind(scene.device.kind);
    run.device = row && row->drive == DeviceDrive::Target ? row->label + " in a simulated hand" : std::string("scripted path");
    const SessionSettings ss = press_settings(scene, spec);
    HapticSession session(world, *device, ss);
    const PressTiming& t = spec.timing;
    run.hold_start_s = t.approach_s + t.press_s;
    run.hold_end_s = run.hold_start_s + t.hold_s;
    // one physics step's ticks at a time (the same ticks and steps as one call: the session
    // counts both), so the observer sees each step
    const long ticks = std::lround((run.hold_end_s + t.release_s + 0.2) * ss.haptic_rate_hz);
    const long per_step = session.ticks_per_step();
    run.records.reserve(static_cast<std::size_t>(ticks));
    run.steps.reserve(static_cast<std::size_t>(ticks / per_step + 1));
    const double late_hold_s = 0.5 * (run.hold_start_s + run.hold_end_s);
    double sum_particle = 0.0;
    int n_particle = 0;
    for (long done = 0; done < ticks; done += per_step) {
        const long n = std::min(per_step, ticks - done);
        const std::size_t before = run.steps.size();
        session.run_lockstep(static_cast<double>(n) * session.tick_period_s(), &run.records, &run.steps);
        const WorldObject& o = session.object();
        if (!particles_within(o, frame)) run.left_frame = true;
        const double now_s = static_cast<double>(done + n) * session.tick_period_s();
        if (now_s >= late_hold_s && now_s <= run.hold_end_s) {
            sum_particle += rest_particle_y - o.state.position_m[static_cast<std::size_t>(run.pressed_particle)].y();
            ++n_particle;
        }
        if (after_step && run.steps.size() > before) after_step(o, run.records.back());
    }
    const double sphere_r = ss.coupling.proxy_radius_m;
    run.metrics = measure_run(run.records, Vec3::UnitY(), spec.tool.pop_through_radius_m(sphere_r), run.hold_start_s,
                              run.hold_end_s);
    // the surface under the proxy: its rest height is the top (the proxy rests radius +
    // skin above it; a tool, its reach below the grip); average over the second half of the hold
    const double rest_proxy_y = top.y() + spec.tool.reach_below_grip_m(sphere_r);
    double sum = 0.0, sum_force = 0.0;
    int n = 0, n_force = 0;
    for (const TickRecord& r : run.records) {
        if (!inside(frame, r.proxy_m)) run.left_frame = true;
        if (r.time_s >= run.hold_start_s + 0.3 && r.time_s <= run.hold_end_s) {
            sum_force += r.force_N.norm();
            ++n_force;
        }
        if (r.time_s >= late_hold_s && r.time_s <= run.hold_end_s) {
            sum += rest_proxy_y - r.proxy_m.y();
            ++n;
        }
    }
    run.surface_depth_m = n ? sum / n : 0.0;
    run.mean_hold_force_N = n_force ? sum_force / n_force : 0.0;
    run.particle_depth_m = n_particle ? sum_particle / n_particle : 0.0;
    run.state = classify(run);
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
    TrajectoryDevice device(path, caps);  // held still: the equilibrium of the coupling alone
    const SessionSettings ss = press_settings(scene, spec);
    const int pressed = nearest_particle(world.objects.front(), top);
    const double rest_particle_y = world.objects.front().state.position_m[static_cast<std::size_t>(pressed)].y();
    PhysicsSide physics(world, ss);
    SurfaceSnapshot surface = physics.make_snapshot();
    WorldObject& o = physics.object();
    HapticSide haptic(o.model, device, ss, surface);
    const int tps = ticks_per_step(world, ss);
    const double tick_s = 1.0 / ss.haptic_rate_hz;
    const double rest_proxy_y = top.y() + spec.tool.reach_below_grip_m(ss.coupling.proxy_radius_m);
    double beta = es.relaxation;
    if (!(beta > 0.0)) {
        const double g = loop_gain(spec.k_f_N_per_m, o.model.solver.dt_s,
                                   force_effective_mass_kg(o, top, ss.coupling.force_mass_scale));
        beta = spec.coupling == CouplingDesc::Kind::ForceBased ? std::min(1.0, 0.5 / (1.0 + g)) : 1.0;
    }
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
        surface.version = -1;  // a surface written here, not published: no version names it
        const double depth = rest_particle_y - o.state.position_m[static_cast<std::size_t>(pressed)].y();
        eq.iterations = it + 1;
        eq.depth_m = depth;
        eq.proxy_drop_m = rest_proxy_y - haptic.proxy().position().y();
        eq.force_N = haptic.force_N().norm();
        recent[it % kWindow] = depth;
        const int n = std::min(it + 1, kWindow);
        const auto [lo, hi] = std::minmax_element(recent, recent + n);
        eq.spread_m = *hi - *lo;
        // settled: 50 steps in a row each moved less than tolerance_m, or the whole window of
        // 50 spans at most relative_tolerance of the depth (a jitter of nanometres on a
        // millimetre press; a creep that slow spans far more than one step's change)
        const bool window_quiet = it + 1 >= kWindow && eq.spread_m <= es.relative_tolerance * std::abs(depth);
        if (t > descend_s && window_quiet) {
            eq.converged = true;
            break;
        }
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
    id.proxy_drop_force_m = ef.proxy_drop_m;
    const PressRun dynamic = run_press(scene, f);
    id.dynamic_depth_force_m = dynamic.particle_depth_m;
    id.force_p2p_N = dynamic.metrics.p2p_force_N;
    id.force_state = dynamic.state;
    {
        haptics::HapticScene s = scene;
        for (ObjectDesc& o : s.objects) o.solver.stiffness = base.stiffness;
        const World world = make_haptic_world(s, false);
        const WorldObject& o = world.objects.front();
        const int p = nearest_particle(o, base.press_point_m.value_or(top_of(o.model)));
        const double mass = scene.coupling.force_mass_scale * o.model.mass_kg[static_cast<std::size_t>(p)];
        id.k_effective = effective_stiffness(id.object_stiffness_N_per_m(), mass, o.model.solver.dt_s);
        id.k_c_predicted = predicted_k_c(k_f, id.object_stiffness_N_per_m(), id.k_effective, o.model.solver.iterations);
    }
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
        // h_c grows with k_c' = 1 - (1 - k_c)^(1/n_s): bisection on log k_c' over
        // [1e-8, 1], 20 halvings (a relative step of 2e-5 in k_c' at any size: a heavy or
        // finely stepped box needs k_c ~ 1e-4, a light one k_c' ~ 0.7)
        const int n_s = scene.objects.front().solver.iterations;
        const auto k_c_of = [n_s](double per_iteration) { return 1.0 - std::pow(1.0 - per_iteration, n_s); };
        double lo = std::log(kSmallestKcPerIteration), hi = 0.0;
        for (int it = 0; it < 20; ++it) {
            const double mid = 0.5 * (lo + hi);
            c.k_c = k_c_of(std::exp(mid));
            (equilibrium_press(scene, c).depth_m < id.depth_force_m ? lo : hi) = mid;
        }
        id.k_c_per_iteration = std::exp(0.5 * (lo + hi));
        id.k_c = c.k_c = k_c_of(id.k_c_per_iteration);
        ec = equilibrium_press(scene, c);
    }
    id.depth_constraint_m = ec.depth_m;
    id.proxy_drop_constraint_m = ec.proxy_drop_m;
    id.constraint_converged = ec.converged;
    id.constraint_spread_m = ec.spread_m;
    id.converged = id.force_converged && id.constraint_converged;
    const double tolerance_m = kIdentificationMatchTolerance * id.depth_force_m;
    const auto known = [&](bool converged, double spread_m) { return converged || spread_m <= 0.1 * tolerance_m; };
    id.matched = !id.saturated && known(id.force_converged, id.force_spread_m) &&
                 known(id.constraint_converged, id.constraint_spread_m) &&
                 std::abs(id.depth_constraint_m - id.depth_force_m) <= tolerance_m;
    return id;
}

double effective_stiffness(double K, double mass_kg, double dt_s) {
    if (!(K > 0.0) || !(mass_kg > 0.0) || !(dt_s > 0.0)) return std::nan("");
    const double r = K * dt_s * dt_s / mass_kg;  // k / (1 - k)
    return r / (1.0 + r);
}

double predicted_k_c(double k_f, double K, double k_effective, int iterations) {
    if (!(K > 0.0) || !(k_f > 0.0) || iterations < 1 || !(k_effective > 0.0 && k_effective < 1.0)) return std::nan("");
    const double a = 1.0 - std::pow(1.0 - k_effective, 1.0 / iterations);  // per-iteration shape matching
    const double ratio = a * k_f / K;                                     // b / (1 - b)
    const double b = ratio / (1.0 + ratio);                                // k_c'
    return 1.0 - std::pow(1.0 - b, iterations);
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
