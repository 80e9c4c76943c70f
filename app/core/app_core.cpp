#include "app/core/app_core.hpp"

#include "app/core/scene_marks.hpp"
#include "app/core/tool_marks.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "app/report/plot.hpp"
#include "haptics/devices/registry/device_registry.hpp"
#include "haptics/scene/haptic_scene.hpp"
#include "haptics/session/session.hpp"
#include "haptics/devices/spidar/spidar_device.hpp"
#include "haptics/session/threaded_session.hpp"
#include "haptics/devices/trajectory_device.hpp"

namespace oph::app {

namespace {

bool same(const CouplingDesc& a, const CouplingDesc& b) {
    return a.kind == b.kind && a.k_f_N_per_m == b.k_f_N_per_m && a.b_f_Ns_per_m == b.b_f_Ns_per_m && a.k_c == b.k_c &&
           a.proxy_radius_m == b.proxy_radius_m && a.force_shading == b.force_shading &&
           a.friction_static == b.friction_static && a.friction_dynamic == b.friction_dynamic &&
           a.max_force_N == b.max_force_N && a.k_t_Nm_per_rad == b.k_t_Nm_per_rad &&
           a.b_t_Nms_per_rad == b.b_t_Nms_per_rad && a.max_torque_Nm == b.max_torque_Nm;
}

bool same(const SolverSettings& a, const SolverSettings& b) {
    return a.dt_s == b.dt_s && a.iterations == b.iterations && a.substeps == b.substeps && a.stiffness == b.stiffness &&
           a.rotation_iterations == b.rotation_iterations;
}

render::F3 f3(const Vec3& v) { return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())}; }

constexpr double kHomeClearance_m = 0.01;

// The solver and coupling settings a session can run: ModelError naming the field otherwise.
void validate_settings(const AppParams& p) {
    if (const std::string e = solver_problem(p.solver); !e.empty()) throw ModelError(e);
    if (const std::string e = haptics::proxy_settings_problem(haptics::proxy_settings_of(p.coupling, 1000.0)); !e.empty())
        throw ModelError("proxy: " + e);
    // the scene reader's ranges (haptics/coupling/coupling_scene.cpp)
    const auto in = [](double v, double lo, double hi) { return v >= lo && v <= hi; };
    if (!(p.coupling.k_f_N_per_m > 0.0 && p.coupling.k_f_N_per_m <= 1e6))
        throw ModelError("coupling.k_f_N_per_m = " + std::to_string(p.coupling.k_f_N_per_m) + ": must be in (0, 1e6] N/m");
    if (!in(p.coupling.k_c, 0.0, 1.0)) throw ModelError("coupling.k_c = " + std::to_string(p.coupling.k_c) + ": must be in [0, 1]");
    if (!in(p.coupling.b_f_Ns_per_m, 0.0, 1e4))
        throw ModelError("coupling.b_f_Ns_per_m = " + std::to_string(p.coupling.b_f_Ns_per_m) + ": must be in [0, 1e4] N s/m");
    if (!(p.coupling.proxy_radius_m > 0.0 && p.coupling.proxy_radius_m <= 0.1))
        throw ModelError("coupling.proxy_radius_m = " + std::to_string(p.coupling.proxy_radius_m) + ": must be in (0, 0.1] m");
    const double ratio = p.solver.dt_s * 1000.0;  // ticks per step at the 1 kHz haptic rate
    if (std::abs(ratio - std::round(ratio)) > 1e-6 || std::round(ratio) < 1.0)
        throw ModelError("solver.dt_s = " + std::to_string(p.solver.dt_s) +
                         ": the physics rate must divide the 1000 Hz haptic rate");
}  // the grip starts this far above the object's top

}  // namespace

Vec3 press_point(const Model& m, const AppParams& p) {
    if (!p.press_at) return haptics::top_of(m);
    const Aabb b = bounds(m.rest_surface.positions);
    const double x = b.center().x() + p.press_at_xz_m[0], z = b.center().z() + p.press_at_xz_m[1];
    const double reach = 0.05 * b.diagonal();  // vertices this close (horizontally) compete on height
    Vec3 best = m.rest_surface.positions.front();
    double best_d = 1e300;
    bool near = false;
    for (const Vec3& v : m.rest_surface.positions) {
        const double d = std::hypot(v.x() - x, v.z() - z);
        if (d <= reach) {
            if (!near || v.y() > best.y()) best = v;
            near = true;
        } else if (!near && d < best_d) {
            best_d = d;
            best = v;
        }
    }
    return best;
}

AppCore::AppCore(Runtime runtime) : runtime_(runtime) {
    if (runtime_ == Runtime::Threaded) probe_worker_ = std::make_unique<ProbeWorker>();
}

AppCore::~AppCore() {
    threaded_.reset();  // joins the threads before the device and world go
    lockstep_.reset();
}

AppParams AppCore::defaults_for(const std::string& scene_name) {
    const haptics::HapticScene scene = haptics::find_haptic_scene(scene_name);
    if (scene.objects.empty()) throw SceneError(scene.source_path + ": the scene has no object to touch");
    AppParams p;
    p.scene = scene_name;
    p.coupling = scene.coupling;
    if (p.coupling.kind == CouplingDesc::Kind::None) p.coupling.kind = CouplingDesc::Kind::HapticConstraint;
    p.solver = scene.objects.front().solver;
    p.particles = scene.objects.front().placement.particles;
    return p;
}

haptics::ToolDesc AppCore::tool_of(const AppParams& p, const haptics::ToolDesc& scene_tool) const {
    haptics::ToolDesc tool = p.tool.empty() ? scene_tool : haptics::resolve_tool(p.tool);  // SceneError names it
    if (const std::string e = haptics::tool_coupling_problem(tool, p.coupling); !e.empty()) throw ModelError(e);
    return tool;
}

void AppCore::build_session(World& world, const AppParams& p) {
    haptics::SessionSettings s;
    s.coupling = p.coupling;
    s.tool = tool_of(p, scene_tool_);
    s.object = 0;
    if (const std::string e = haptics::session_problem(s, world); !e.empty()) throw ModelError("session: " + e);
    WorldObject& o = world.objects.front();

    haptics::DeviceRequest q;
    q.frame = p.spidar_frame;
    q.port = p.spidar_port;
    const haptics::DeviceKindInfo* row = haptics::find_device_kind(p.device);
    if (!row)
        throw std::invalid_argument("device = '" + p.device + "': expected one of the device table's kinds");
    q.kind = row->key;
    if (row->drive == haptics::DeviceDrive::Path) {
        if (p.trajectory == "press") {
            if (!(p.press_depth_m >= 0.0 && p.press_depth_m <= 0.5))
                throw std::invalid_argument("press_depth_m = " + std::to_string(p.press_depth_m) +
                                            ": must be in [0, 0.5] m");
            q.trajectory = haptics::make_press_trajectory(press_point(o.model, p), p.press_depth_m);
        } else {
            q.trajectory = load_trajectory_csv(p.trajectory);
        }
    } else if (row->drive == haptics::DeviceDrive::Target) {
        MouseTarget* m = &mouse_;
        q.target = [m](double) { return m->get_for_loop(); };  // lock-free: a sequence lock
        q.orientation_target = [m](double) { return m->orientation_for_loop(); };
    }
    std::unique_ptr<haptics::Device> device = haptics::make_device(q);  // DeviceError names the field
    // the strings to draw: the frame is constant, so it is copied here, before the loop runs
    has_strings_ = false;
    if (const auto* spidar = dynamic_cast<const haptics::SpidarDevice*>(device.get())) {
        spidar_frame_ = spidar->frame();
        spidar_centre_m_ = mouse_.get();  // centre_at_start: the target at t = 0
        has_strings_ = true;
    }
    if (runtime_ == Runtime::Threaded) {
        auto t = std::make_unique<haptics::ThreadedSession>(world, *device, s);
        threaded_.reset();
        device_ = std::move(device);
        threaded_ = std::move(t);
        threaded_->set_paused(paused_);
    } else {
        auto l = std::make_unique<haptics::HapticSession>(world, *device, s);
        lockstep_.reset();
        device_ = std::move(device);
        lockstep_ = std::move(l);
        ticks_ = 0;
    }
    tool_ = s.tool;
    last_view_step_ = -1;
    model_copy_ = o.model;
    accuracy_valid_ = false;
    ++generation_;  // results of jobs for the old session are dropped
}

void AppCore::start_session() {
    if (!record_path_.empty()) {  // load_recorded(): the log's sink is set before the first tick
        const std::string path = std::exchange(record_path_, std::string());
        const haptics::SessionSettings& ss = threaded_ ? threaded_->settings() : lockstep_->settings();
        const haptics::DeviceSample& first = threaded_ ? threaded_->first_reading() : lockstep_->first_reading();
        haptics::TickLogMeta meta = haptics::tick_log_meta_of(ss, first, device_->capabilities());
        meta.scene = scene_path_;
        meta.scene_hash = haptics::file_hash(scene_path_);
        haptics::record_solvers(meta, *world_);
        meta.device = params_.device;
        meta.mode = threaded_ ? "realtime" : "lockstep";
        try {
            log_ = std::make_unique<haptics::TickLogWriter>(path, meta, !threaded_);
        } catch (...) {
            if (threaded_) threaded_->start();  // the app goes on, unrecorded, and says why
            throw;
        }
        if (threaded_)
            threaded_->set_tick_sink(log_.get());
        else
            lockstep_->set_tick_sink(log_.get());
    }
    if (threaded_) threaded_->start();
}

void AppCore::load_recorded(const AppParams& params, const std::string& log_path) {
    if (log_) throw std::logic_error("load_recorded: a recording is running (end_recording() first)");
    record_path_ = log_path;
    try {
        load(params);
    } catch (...) {
        record_path_.clear();
        throw;
    }
}

AppCore::RecordingSummary AppCore::end_recording(const AppParams* next) {
    if (!log_) throw std::logic_error("end_recording: nothing is being recorded");
    RecordingSummary summary;
    if (threaded_) summary.overruns = static_cast<unsigned long>(threaded_->haptic_stats().overruns);
    threaded_.reset();  // the last tick is in the ring before the log closes
    lockstep_.reset();
    std::unique_ptr<haptics::TickLogWriter> log = std::move(log_);
    const AppParams then = next ? *next : params_;
    try {
        summary.log = log->close();
    } catch (...) {
        load(then);  // the app goes on (at rest, unrecorded) while the error is reported
        throw;
    }
    load(then);
    return summary;
}

void AppCore::load(const AppParams& p) {
    validate_settings(p);
    haptics::HapticScene scene = haptics::find_haptic_scene(p.scene);
    if (scene.objects.empty()) throw SceneError(scene.source_path + ": the scene has no object to touch");
    if (p.particles != 0) {
        const int group = scene.objects.front().placement.group_size;
        if (p.particles < group || p.particles > kMaxParticles)
            throw ModelError(scene.objects.front().name + ": particles = " + std::to_string(p.particles) +
                             ": must be in [" + std::to_string(group) + " (the group size), " +
                             std::to_string(kMaxParticles) + "]");
        scene.objects.front().placement.particles = p.particles;
    }
    auto world = std::make_unique<World>(haptics::make_haptic_world(scene, true));
    set_solver(world->objects.front(), p.solver);  // validated: ModelError names the field
    const Model& m = world->objects.front().model;
    const Vec3 home = haptics::top_of(m) + Vec3(0.0, kHomeClearance_m, 0.0);
    // stop the old session before its world goes (and a recording with it: end_recording()
    // closes it first; a load in the middle of one ends it, its errors unreported)
    threaded_.reset();
    lockstep_.reset();
    log_.reset();
    const Vec3 old_mouse = mouse_.get();
    const Quat old_turn = mouse_.orientation();
    mouse_.set(home);
    mouse_.set_orientation(Quat::Identity());  // a new session starts at the calibration pose
    // the new scene's file and [tool] (build_session reads the tool), put back if it is refused
    std::string old_scene_path = std::exchange(scene_path_, scene.source_path);
    haptics::ToolDesc old_scene_tool = std::exchange(scene_tool_, scene.tool);
    try {
        build_session(*world, p);
    } catch (...) {
        mouse_.set(old_mouse);
        mouse_.set_orientation(old_turn);
        scene_path_ = std::move(old_scene_path);
        scene_tool_ = std::move(old_scene_tool);
        record_path_.clear();  // the old session comes back unrecorded
        if (world_) {  // back to what ran before
            build_session(*world_, params_);
            start_session();
        }
        throw;
    }
    world_ = std::move(world);
    params_ = p;
    ++loads_;
    grip_home_m_ = home;
    rest_bounds_m_ = bounds(m.rest_surface.positions);
    steps_ = 0;
    plots_.clear();
    tick_ = TickView{};
    tick_.device_m = tick_.proxy_m = home;
    // the first view is copied from the world before the physics thread may step it
    take_view_from_world();
    start_session();
}

Applied AppCore::apply(const AppParams& p) {
    if (!world_) {
        load(p);
        return Applied::Rebuilt;
    }
    if (p.scene != params_.scene) {
        load(with_device_of(defaults_for(p.scene), p));
        return Applied::Rebuilt;
    }
    if (p.particles != params_.particles) {
        // a new model: the object rebuilt at rest with N particles, the other settings kept
        load(p);
        return Applied::Rebuilt;
    }
    const bool coupling_changed = !same(p.coupling, params_.coupling);
    const bool solver_changed = !same(p.solver, params_.solver);
    const bool rebuild = p.device != params_.device || p.trajectory != params_.trajectory ||
                         p.press_depth_m != params_.press_depth_m || p.press_at != params_.press_at ||
                         p.press_at_xz_m[0] != params_.press_at_xz_m[0] || p.press_at_xz_m[1] != params_.press_at_xz_m[1] ||
                         p.solver.dt_s != params_.solver.dt_s || p.tool != params_.tool;
    if (!coupling_changed && !solver_changed && !rebuild) return Applied::Nothing;
    validate_settings(p);  // everything before changing anything
    if (!rebuild && coupling_changed)  // a new tool is checked by build_session
        if (const std::string e = haptics::tool_coupling_problem(tool_, p.coupling); !e.empty()) throw ModelError(e);
    if (rebuild) {
        threaded_.reset();
        lockstep_.reset();
        WorldObject& o = world_->objects.front();
        const SolverSettings before = o.model.solver;
        set_solver(o, p.solver);
        try {
            build_session(*world_, p);
        } catch (...) {
            set_solver(o, before);
            build_session(*world_, params_);
            start_session();
            throw;
        }
        start_session();
        params_ = p;
        return Applied::Rebuilt;
    }
    if (coupling_changed) {
        if (threaded_) threaded_->set_coupling(p.coupling);
        if (lockstep_) lockstep_->set_coupling(p.coupling);
        params_.coupling = p.coupling;
    }
    if (solver_changed) {
        if (threaded_) threaded_->set_solver(p.solver);  // applied by the physics thread
        if (lockstep_) set_solver(lockstep_->object(), p.solver);
        params_.solver = p.solver;
        model_copy_.solver = p.solver;
    }
    return Applied::Live;
}

void AppCore::reset() { load(params_); }

void AppCore::set_paused(bool paused) {
    paused_ = paused;
    if (threaded_) threaded_->set_paused(paused);
}

void AppCore::single_step() {
    if (threaded_) {
        threaded_->request_step();
    } else if (lockstep_) {
        run_lockstep_step();
        take_view_from_world();
    }
}

void AppCore::take_tick(const haptics::TickRecord& r) {
    tick_.time_s = r.time_s;
    tick_.device_m = r.device_m;
    tick_.proxy_m = r.proxy_m;
    tick_.particle_m = r.particle_m;
    tick_.force_N = r.force_N;
    tick_.device_orientation = r.device_orientation;
    tick_.proxy_orientation = r.proxy_orientation;
    tick_.torque_Nm = r.torque_Nm;
    tick_.contact = r.contact;
    tick_.contact_point_m = r.contact_point_m;
    tick_.contact_normal = r.contact_normal;
}

void AppCore::record_tick() {
    plots_.force_y_N.push(tick_.time_s, static_cast<float>(tick_.force_N.y()));
    plots_.force_N.push(tick_.time_s, static_cast<float>(tick_.force_N.norm()));
    plots_.device_y_mm.push(tick_.time_s, static_cast<float>(1e3 * tick_.device_m.y()));
    plots_.proxy_y_mm.push(tick_.time_s, static_cast<float>(1e3 * tick_.proxy_m.y()));
    plots_.particle_y_mm.push(tick_.time_s, static_cast<float>(1e3 * tick_.particle_m.y()));
}

void AppCore::record_step(double deform_us, double blend_us, double haptic_us) {
    if (!measure_timing_) deform_us = blend_us = haptic_us = 0.0;
    plots_.haptic_us.push(tick_.time_s, static_cast<float>(haptic_us));
    plots_.deform_us.push(tick_.time_s, static_cast<float>(deform_us));
    plots_.blend_us.push(tick_.time_s, static_cast<float>(blend_us));
    plots_.total_us.push(tick_.time_s, static_cast<float>(haptic_us + deform_us + blend_us));
    // a running mean over about 30 steps, shown next to the n_s and substeps controls
    step_time_us_ = step_time_us_ == 0.0 ? deform_us + blend_us : 0.97 * step_time_us_ + 0.03 * (deform_us + blend_us);
}

void AppCore::run_lockstep_step() {
    const int n = lockstep_->ticks_per_step();
    const double h = lockstep_->tick_period_s();
    double haptic_us = 0.0;
    for (int k = 0; k < n; ++k) {
        ++ticks_;
        const haptics::TickRecord r = lockstep_->tick(static_cast<double>(ticks_) * h);
        haptic_us += r.compute_us;
        if (k == n - 1) take_tick(r);
    }
    const haptics::PhysicsStepReport rep = lockstep_->physics_step();
    ++steps_;
    record_tick();
    record_step(rep.deform_us, rep.blend_us + rep.refit_us, haptic_us);
}

void AppCore::advance(int physics_steps) {
    if (!lockstep_) throw std::logic_error("AppCore::advance: only the lockstep runtime advances on demand");
    if (physics_steps < 0) throw std::invalid_argument("advance: physics_steps = " + std::to_string(physics_steps) + ": must be >= 0");
    if (paused_) return;
    for (int s = 0; s < physics_steps; ++s) run_lockstep_step();
    take_view_from_world();
}

void AppCore::take_view_from_world() {
    const WorldObject& o = world_->objects.front();
    probe_state_ = o.state;
    if (lockstep_) probe_contact_ = lockstep_->last_contact();
    particles_m_ = o.state.position_m;
    orientations_ = o.state.orientation;
    group_rotations_ = o.state.group_rotation;
    surface_m_ = o.surface.positions_m;
    normals_ = o.surface.normals;
}

void AppCore::poll() {
    if (!threaded_) return;
    take_tick(threaded_->latest_tick());
    const haptics::PhysicsView& v = threaded_->latest_view();
    const bool new_step = v.step != last_view_step_;
    if (new_step) {
        last_view_step_ = v.step;
        probe_state_ = v.state;
        probe_contact_ = v.contact;
        particles_m_ = v.state.position_m;
        orientations_ = v.state.orientation;
        group_rotations_ = v.state.group_rotation;
        surface_m_ = v.surface_m;
        normals_ = v.normals;
        steps_ = threaded_->physics_steps();
    }
    const double now =
        std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
    if (now - last_rate_poll_s_ >= 0.25) {  // the statistics sort the ring: 4 times a second
        last_rate_poll_s_ = now;
        const haptics::TimingStats st = threaded_->haptic_stats();
        if (st.samples > 0 && st.period_p50_s > 0.0) {
            rate_.measured = true;
            rate_.rate_hz = 1.0 / st.period_p50_s;
            rate_.p99_period_us = 1e6 * st.period_p99_s;
            rate_.p99_jitter_us = 1e6 * (st.period_p99_s - st.nominal_period_s);
            rate_.tick_compute_us = 1e6 * st.compute_mean_s;
            rate_.overruns = static_cast<unsigned long>(st.overruns);
            plots_.rate_hz.push(tick_.time_s, static_cast<float>(rate_.rate_hz));
            plots_.p99_jitter_us.push(tick_.time_s, static_cast<float>(rate_.p99_jitter_us));
        }
    }
    if (now - last_probe_s_ >= 1.0 &&  // once a second, on the worker (tens of ms on the bunny)
        probe_state_.position_m.size() == static_cast<std::size_t>(model_copy_.num_particles())) {
        fill_probe_job();
        if (probe_worker_->submit(probe_job_)) last_probe_s_ = now;  // busy: try next frame
    }
    if (const ProbeResult& r = probe_worker_->latest(); r.job > 0 && r.generation == generation_) {
        accuracy_ = r.estimate;
        accuracy_reference_ = r.reference;
        accuracy_valid_ = true;
    }
    record_tick();
    if (new_step) {  // Fig. 8: one sample per physics step seen (a frame may skip steps, never repeat one)
        const haptics::PhysicsStepReport& r = v.report;
        const double per_step_ticks = params_.solver.dt_s * 1000.0;  // the physics thread owns the model's
        record_step(r.deform_us, r.blend_us + r.refit_us, rate_.tick_compute_us * per_step_ticks);
    }
}

void AppCore::fill_probe_job() {
    probe_job_.generation = generation_;
    probe_job_.model = model_copy_;
    probe_job_.state = probe_state_;
    probe_job_.live = params_.solver;
    probe_job_.contact.coupling = params_.coupling;
    probe_job_.contact.contact = probe_contact_;
}

void AppCore::measure_accuracy() {
    if (probe_state_.position_m.size() != static_cast<std::size_t>(model_copy_.num_particles())) return;
    fill_probe_job();
    accuracy_ = probe_.measure(probe_job_, accuracy_reference_);
    accuracy_valid_ = true;
}

double AppCore::max_surface_displacement_m() const {
    const std::vector<Vec3>& rest = object().model.rest_surface.positions;
    double d = 0.0;
    for (std::size_t i = 0; i < surface_m_.size() && i < rest.size(); ++i) d = std::max(d, (surface_m_[i] - rest[i]).norm());
    return d;
}

void AppCore::fill_draw_list(render::DrawList& out, const render::ShowFlags& show) const {
    const Model& m = object().model;
    out.show = show;
    fill_surface(out, m, surface_m_, normals_);
    if (show.displacement) color_by_displacement(out, m, surface_m_, show.displacement_scale_m);

    out.particles.resize(particles_m_.size());
    for (std::size_t i = 0; i < particles_m_.size(); ++i) {
        render::Ellipsoid& e = out.particles[i];
        e.center_m = f3(particles_m_[i]);
        const Mat3 r = orientations_[i].normalized().toRotationMatrix();
        for (int k = 0; k < 9; ++k) e.rotation[static_cast<std::size_t>(k)] = static_cast<float>(r.data()[k]);  // column-major
        e.radii_m = f3(m.radii_m[i]);
    }
    out.group_links.clear();
    for (int g = 0; g < m.num_groups(); ++g) {
        const int c = m.group_center[static_cast<std::size_t>(g)];
        for (int k = m.group_offsets[static_cast<std::size_t>(g)]; k < m.group_offsets[static_cast<std::size_t>(g) + 1]; ++k) {
            const int j = m.group_members[static_cast<std::size_t>(k)];
            if (j != c) out.group_links.push_back({f3(particles_m_[static_cast<std::size_t>(c)]), f3(particles_m_[static_cast<std::size_t>(j)])});
        }
    }
    out.strings.clear();  // only a SPIDAR-G6 has strings: motor eyelet -> grip attachment
    if (has_strings_) {
        const Mat3 r = tick_.device_orientation.normalized().toRotationMatrix();
        for (const haptics::SpidarMotor& motor : spidar_frame_.motors)
            out.strings.push_back({f3(spidar_centre_m_ + motor.position_m), f3(tick_.device_m + r * motor.grip_point_m)});
    }
    const double grip_sphere_m = tool_.grip_sphere_radius_m();  // a one-sphere tool file: its radius
    HapticMarks marks{tick_.proxy_m, grip_sphere_m > 0.0 ? grip_sphere_m : params_.coupling.proxy_radius_m,
                      tick_.device_m, tick_.force_N, tick_.contact};
    marks.contact_point_m = tick_.contact_point_m;
    marks.contact_normal = tick_.contact_normal;
    fill_haptic_marks(out, m, marks);
    fill_tool_marks(out, tool_, tick_.proxy_m, tick_.proxy_orientation, tick_.device_m, tick_.device_orientation);
    if (show.goals) {
        fill_group_goals(out, m, particles_m_, group_rotations_);
    } else {
        out.goals.clear();
        out.goal_links.clear();
    }
    out.has_ground = false;
    if (show.ground) fill_ground(out, m, rest_bounds_m_);
}

AppParams with_device_of(AppParams to, const AppParams& from) {
    to.device = from.device;
    to.trajectory = from.trajectory;
    to.press_depth_m = from.press_depth_m;
    to.press_at = from.press_at;
    to.press_at_xz_m[0] = from.press_at_xz_m[0];
    to.press_at_xz_m[1] = from.press_at_xz_m[1];
    to.spidar_frame = from.spidar_frame;
    to.spidar_port = from.spidar_port;
    to.tool = from.tool;  // what the user holds ("": each scene's own [tool])
    return to;
}

void color_by_displacement(render::DrawList& out, const Model& model, const std::vector<Vec3>& positions_m,
                           double scale_m) {
    out.surface_colors.resize(3 * positions_m.size());
    for (std::size_t i = 0; i < positions_m.size() && i < model.rest_surface.positions.size(); ++i) {
        const double d = (positions_m[i] - model.rest_surface.positions[i]).norm();
        const report::Color c = report::sequential_color(scale_m > 0.0 ? d / scale_m : 0.0);
        out.surface_colors[3 * i] = static_cast<float>(c.r) / 255.0f;
        out.surface_colors[3 * i + 1] = static_cast<float>(c.g) / 255.0f;
        out.surface_colors[3 * i + 2] = static_cast<float>(c.b) / 255.0f;
    }
}

void fill_surface(render::DrawList& out, const Model& m, const std::vector<Vec3>& positions_m,
                  const std::vector<Vec3>& normals) {
    out.surface_positions_m.resize(3 * positions_m.size());
    out.surface_normals.resize(3 * normals.size());
    for (std::size_t i = 0; i < positions_m.size(); ++i)
        for (int k = 0; k < 3; ++k) out.surface_positions_m[3 * i + static_cast<std::size_t>(k)] = static_cast<float>(positions_m[i][k]);
    for (std::size_t i = 0; i < normals.size(); ++i)
        for (int k = 0; k < 3; ++k) out.surface_normals[3 * i + static_cast<std::size_t>(k)] = static_cast<float>(normals[i][k]);
    out.surface_colors.clear();  // the one surface colour unless the caller colours it
    out.surface_triangles.resize(3 * m.rest_surface.triangles.size());
    for (std::size_t t = 0; t < m.rest_surface.triangles.size(); ++t)
        for (int k = 0; k < 3; ++k)
            out.surface_triangles[3 * t + static_cast<std::size_t>(k)] = static_cast<std::uint32_t>(m.rest_surface.triangles[t][static_cast<std::size_t>(k)]);
}

void fill_haptic_marks(render::DrawList& out, const Model& m, const HapticMarks& marks, double stretch_scale_m) {
    out.has_proxy = true;
    out.proxy_m = f3(marks.proxy_m);
    out.proxy_radius_m = static_cast<float>(marks.proxy_radius_m);
    out.has_device = true;
    out.device_m = f3(marks.device_m);
    out.force_N = f3(marks.force_N);
    out.contact = marks.contact;
    const double size = m.characteristic_length_m > 0.0 ? m.characteristic_length_m : 0.1;
    out.has_contact_normal = marks.contact && marks.contact_normal.squaredNorm() > 0.25;
    out.contact_point_m = f3(marks.contact_point_m);
    out.contact_normal = f3(marks.contact_normal.normalized());
    out.normal_length_m = static_cast<float>(0.08 * size);
    out.force_scale_m_per_N = static_cast<float>(0.1 * size);  // 1 N = a tenth of the object
    out.marker_m = static_cast<float>(0.012 * size);
    // green when slack to red at the scale's stretch: apart from the surface's colours
    const double t = stretch_scale_m > 0.0 ? std::clamp((marks.device_m - marks.proxy_m).norm() / stretch_scale_m, 0.0, 1.0) : 0.0;
    const float slack[3] = {0.15f, 0.65f, 0.2f}, taut[3] = {0.9f, 0.1f, 0.1f};
    for (int k = 0; k < 3; ++k) out.spring_rgba[k] = slack[k] + static_cast<float>(t) * (taut[k] - slack[k]);
    out.spring_rgba[3] = 1.0f;
}

}  // namespace oph::app
