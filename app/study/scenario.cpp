#include "app/study/scenario.hpp"

#include <chrono>
#include <cmath>
#include <stdexcept>

#include "app/study/metrics.hpp"
#include "engine/world.hpp"
#include "haptics/session/session.hpp"

namespace oph::study {

const std::vector<Scenario>& builtin_scenarios() {
    static const std::vector<Scenario> all = [] {
        haptics::PressTiming t;
        t.approach_s = 0.05;   // from 2 mm above the top
        t.press_s = 0.2;       // down to the depth: the window starts at 0.25 s
        t.hold_s = 1.0;        // held past the run's end
        t.release_s = 0.5;
        t.clearance_m = 0.002;
        Scenario box{"paper-box-press", "paper-box", Scenario::Kind::Press, 0.003, Scenario::Target::Top,
                     t, 0.25, 0.40, {25}, 128};
        Scenario bunny{"bunny-poke", "bunny", Scenario::Kind::Press, 0.005, Scenario::Target::Centroid,
                       t, 0.25, 0.40, {80, 40, 160, 320}, 128};
        Scenario bar{"bar-sag", "bar-sag", Scenario::Kind::Sag, 0.0, Scenario::Target::Top, t, 0.40, 0.50, {60}, 256};
        Scenario capsule = box;
        capsule.name = "paper-box-capsule";
        capsule.tool = "capsule";
        return std::vector<Scenario>{box, bunny, bar, capsule};
    }();
    return all;
}

const Scenario& find_scenario(const std::string& name) {
    std::string names;
    for (const Scenario& s : builtin_scenarios()) {
        if (s.name == name) return s;
        names += (names.empty() ? "" : ", ") + s.name;
    }
    throw std::invalid_argument("unknown scenario '" + name + "' (known: " + names + ")");
}

namespace {

using clock = std::chrono::steady_clock;

haptics::HapticScene configured_scene(const Scenario& sc, const Config& c) {
    haptics::HapticScene scene = haptics::find_haptic_scene(sc.scene);
    if (scene.objects.empty()) throw std::invalid_argument(sc.scene + ": the scene has no object");
    for (ObjectDesc& o : scene.objects) {
        o.solver.iterations = c.iterations;
        o.solver.substeps = c.substeps;
        if (c.particles > 0) o.placement.particles = c.particles;
    }
    scene.sleep.enabled = false;  // every configuration does the same work every step
    return scene;
}

struct Recorder {
    const Scenario& sc;
    Trace& trace;
    bool first = true;
    void after_step(const WorldObject& o, double t, const Vec3& force, const Vec3& torque) {
        if (t < sc.window_start_s - 1e-9) return;
        trace.surfaces.push_back(o.surface.positions_m);
        trace.forces_N.push_back(force);
        trace.torques_Nm.push_back(torque);
        const double e = mechanical_energy(o.model, o.state);
        if (first) trace.energy_start_J = e;
        first = false;
        trace.energy_end_J = e;
    }
};

}  // namespace

Vec3 press_point(const Scenario& sc, const Model& m) {
    if (sc.target == Scenario::Target::Top) return haptics::top_of(m);
    const std::vector<Vec3>& v = m.rest_surface.positions;
    Vec3 c = Vec3::Zero();
    for (const Vec3& p : v) c += p;
    c /= static_cast<double>(v.size());
    // highest crossing of the vertical line (c.x, c.z) with a triangle, by barycentric
    // coordinates of (x, z) in the triangle's projection on the x-z plane
    double best = -1e300;
    for (const auto& t : m.rest_surface.triangles) {
        const Vec3 &a = v[t[0]], &b = v[t[1]], &d = v[t[2]];
        const double det = (b.x() - a.x()) * (d.z() - a.z()) - (d.x() - a.x()) * (b.z() - a.z());
        if (std::abs(det) < 1e-300) continue;
        const double u = ((c.x() - a.x()) * (d.z() - a.z()) - (d.x() - a.x()) * (c.z() - a.z())) / det;
        const double w = ((b.x() - a.x()) * (c.z() - a.z()) - (c.x() - a.x()) * (b.z() - a.z())) / det;
        if (u < 0.0 || w < 0.0 || u + w > 1.0) continue;
        best = std::max(best, a.y() + u * (b.y() - a.y()) + w * (d.y() - a.y()));
    }
    if (best == -1e300) throw std::invalid_argument(sc.name + ": no surface above the centroid of " + sc.scene);
    return Vec3(c.x(), best, c.z());
}

Trace run_config(const Scenario& sc, const Config& c) {
    const haptics::HapticScene scene = configured_scene(sc, c);
    World world = haptics::make_haptic_world(scene, true);
    Trace trace;
    Recorder rec{sc, trace};
    WorldObject& o = world.objects.front();
    trace.particles = o.model.num_particles();
    const double dt = o.model.solver.dt_s;
    const long steps = std::lround(sc.end_s / dt);
    trace.step_us.reserve(static_cast<std::size_t>(steps));
    if (sc.kind == Scenario::Kind::Sag) {
        for (long k = 1; k <= steps; ++k) {
            const auto t0 = clock::now();
            step_world(world);
            blend_world(world);
            trace.step_us.push_back(std::chrono::duration<double, std::micro>(clock::now() - t0).count());
            rec.after_step(o, static_cast<double>(k) * dt, Vec3::Zero(), Vec3::Zero());
        }
    } else {
        if (c.coupling == CouplingDesc::Kind::None)
            throw std::invalid_argument(sc.name + ": coupling = none: a press needs force, constraint or xpbd");
        haptics::DeviceCapabilities caps;
        caps.name = "study press";
        caps.max_force_N = 20.0;
        haptics::TrajectoryDevice device(haptics::make_press_trajectory(press_point(sc, o.model), sc.depth_m, sc.timing),
                                         caps);
        haptics::SessionSettings ss;
        ss.coupling = scene.coupling;
        ss.coupling.kind = c.coupling;
        ss.tool = haptics::resolve_tool(sc.tool);
        haptics::HapticSession session(world, device, ss);
        const int per_step = session.ticks_per_step();
        const double h = session.tick_period_s();
        long tick = 0;
        for (long k = 1; k <= steps; ++k) {
            Vec3 torque = Vec3::Zero();
            for (int i = 0; i < per_step; ++i) torque = session.tick(static_cast<double>(++tick) * h).torque_Nm;
            const Vec3 force = session.force_N();
            const auto t0 = clock::now();
            session.physics_step();
            trace.step_us.push_back(std::chrono::duration<double, std::micro>(clock::now() - t0).count());
            rec.after_step(session.object(), static_cast<double>(k) * dt, force, torque);
        }
    }
    trace.residual_m = shape_matching_residual(o.model, o.state);
    return trace;
}

}  // namespace oph::study
