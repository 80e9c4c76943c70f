#include "haptics/session/session.hpp"

#include "haptics/devices/force_safety.hpp"
#include "haptics/proxy/contact_binding.hpp"

#include <algorithm>

#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace oph::haptics {

ProxySettings proxy_settings_of(const CouplingDesc& c, double haptic_rate_hz) {
    ProxySettings p;
    // a stranded proxy is released after 10 ms (proxy.hpp), well inside the 50 ms in which
    // the force must fall once the device is outside the object
    p.release_after_ticks = std::max(1, static_cast<int>(std::ceil(kStrandedRelease_s * haptic_rate_hz)));
    p.radius_m = c.proxy_radius_m;
    p.skin_m = std::min(1e-5, 0.1 * c.proxy_radius_m);  // ε: kept outside the surface
    p.force_shading = c.force_shading;
    p.friction_static = c.friction_static;
    p.friction_dynamic = c.friction_dynamic;
    return p;
}

SessionSettings with_grip_sphere(SessionSettings s) {
    if (const double r = s.tool.grip_sphere_radius_m(); r > 0.0) s.coupling.proxy_radius_m = r;
    return s;
}

ToolProxySettings tool_proxy_settings_of(const CouplingDesc& c, double haptic_rate_hz) {
    ToolProxySettings t;
    t.release_after_ticks = std::max(1, static_cast<int>(std::ceil(kStrandedRelease_s * haptic_rate_hz)));  // as the proxy's
    t.skin_m = std::min(1e-5, 0.1 * c.proxy_radius_m);  // the 3-DOF proxy's ε
    t.k_f_N_per_m = c.k_f_N_per_m;
    t.k_t_Nm_per_rad = c.k_t_Nm_per_rad;
    return t;
}

std::string tool_coupling_problem(const ToolDesc& tool, const CouplingDesc& c) {
    if (tool.three_dof()) return "";
    std::ostringstream o;
    if (const std::string e = tool_problem(tool); !e.empty()) return "tool '" + tool.name + "': " + e;
    if (const std::string e = tool_proxy_settings_problem(tool_proxy_settings_of(c, 1000.0)); !e.empty())
        return "tool proxy: " + e;
    if (!(c.max_torque_Nm > 0.0)) {
        o << "coupling.max_torque_Nm = " << c.max_torque_Nm << ": must be > 0";
        return o.str();
    }
    if (!(c.b_t_Nms_per_rad >= 0.0)) {
        o << "coupling.b_t_Nms_per_rad = " << c.b_t_Nms_per_rad << ": must be >= 0";
        return o.str();
    }
    return "";
}

std::string session_problem(const SessionSettings& s, const World& world) {
    std::ostringstream o;
    if (s.object < 0 || s.object >= static_cast<int>(world.objects.size())) {
        o << "object = " << s.object << ": the world has " << world.objects.size() << " objects";
        return o.str();
    }
    if (!(s.haptic_rate_hz >= 100.0 && s.haptic_rate_hz <= 20000.0)) {
        o << "haptic_rate_hz = " << s.haptic_rate_hz << ": must be in [100, 20000]";
        return o.str();
    }
    const double dt = world.objects[static_cast<std::size_t>(s.object)].model.solver.dt_s;
    if (!(dt > 0.0 && dt <= kMaxHapticPhysicsDt_s * (1.0 + 1e-9))) {
        o << "object " << s.object << " dt_s = " << dt << ": a haptic session needs dt_s <= "
          << kMaxHapticPhysicsDt_s << " s (physics >= 50 Hz), so the watchdog zeroes the force within 50 ms";
        return o.str();
    }
    // any physics rate up to the haptic rate (a step may fall between two ticks: the
    // lockstep session steps at the first tick at or after each step's time)
    if (dt * s.haptic_rate_hz < 1.0 - 1e-9) {
        o << "haptic_rate_hz = " << s.haptic_rate_hz << ": must be at least the physics rate " << 1.0 / dt
          << " Hz (solver.dt_s = " << dt << " s)";
        return o.str();
    }
    const CouplingDesc& c = s.coupling;
    if (!(s.max_device_speed_mps > 0.0 && s.max_device_speed_mps <= 1e3)) {
        o << "max_device_speed_mps = " << s.max_device_speed_mps << ": must be in (0, 1000] m/s";
        return o.str();
    }
    if (!(c.k_f_N_per_m > 0.0)) return "coupling.k_f_N_per_m must be > 0";
    if (!(c.k_c >= 0.0 && c.k_c <= 1.0)) return "coupling.k_c must be in [0, 1]";
    if (!(c.k_r >= 0.0 && c.k_r <= 1.0)) return "coupling.k_r must be in [0, 1]";
    if (!(c.max_force_N > 0.0)) return "coupling.max_force_N must be > 0";
    if (!(s.passivity.max_damping_Ns_per_m > 0.0 && s.passivity.max_damping_Ns_per_m <= 1e4)) {
        o << "passivity.max_damping_Ns_per_m = " << s.passivity.max_damping_Ns_per_m << ": must be in (0, 10000] N s/m";
        return o.str();
    }
    if (const std::string e = proxy_settings_problem(proxy_settings_of(with_grip_sphere(s).coupling, s.haptic_rate_hz));
        !e.empty())
        return "proxy: " + e;
    if (const std::string e = tool_coupling_problem(s.tool, c); !e.empty()) return e;
    return "";
}

int ticks_per_step(const World& world, const SessionSettings& s) {
    return static_cast<int>(std::lround(world.objects[static_cast<std::size_t>(s.object)].model.solver.dt_s *
                                        s.haptic_rate_hz));
}

// ---- the haptic side ------------------------------------------------------------------------

namespace {

// timeout max(20 ms, 1.5 dt) <= 30 ms for the dt session_problem allows, then the 15 ms ramp
// and at most kMaxSafetyLag_s of the device's rate limit: <= 50 ms (watchdog.hpp)
WatchdogSettings watchdog_for(const Model& model) {
    WatchdogSettings w;
    w.timeout_s = std::max(w.timeout_s, 1.5 * std::min(model.solver.dt_s, kMaxHapticPhysicsDt_s));
    static_assert(1.5 * kMaxHapticPhysicsDt_s + WatchdogSettings{}.ramp_down_s + kMaxSafetyLag_s <=
                  kWatchdogZeroBound_s + 1e-12);
    return w;
}

}  // namespace

HapticSide::HapticSide(const Model& model, Device& device, const SessionSettings& settings,
                       const SurfaceSnapshot& first_surface)
    : model_(model),
      device_(device),
      settings_(with_grip_sphere(settings)),
      proxy_(proxy_settings_of(settings_.coupling, settings_.haptic_rate_hz)),
      watchdog_(watchdog_for(model), 0.0),
      passivity_(settings.passivity),
      last_step_(first_surface.step) {
    const DeviceSample first = first_reading_ = device_.read(0.0);
    if (!first.position_m.allFinite())  // nothing to hold yet: refuse to start rather than spread a NaN
        throw std::invalid_argument("session: the first reading of device '" + device_.capabilities().name +
                                    "' is not finite");
    device_m_ = previous_device_m_ = first.position_m;
    closed_surface_ = closed_surface(model.rest_surface.triangles);
    double nearest_m2 = std::numeric_limits<double>::infinity();  // the record's first particle
    for (int i = 0; i < model.num_particles(); ++i) {
        const double d2 = (first_surface.particles_m[static_cast<std::size_t>(i)] - first.position_m).squaredNorm();
        if (d2 < nearest_m2) nearest_m2 = d2, record_particle_ = i;
    }
    proxy_.set_closed_surface(closed_surface_);
    proxy_.reset(first.position_m);
    previous_proxy_m_ = first.position_m;
    if (!settings_.tool.three_dof()) {
        const Quat q = first.orientation.coeffs().allFinite() ? first.orientation.normalized() : Quat::Identity();
        device_orientation_ = previous_device_q_ = previous_tool_q_ = q;
        tool_proxy_.emplace(settings_.tool, tool_proxy_settings_of(settings_.coupling, settings_.haptic_rate_hz));
        tool_proxy_->set_closed_surface(closed_surface_);
        tool_proxy_->reset(first.position_m, q);
    }
}

void HapticSide::set_coupling(const CouplingDesc& coupling) {
    settings_.coupling = coupling;
    if (const double r = settings_.tool.grip_sphere_radius_m(); r > 0.0) settings_.coupling.proxy_radius_m = r;
    proxy_.configure(proxy_settings_of(settings_.coupling, settings_.haptic_rate_hz));  // keeps its contacts
    if (tool_proxy_) tool_proxy_->configure(tool_proxy_settings_of(settings_.coupling, settings_.haptic_rate_hz));
}

bool HapticSide::plausible(const Vec3& p, double t) const {
    if (!p.allFinite()) return false;
    const double reach_m = settings_.max_device_speed_mps * std::max(t - accepted_time_s_, 0.0) + 1e-4;  // + 0.1 mm
    return (p - device_m_).squaredNorm() <= reach_m * reach_m;
}

TickRecord HapticSide::tick(double t, const SurfaceSnapshot& surf, ContactMessage& msg) {
    const auto t0 = std::chrono::steady_clock::now();
    // the velocities over the time since the last tick (a late tick must not inflate the
    // damper's term); the nominal period for the first tick or a clock that did not advance
    const double h = t > previous_time_s_ ? t - previous_time_s_ : 1.0 / settings_.haptic_rate_hz;
    const DeviceSample s = device_.read(t);
    const bool rejected = s.valid && !plausible(s.position_m, t);
    if (rejected) ++rejected_readings_;
    if (s.valid && !rejected) {
        device_m_ = s.position_m;
        device_orientation_ = s.orientation.coeffs().allFinite() ? s.orientation : device_orientation_;
        accepted_time_s_ = t;
    }
    if (tool_proxy_) {
        tool_proxy_->update(surf.positions_m, model_.rest_surface.triangles, surf.bvh, device_m_, device_orientation_,
                            surf.version);
    } else {
        // normals not blended this step are none: the proxy shades only with current ones
        proxy_.update(surf.positions_m, surf.normals_current ? surf.normals : no_normals_,
                      model_.rest_surface.triangles, surf.bvh, device_m_);
    }
    const Vec3 l = tool_proxy_ ? tool_proxy_->position() : proxy_.position();
    // released to the device: no damper kick
    if (tool_proxy_ ? tool_proxy_->escaped() : proxy_.escaped()) {
        previous_proxy_m_ = l;
        if (tool_proxy_) previous_tool_q_ = tool_proxy_->orientation();
    }
    const Vec3 u_dot = (device_m_ - previous_device_m_) / h;
    const Vec3 l_dot = (l - previous_proxy_m_) / h;
    const CouplingDesc& c = settings_.coupling;
    // F_user = k_f (l - u) - b_f (u̇ - l̇), clamped to the device and the scene, never zeroed;
    // scaled by the watchdog's gain (1 while the physics side publishes)
    // plus the passivity controller's damper when the coupling has created energy
    const bool touching = tool_proxy_ ? tool_proxy_->in_contact() : proxy_.in_contact();
    const Vec3 f = c.k_f_N_per_m * (l - device_m_) - c.b_f_Ns_per_m * (u_dot - l_dot) +
                   passivity_.update(force_N_, device_m_ - previous_device_m_, h, touching, torque_Nm_,
                                     quat_log_short(device_orientation_ * previous_device_q_.conjugate()));
    if (surf.step != last_step_) {
        last_step_ = surf.step;
        watchdog_.feed(t);
    }
    const double gain = watchdog_.update(t);
    force_N_ = gain * clamp_force(f, std::min(c.max_force_N, device_.capabilities().max_force_N));
    TickRecord r;
    msg.tool_contacts = 0;
    if (tool_proxy_) {
        tick_tool(h, gain, msg, r);
        device_.set_wrench(force_N_, torque_Nm_);
    } else {
        device_.set_force(force_N_);
    }
    previous_device_m_ = device_m_;
    previous_proxy_m_ = l;
    previous_time_s_ = t;

    msg.contact = touching;
    msg.proxy_m = l;
    msg.device_m = device_m_;
    msg.force_N = force_N_;
    r.time_s = t;
    r.device_m = device_m_;
    r.device_orientation = device_orientation_;
    r.proxy_m = l;
    r.force_N = force_N_;
    r.force_gain = gain;
    r.reading_rejected = rejected;
    r.reading_nonfinite = rejected && !s.position_m.allFinite();
    r.passivity_energy_J = passivity_.energy_J();
    r.passivity_damping_Ns_per_m = passivity_.damping_Ns_per_m();
    r.reading_m = s.position_m;
    r.reading_valid = s.valid;
    r.contact = msg.contact;
    if (!tool_proxy_) {
        r.penetration_m = proxy_.penetration(surf.positions_m, surf.bvh);
        if (msg.contact) {
            const ProxyContact& pc = proxy_.primary_contact();
            msg.triangle = pc.triangle;
            msg.barycentric = pc.barycentric;
            msg.point_m = pc.point;
            r.contact_point_m = pc.point;
            r.contact_normal = pc.normal;
        }
    }
    if (msg.contact) {
        const ContactBinding b = bind_contact(model_, msg.triangle, msg.barycentric);
        double best = -1.0;
        for (int k = 0; k < b.count; ++k)
            if (b.weight[k] > best) {
                best = b.weight[k];
                record_particle_ = b.particle[k];
            }
    }
    // the particle carrying the contact, or out of contact the last one that did (at first the
    // one nearest the device): O(1) per tick, not a scan of every particle
    r.particle_m = surf.particles_m[static_cast<std::size_t>(record_particle_)];
    r.compute_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    return r;
}

static_assert(kMaxToolContacts <= kMaxMessageToolContacts, "a message carries every contact a tool keeps");

void HapticSide::tick_tool(double h, double gain, ContactMessage& msg, TickRecord& r) {
    const ToolProxy& tp = *tool_proxy_;
    const CouplingDesc& c = settings_.coupling;
    const Quat q_l = tp.orientation();
    // τ = k_t log(q_l q_u⁻¹) - b_t (ω_u - ω_l), the angular velocities over the tick
    const Vec3 w_u = quat_log_short(device_orientation_ * previous_device_q_.conjugate()) / h;
    const Vec3 w_l = quat_log_short(q_l * previous_tool_q_.conjugate()) / h;
    const Vec3 tau = c.k_t_Nm_per_rad * quat_log_short(q_l * device_orientation_.conjugate()) - c.b_t_Nms_per_rad * (w_u - w_l);
    // the device's own torque limit where it renders torque (a forces-only device ignores it)
    const double device_max = device_.capabilities().max_torque_Nm;
    torque_Nm_ = gain * clamp_force(tau, device_max > 0.0 ? std::min(c.max_torque_Nm, device_max) : c.max_torque_Nm);
    previous_device_q_ = device_orientation_;
    previous_tool_q_ = q_l;
    // each contact's push, by the minimum-norm spread over the touching contacts: μ_i along its
    // own normal, so that the object is pushed by the wrench the user feels (the contacts' r × F
    // is the torque). At the proxy's solution Σ μ_i n_i is the spring's force; the clamp and the
    // watchdog's gain scale it down, never up (contacts that oppose, a tool jammed between two
    // walls, keep their own size instead of being scaled to a small sum)
    double total = 0.0;
    Vec3 pushed = Vec3::Zero();
    for (int i = 0; i < tp.num_contacts(); ++i) {
        total += tp.contact(i).share;
        pushed += tp.contact(i).share * tp.contact(i).normal;
    }
    const double scale = pushed.norm() > 0.0 ? std::min(1.0, force_N_.norm() / pushed.norm()) : 0.0;
    int n = 0;
    for (int i = 0; i < tp.num_pairs() && total > 0.0; ++i) {
        const ToolContact tc = tp.merged(i);  // a line contact's two rows as one
        if (!(tc.share > 0.0)) continue;
        ToolContactShare& share = msg.tool[static_cast<std::size_t>(n++)];
        share.triangle = tc.triangle;
        share.barycentric = tc.barycentric;
        share.point_m = tc.point_m;
        share.axis_point_m = tc.axis_point_m;
        share.share = tc.share / total;
        share.force_N = scale * tc.share * tc.normal;
    }
    msg.tool_contacts = n;
    msg.proxy_orientation = q_l;
    msg.device_orientation = device_orientation_;
    r.tool_contacts = n;
    r.torque_Nm = torque_Nm_;
    r.proxy_orientation = q_l;
    r.penetration_m = tp.penetration_m();
    if (tp.in_contact()) {
        const ToolContact& pc = tp.contact(tp.primary_contact());
        msg.triangle = pc.triangle;
        msg.barycentric = pc.barycentric;
        msg.point_m = pc.point_m;
        r.contact_point_m = pc.point_m;
        r.contact_normal = pc.normal;
    }
}

// ---- the physics side -----------------------------------------------------------------------

PhysicsSide::PhysicsSide(World& world, const SessionSettings& settings) : world_(world), settings_(settings) {
    if (const std::string p = session_problem(settings, world); !p.empty()) throw ModelError("session: " + p);
    world_.needs_surface = true;  // the proxy touches the surface
    couplings_.emplace(object().model);
    inputs_.assign(world_.objects.size(), StepInput{});
    last_good_ = object().state;
}

bool PhysicsSide::guard() {
    WorldObject& o = object();
    const bool good = all_finite(o.state) &&
                      max_deformation(o.model, o.state) <= kGuardDeformation_sizes * o.model.characteristic_length_m;
    if (good) {
        last_good_ = o.state;  // equal sizes: no allocation
        return false;
    }
    o.state = last_good_;
    // at rest: the energy that made it diverge is removed, not replayed into the next step
    for (Vec3& v : o.state.velocity_mps) v.setZero();
    for (Vec3& w : o.state.angular_velocity) w.setZero();
    o.surface_stale = true;
    ++guard_restores_;
    return true;
}

SurfaceSnapshot PhysicsSide::make_snapshot() {
    WorldObject& o = object();
    blend(o.model, o.state, o.surface);
    o.surface_stale = false;
    ++surface_version_;
    SurfaceSnapshot s;
    s.version = surface_version_;
    s.positions_m = o.surface.positions_m;
    s.normals = o.surface.normals;
    s.particles_m = o.state.position_m;
    s.bvh.build(s.positions_m, o.model.rest_surface.triangles);
    s.step = steps_;
    return s;
}

PhysicsStepReport PhysicsSide::step(const ContactMessage& contact, SurfaceSnapshot& out) {
    using clock = std::chrono::steady_clock;
    const auto t0 = clock::now();
    WorldObject& o = object();
    StepInput in;
    couplings_->of(settings_.coupling.kind).prepare(o.model, settings_.coupling, contact, in);
    inputs_[static_cast<std::size_t>(settings_.object)] = in;  // only the touched object
    PhysicsStepReport report;
    report.world = step_world(world_, inputs_);
    ++steps_;
    if (settings_.physics_guard) report.restored = guard();
    const auto t1 = clock::now();
    auto t2 = t1, t3 = t1;
    // the normals only where something reads them: drawn, or the coupling's force shading
    const bool normals = settings_.publish_normals || settings_.coupling.force_shading;
    if (o.surface_stale || (normals && !o.surface.normals_current)) {
        blend(o.model, o.state, o.surface, normals);
        o.surface_stale = false;
        ++surface_version_;
    }
    t2 = clock::now();
    // publish the current surface into `out` unless `out` already holds it: under the
    // threaded session `out` is whichever triple-buffer slot came back, which may hold a
    // surface two publishes old, so a sleeping object's surface is copied (and refitted) into
    // each slot once, then no more. Equal sizes: these copies allocate nothing.
    if (out.version != surface_version_) {
        out.positions_m = o.surface.positions_m;
        out.normals_current = o.surface.normals_current;
        if (out.normals_current) out.normals = o.surface.normals;
        out.particles_m = o.state.position_m;
        out.bvh.refit(out.positions_m);
        out.version = surface_version_;
    }
    t3 = clock::now();
    out.step = steps_;  // also when asleep: the haptic side's watchdog sees the physics is alive
    report.deform_us = std::chrono::duration<double, std::micro>(t1 - t0).count();
    report.blend_us = std::chrono::duration<double, std::micro>(t2 - t1).count();
    report.refit_us = std::chrono::duration<double, std::micro>(t3 - t2).count();
    return report;
}

// ---- lockstep ---------------------------------------------------------------------------------

HapticSession::HapticSession(World& world, Device& device, const SessionSettings& settings)
    : settings_(settings),
      physics_(world, settings),
      surface_(physics_.make_snapshot()),
      haptic_(physics_.object().model, device, settings, surface_),
      ticks_per_step_(haptics::ticks_per_step(world, settings)) {}

void HapticSession::set_coupling(const CouplingDesc& coupling) {
    SessionSettings s = settings_;
    s.coupling = coupling;
    if (const std::string p = proxy_settings_problem(proxy_settings_of(coupling, settings_.haptic_rate_hz)); !p.empty())
        throw ModelError("session: proxy: " + p);
    if (const std::string p = tool_coupling_problem(settings_.tool, coupling); !p.empty()) throw ModelError("session: " + p);
    settings_ = s;
    haptic_.set_coupling(coupling);
    physics_.set_coupling(coupling);
    wake(object());
}

TickRecord HapticSession::tick(double t) {
    time_s_ = t;
    ++ticks_;
    const TickRecord r = haptic_.tick(t, surface_, contact_);
    if (sink_) sink_->on_tick(r);
    return r;
}

PhysicsStepReport HapticSession::physics_step() {
    ++steps_;
    return physics_.step(contact_, surface_);
}

void HapticSession::run_lockstep(double seconds, std::vector<TickRecord>* out,
                                 std::vector<PhysicsStepReport>* steps) {
    const long ticks = std::lround(seconds * settings_.haptic_rate_hz);
    if (out) out->reserve(out->size() + static_cast<std::size_t>(ticks));
    if (steps) steps->reserve(steps->size() + static_cast<std::size_t>(ticks / ticks_per_step_ + 1));
    const double h = tick_period_s();
    const double dt = physics_.object().model.solver.dt_s;
    for (long i = 0; i < ticks; ++i) {
        const long n = ticks_ + 1;
        const TickRecord r = tick(static_cast<double>(n) * h);
        if (out) out->push_back(r);
        // step k is due at time k dt; it runs at the first tick at or after that time (in
        // tick units, with a tolerance for round-off, so a whole ratio steps every ratio ticks)
        if (static_cast<double>(steps_ + 1) * dt <= (static_cast<double>(n) + 1e-6) * h) {
            const PhysicsStepReport p = physics_step();
            if (steps) steps->push_back(p);
        }
    }
}

Vec3 top_of(const Model& m) {
    const Aabb b = bounds(m.rest_surface.positions);
    const double tol = 1e-3 * b.diagonal();
    Vec3 best = m.rest_surface.positions.front();
    double best_r = 1e300;
    for (const Vec3& v : m.rest_surface.positions) {
        if (v.y() < b.hi.y() - 0.05 * b.size().y()) continue;  // the top 5 %
        const double r = std::hypot(v.x() - b.center().x(), v.z() - b.center().z());
        // prefer the highest, then the most central, point
        if (v.y() > best.y() + tol || (std::abs(v.y() - best.y()) <= tol && r < best_r)) {
            best = v;
            best_r = r;
        }
    }
    return best;
}

}  // namespace oph::haptics
