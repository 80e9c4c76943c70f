#include "haptics/paper_experiment.hpp"

#include <cmath>

#include "haptics/session.hpp"

namespace oph::haptics {

PressRun run_press(const Scene& scene, const PressSpec& spec) {
    Scene s = scene;
    for (ObjectDesc& o : s.objects) o.solver.stiffness = spec.stiffness;
    World world = make_world(s, true);
    const Vec3 top = top_of(world.objects.front().model);
    DeviceCapabilities caps;
    caps.name = "press";
    caps.max_force_N = 20.0;
    TrajectoryDevice device(make_press_trajectory(top, spec.depth_m, spec.timing), caps);
    SessionSettings ss;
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
    session.run_lockstep(run.hold_end_s + t.release_s + 0.2, &run.records);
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

Identification identify_k_c(const Scene& scene, double k_f, double paper_k_c, const PressSpec& base) {
    Identification id;
    id.k_f_N_per_m = k_f;
    id.paper_k_c = paper_k_c;
    PressSpec f = base;
    f.coupling = CouplingDesc::Kind::ForceBased;
    f.k_f_N_per_m = k_f;
    id.depth_force_m = run_press(scene, f).surface_depth_m;
    PressSpec c = base;
    c.coupling = CouplingDesc::Kind::HapticConstraint;
    c.k_f_N_per_m = k_f;
    // h_c grows with k_c: bisection to 1e-4 in k_c
    double lo = 0.0, hi = 1.0;
    for (int it = 0; it < 14; ++it) {
        c.k_c = 0.5 * (lo + hi);
        const double h = run_press(scene, c).surface_depth_m;
        (h < id.depth_force_m ? lo : hi) = c.k_c;
    }
    id.k_c = 0.5 * (lo + hi);
    c.k_c = id.k_c;
    id.depth_constraint_m = run_press(scene, c).surface_depth_m;
    return id;
}

}  // namespace oph::haptics
