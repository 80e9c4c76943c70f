#include "app/study/accuracy_probe.hpp"

#include "haptics/rt/stats.hpp"

#include <algorithm>
#include <ctime>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/study/metrics.hpp"
#include "haptics/devices/device.hpp"

namespace oph::study {

AccuracyProbe::AccuracyProbe(ProbeSettings s) : settings_(s) {
    if (s.reference_iterations < 1)
        throw std::invalid_argument("accuracy probe: reference_iterations = " + std::to_string(s.reference_iterations) +
                                    ": must be at least 1");
    if (s.reference_substeps < 1)
        throw std::invalid_argument("accuracy probe: reference_substeps = " + std::to_string(s.reference_substeps) +
                                    ": must be at least 1");
    if (s.timing_repeats < 1 || s.timing_repeats > 100)
        throw std::invalid_argument("accuracy probe: timing_repeats = " + std::to_string(s.timing_repeats) +
                                    ": must be in [1, 100]");
}

namespace {

// This thread's CPU time (µs): the probe's step times are the work done, not the wall time a
// preempted (nice 19) worker waited, so a reference step of 4x the work reads about 4x.
double thread_cpu_us() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return 1e6 * static_cast<double>(ts.tv_sec) + 1e-3 * static_cast<double>(ts.tv_nsec);
}

bool coupled(const ProbeContact& c) { return c.coupling.kind != CouplingDesc::Kind::None && c.contact.contact; }

}  // namespace

double AccuracyProbe::step_copy(Copy& c, const Model& model, const State& state, const SolverSettings& solver,
                                const ProbeContact& contact) {
    c.model = model;  // assignment reuses the copy's storage
    c.model.solver = solver;
    c.state = state;
    c.workspace.resize_for(c.model);
    StepInput in;
    if (coupled(contact)) {
        // the session's physics side does the same (haptics/coupling): one coupling of every kind,
        // made once per particle count
        if (!c.couplings || c.couplings_particles != c.model.num_particles()) {
            c.couplings.emplace(c.model);
            c.couplings_particles = c.model.num_particles();
        }
        c.couplings->of(contact.coupling.kind).prepare(c.model, contact.coupling, contact.contact, in);
    }
    const double t0 = thread_cpu_us();
    step(c.model, c.state, c.workspace, in);
    return thread_cpu_us() - t0;
}

Vec3 AccuracyProbe::force_after(const Copy& c, const ProbeContact& contact) const {
    if (!coupled(contact)) return Vec3::Zero();
    const haptics::ContactBinding b = haptics::bind_contact(c.model, contact.contact.triangle, contact.contact.barycentric);
    // the proxy settles on the stepped surface: l = carried contact point + proxy offset
    const Vec3 l = haptics::bound_point(b, c.state) + (contact.contact.proxy_m - contact.contact.point_m);
    const Vec3 f = contact.coupling.k_f_N_per_m * (l - contact.contact.device_m);  // F = k_f (l - u)
    return haptics::clamp_force(f, contact.coupling.max_force_N);
}

AccuracyEstimate AccuracyProbe::measure(const Model& model, const State& state, const SolverSettings& live,
                                        const ProbeContact& contact) {
    if (const std::string p = solver_problem(live); !p.empty()) throw ModelError("accuracy probe: solver." + p);
    const std::size_t n = static_cast<std::size_t>(model.num_particles());
    if (state.position_m.size() != n || state.velocity_mps.size() != n || state.orientation.size() != n ||
        state.angular_velocity.size() != n ||
        state.group_rotation.size() != static_cast<std::size_t>(model.num_groups()))
        throw std::invalid_argument("accuracy probe: the state has " + std::to_string(state.position_m.size()) +
                                    " particles, the model " + std::to_string(n));
    if (coupled(contact) &&
        (contact.contact.triangle < 0 ||
         contact.contact.triangle >= static_cast<int>(model.rest_surface.triangles.size())))
        throw std::invalid_argument("accuracy probe: contact.triangle = " + std::to_string(contact.contact.triangle) +
                                    ": the model has " + std::to_string(model.rest_surface.triangles.size()) +
                                    " triangles");
    AccuracyEstimate e;
    e.in_contact = coupled(contact);
    std::vector<double> times;
    for (int r = 0; r < settings_.timing_repeats; ++r) times.push_back(step_copy(live_, model, state, live, contact));
    e.step_time_us = haptics::percentile(times, 0.5);  // the project's one definition (haptics/rt/stats.hpp)

    SolverSettings ref = live;
    ref.iterations = settings_.reference_iterations;
    ref.substeps = settings_.reference_substeps;
    e.reference_step_time_us = step_copy(reference_, model, state, ref, contact);

    e.residual_m = shape_matching_residual(live_.model, live_.state);
    e.reference_residual_m = shape_matching_residual(reference_.model, reference_.state);
    if (live_.surface.positions_m.size() != static_cast<std::size_t>(model.num_vertices()) ||
        live_.surface.particle_rotation.size() != n) {
        live_.surface = make_surface(model);
        reference_.surface = make_surface(model);
    }
    blend(live_.model, live_.state, live_.surface);
    blend(reference_.model, reference_.state, reference_.surface);
    const PointError pe = point_error(live_.surface.positions_m, reference_.surface.positions_m);
    e.vertex_rms_mm = 1e3 * pe.rms_m;
    e.vertex_max_mm = 1e3 * pe.max_m;
    e.force_N = force_after(live_, contact);
    e.reference_force_N = force_after(reference_, contact);
    e.force_err_N = (e.force_N - e.reference_force_N).norm();
    return e;
}

}  // namespace oph::study
