#include "engine/world.hpp"

namespace oph {

World make_world(const Scene& scene, bool surface_wanted) {
    World w;
    w.sleep = scene.sleep;
    w.needs_surface = surface_wanted;
    for (Model& m : build_models(scene)) {
        WorldObject o;
        o.model = std::move(m);
        o.state = make_rest_state(o.model);
        o.workspace.resize_for(o.model);
        o.surface = make_surface(o.model);
        w.objects.push_back(std::move(o));
    }
    return w;
}

namespace {

bool touched(const StepInput& in) { return !in.external_force_N.empty() || in.hook.project; }

// Every particle slower than threshold * size per second and turning slower than
// threshold rad/s (the threshold is relative, so a 2 mm and a 1 m object sleep alike).
bool resting(const WorldObject& o, double threshold_per_s) {
    const double v_max = threshold_per_s * o.model.characteristic_length_m;
    const double v2 = v_max * v_max, w2 = threshold_per_s * threshold_per_s;
    for (int i = 0; i < o.model.num_particles(); ++i)
        if (o.state.velocity_mps[i].squaredNorm() > v2 || o.state.angular_velocity[i].squaredNorm() > w2)
            return false;
    return true;
}

}  // namespace

void wake(WorldObject& o) {
    o.asleep = false;
    o.resting_steps = 0;
    o.surface_stale = true;
}

void set_solver(WorldObject& o, const SolverSettings& solver) {
    if (const std::string p = solver_problem(solver); !p.empty()) throw ModelError(p);
    o.model.solver = solver;
    wake(o);
}

WorldStepReport step_world(World& w, std::span<const StepInput> inputs) {
    WorldStepReport report;
    for (std::size_t k = 0; k < w.objects.size(); ++k) {
        WorldObject& o = w.objects[k];
        const StepInput none;
        const StepInput& in = k < inputs.size() ? inputs[k] : none;
        if (o.asleep && touched(in)) wake(o);
        if (o.asleep) {
            // a sleeping object keeps its clock, so waking it is seamless
            o.state.time_s += o.model.solver.dt_s;
            ++o.state.steps;
            ++report.asleep;
            continue;
        }
        const StepStats s = step(o.model, o.state, o.workspace, in);
        o.surface_stale = true;
        report.stats += s;
        ++report.stepped;
        if (!w.sleep.enabled || touched(in)) continue;
        o.resting_steps = resting(o, w.sleep.speed_threshold_per_s) ? o.resting_steps + 1 : 0;
        if (o.resting_steps * o.model.solver.dt_s >= w.sleep.time_s) {
            o.asleep = true;
            for (Vec3& v : o.state.velocity_mps) v.setZero();
            for (Vec3& v : o.state.angular_velocity) v.setZero();
        }
    }
    return report;
}

int blend_world(World& w) {
    if (!w.needs_surface) return 0;
    int n = 0;
    for (WorldObject& o : w.objects) {
        // asleep since the last blend: nothing moved (unless normals are wanted and not there)
        if (!o.surface_stale && (o.surface.normals_current || !w.needs_normals)) continue;
        blend(o.model, o.state, o.surface, w.needs_normals);
        o.surface_stale = false;
        ++n;
    }
    return n;
}

}  // namespace oph
