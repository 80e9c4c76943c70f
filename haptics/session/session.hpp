// A haptic session: the proxy, the coupling and a device attached to one object of a
// world, run multi-rate (method.md section 5). It has two halves that share no mutable
// data and talk through two plain messages:
//   HapticSide::tick()   - the 1 kHz body: device read, proxy update on the latest
//                          SurfaceSnapshot, force; it fills a ContactMessage;
//   PhysicsSide::step()  - the physics body: the coupling the scene asks for, from the
//                          latest ContactMessage, the OP step, blend and BVH refit into a
//                          SurfaceSnapshot.
// HapticSession runs both in lockstep on one thread (deterministic: tests, experiments);
// ThreadedSession (haptics/session/threaded_session.hpp) runs them on two threads through
// lock-free triple buffers.
#pragma once

#include <optional>
#include <vector>

#include "engine/world.hpp"
#include "haptics/proxy/bvh.hpp"
#include "haptics/devices/device.hpp"
#include "haptics/coupling/coupling.hpp"
#include "haptics/proxy/proxy.hpp"
#include "haptics/tool/tool_proxy.hpp"
#include "haptics/session/passivity.hpp"
#include "haptics/session/watchdog.hpp"

namespace oph::haptics {

/// One haptic tick, as recorded (SI units).
struct TickRecord {
    double time_s = 0.0;
    Vec3 device_m = Vec3::Zero();     ///< u
    Vec3 proxy_m = Vec3::Zero();      ///< l
    Vec3 particle_m = Vec3::Zero();   ///< the particle carrying most of the contact (out of contact the
                                      ///< last that did; before any contact the one nearest the device)
    Vec3 force_N = Vec3::Zero();      ///< rendered to the user, after the clamp
    double penetration_m = 0.0;       ///< proxy's signed distance to the surface minus radius
    bool contact = false;
    /// In contact: the primary contact's point on the surface (m) and its unit constraint
    /// normal (the direction the surface pushes the proxy); zero out of contact.
    Vec3 contact_point_m = Vec3::Zero();
    Vec3 contact_normal = Vec3::Zero();
    double compute_us = 0.0;          ///< this tick's compute time
    Quat device_orientation = Quat::Identity();  ///< the grip's pose (6-DOF devices; the app draws strings)
    double force_gain = 1.0;          ///< the physics watchdog's gain on the force (haptics/session/watchdog.hpp)
    /// This tick's device reading was refused (not finite, or farther from the last accepted
    /// one than a hand can move in the time between): the last accepted reading was held.
    bool reading_rejected = false;
    bool reading_nonfinite = false;   ///< ... because it was not finite (NaN or ±Inf)
    double passivity_energy_J = 0.0;  ///< the passivity observer's E: energy the user put in so far
    double passivity_damping_Ns_per_m = 0.0;  ///< the passivity controller's damper this tick (0: passive)
    /// The device's reading as read, before the check (device_m is what the tick used): with
    /// reading_valid, what a replay feeds back to reproduce the run (haptics/record/).
    Vec3 reading_m = Vec3::Zero();
    bool reading_valid = true;
    /// A 6-DOF tool's torque on the user (N m, after the clamp) and its proxy's orientation;
    /// zero and the identity with the 3-DOF sphere.
    Vec3 torque_Nm = Vec3::Zero();
    Quat proxy_orientation = Quat::Identity();
    int tool_contacts = 0;            ///< the tool's contacts carrying a push this tick
};

/// Receives each tick's record on the ticking thread, right after the tick (a recorder).
/// Runs inside the 1 kHz loop: must not allocate, lock, log or block.
class TickSink {
public:
    virtual ~TickSink() = default;
    virtual void on_tick(const TickRecord& record) noexcept = 0;
};

/// One physics step, timed by phase (the paper's Fig. 8 breakdown).
struct PhysicsStepReport {
    WorldStepReport world;
    double deform_us = 0.0;  ///< the OP step with the coupling
    double blend_us = 0.0;   ///< skinning the touched surface
    double refit_us = 0.0;   ///< refitting its bounding-volume hierarchy
    /// The step left the touched object non-finite or deformed beyond kGuardDeformation_sizes:
    /// the state before it was restored, at rest (velocities zeroed), and the step counted.
    bool restored = false;
};

struct SessionSettings {
    CouplingDesc coupling;
    /// What the user holds (haptics/tool/tool.hpp): the built-in sphere is the 3-DOF proxy of
    /// radius coupling.proxy_radius_m; any other tool is simulated by the 6-DOF ToolProxy and
    /// renders a torque as well (with the force-based coupling).
    ToolDesc tool;
    double haptic_rate_hz = 1000.0;
    int object = 0;                   ///< which object of the world is touched
    /// The fastest a hand moves the grip (m/s): a reading farther from the last accepted one
    /// than this speed times the time since is refused and the last accepted one held, so a
    /// glitch of one or a few ticks never reaches the coupling; a real move is accepted as
    /// soon as that time has passed (a 5 cm jump after 5 ms). Human hands stay below ~3 m/s.
    double max_device_speed_mps = 10.0;
    /// The passivity controller at the user's port (haptics/session/passivity.hpp): on for
    /// people; the paper experiment switches it off to keep the paper's baseline.
    PassivitySettings passivity;
    /// The physics guard (PhysicsSide::guard): on for people; the paper experiment switches it
    /// off, so its diverging baseline diverges as the paper's did.
    bool physics_guard = true;
    /// Blend and publish the surface's normals every physics step (the app draws them). Off
    /// (headless runs), they are blended only while the coupling's force shading reads them:
    /// on the 117,570-vertex bunny-dense, Blend and publish 4.9 -> 2.8 ms a step.
    bool publish_normals = true;
};

/// The physics guard's bound: a particle farther than this many object sizes
/// (Model::characteristic_length_m, the rest bounding-box diagonal) from the object's best
/// rigid placement (max_deformation) means the step diverged: no material folds that far.
inline constexpr double kGuardDeformation_sizes = 1.0;

/// Physics side -> haptic side, every physics step. Sized once; copying it into a slot of
/// the same size allocates nothing.
struct SurfaceSnapshot {
    std::vector<Vec3> positions_m;    ///< blended surface
    std::vector<Vec3> normals;        ///< of positions_m only while normals_current
    bool normals_current = true;      ///< false: not blended this step (read as none)
    std::vector<Vec3> particles_m;    ///< particle positions (for the records)
    Bvh bvh;                          ///< built on the rest triangles, refitted
    long step = 0;                    ///< the physics step that published it (every step, asleep or not)
    long version = -1;                ///< which blend of the surface it holds (PhysicsSide's count)
};

/// The settings as held: a tool of one sphere on the grip sets the 3-DOF proxy's radius.
SessionSettings with_grip_sphere(SessionSettings settings);

/// The 6-DOF proxy's settings for a coupling (its k_f and k_t are the proxy's metric) at a
/// haptic rate (Hz: a stranded tool's release, kStrandedRelease_s, in ticks).
ToolProxySettings tool_proxy_settings_of(const CouplingDesc& coupling, double haptic_rate_hz);

/// "" or what stops this tool from being held with this coupling (its parts, the torque
/// settings, a coupling kind a tool cannot use yet).
std::string tool_coupling_problem(const ToolDesc& tool, const CouplingDesc& coupling);

/// "" or the problem ("field = value: expected").
std::string session_problem(const SessionSettings& s, const World& world);

/// How long a proxy may be held against the object while the device is outside it (s).
inline constexpr double kStrandedRelease_s = 0.01;

/// The proxy settings a coupling description implies (skin ε = min(10 µm, r/10)) at a haptic
/// rate (Hz: the stranded proxy's release, kStrandedRelease_s, in ticks).
ProxySettings proxy_settings_of(const CouplingDesc& coupling, double haptic_rate_hz);

class HapticSide {
public:
    HapticSide(const Model& model, Device& device, const SessionSettings& settings,
               const SurfaceSnapshot& first);
    /// One tick at time t against `surface`. Allocates nothing.
    TickRecord tick(double time_s, const SurfaceSnapshot& surface, ContactMessage& out);
    const Proxy& proxy() const { return proxy_; }
    /// The reading taken when the side was made (time 0), which the first tick moves from.
    const DeviceSample& first_reading() const { return first_reading_; }
    const Vec3& force_N() const { return force_N_; }
    void set_coupling(const CouplingDesc& coupling);
    /// The physics watchdog: fed whenever the snapshot's step changes; when the physics side
    /// stops publishing, the force ramps to zero (timeout max(20 ms, 1.5 physics steps), then
    /// 25 ms) and back when it resumes.
    const Watchdog& watchdog() const { return watchdog_; }
    const PassivityController& passivity() const { return passivity_; }
    /// The 6-DOF tool's proxy (nullptr with the 3-DOF sphere).
    const ToolProxy* tool_proxy() const { return tool_proxy_ ? &*tool_proxy_ : nullptr; }
    const Vec3& torque_Nm() const { return torque_Nm_; }
    /// Device readings refused so far (not finite, or an impossible jump).
    long rejected_readings() const { return rejected_readings_; }

private:
    /// Whether `p` (m) can be the grip `t` (s) after the last accepted reading.
    bool plausible(const Vec3& p, double t) const;
    /// The 6-DOF tool's part of a tick: its proxy, the torque, the contacts' shares of `force`.
    void tick_tool(double h, double gain, ContactMessage& out, TickRecord& record);
    const Model& model_;
    Device& device_;
    DeviceSample first_reading_;
    SessionSettings settings_;
    Proxy proxy_;
    std::optional<ToolProxy> tool_proxy_;  ///< a 6-DOF tool's proxy (none for the 3-DOF sphere)
    Quat previous_tool_q_ = Quat::Identity();
    Quat previous_device_q_ = Quat::Identity();
    Vec3 torque_Nm_ = Vec3::Zero();
    Watchdog watchdog_;
    PassivityController passivity_;
    long last_step_ = 0;
    Vec3 force_N_ = Vec3::Zero();
    Vec3 device_m_ = Vec3::Zero();
    Quat device_orientation_ = Quat::Identity();
    Vec3 previous_proxy_m_ = Vec3::Zero();
    Vec3 previous_device_m_ = Vec3::Zero();
    double previous_time_s_ = 0.0;    ///< time of the last tick (s): the velocities' interval
    double accepted_time_s_ = 0.0;    ///< time of the last accepted device reading (s)
    long rejected_readings_ = 0;
    bool closed_surface_ = false;     ///< the touched surface has an inside (Proxy::set_closed_surface)
    int record_particle_ = 0;         ///< the particle the tick records (TickRecord::particle_m)
    const std::vector<Vec3> no_normals_;  ///< what the proxy reads when a snapshot's normals are not current
};

class PhysicsSide {
public:
    PhysicsSide(World& world, const SessionSettings& settings);
    /// One physics step with the coupling of `contact`, then blend and publish into `out`
    /// (sized by make_snapshot): copied and refitted only when `out` does not already hold
    /// the current blend (SurfaceSnapshot::version; a sleeping object's). Allocates nothing.
    PhysicsStepReport step(const ContactMessage& contact, SurfaceSnapshot& out);
    /// A snapshot of the current surface, with its BVH built (allocates: call once).
    SurfaceSnapshot make_snapshot();
    void set_coupling(const CouplingDesc& coupling) { settings_.coupling = coupling; }
    WorldObject& object() { return world_.objects[static_cast<std::size_t>(settings_.object)]; }
    /// Steps whose result the guard refused (non-finite or diverged) and undid.
    long guard_restores() const { return guard_restores_; }

private:
    /// After a step: keeps the state as the last good one, or restores that one at rest.
    /// True when it restored.
    bool guard();
    World& world_;
    SessionSettings settings_;
    std::optional<CouplingSet> couplings_;  ///< one of every kind: a live change allocates nothing
    std::vector<StepInput> inputs_;       ///< one per world object, sized once
    long steps_ = 0;
    State last_good_;                     ///< the touched object after the last good step (sized once)
    long guard_restores_ = 0;
    long surface_version_ = 0;            ///< blends of the touched surface so far (SurfaceSnapshot::version)
};

class HapticSession {
public:
    /// The world must outlive the session; its object `settings.object` is touched. The
    /// physics rate may be any rate up to the haptic rate (10 haptic ticks per 100 Hz step;
    /// at 300 Hz a step every 3 or 4 ticks).
    HapticSession(World& world, Device& device, const SessionSettings& settings);

    /// One haptic tick at time t. Allocates nothing.
    TickRecord tick(double time_s);
    /// One physics step of the touched object (others are stepped too). Allocates nothing.
    PhysicsStepReport physics_step();

    /// Runs `seconds` of simulated time: ticks at the haptic rate, and physics step k at the
    /// first tick at or after time k dt (counting every physics_step() so far). Records every tick (and step) when given (reserved first).
    void run_lockstep(double seconds, std::vector<TickRecord>* out = nullptr,
                      std::vector<PhysicsStepReport>* steps = nullptr);

    int ticks_per_step() const { return ticks_per_step_; }
    double tick_period_s() const { return 1.0 / settings_.haptic_rate_hz; }
    double time_s() const { return time_s_; }
    const Proxy& proxy() const { return haptic_.proxy(); }
    /// A 6-DOF tool's proxy (nullptr with the 3-DOF sphere).
    const ToolProxy* tool_proxy() const { return haptic_.tool_proxy(); }
    const DeviceSample& first_reading() const { return haptic_.first_reading(); }
    const Vec3& force_N() const { return haptic_.force_N(); }
    const SessionSettings& settings() const { return settings_; }
    /// The latest tick's contact message (what the next physics step couples to).
    const ContactMessage& last_contact() const { return contact_; }
    /// Physics steps the guard undid (PhysicsSide::guard_restores).
    long guard_restores() const { return physics_.guard_restores(); }
    /// Changes the coupling live (kind, k_f, k_c, ...): validated, wakes the object.
    void set_coupling(const CouplingDesc& coupling);
    WorldObject& object() { return physics_.object(); }
    /// Every tick from now on is also given to `sink` (nullptr: none). It must outlive the
    /// session or be unset first.
    void set_tick_sink(TickSink* sink) { sink_ = sink; }

private:
    SessionSettings settings_;
    PhysicsSide physics_;
    SurfaceSnapshot surface_;
    HapticSide haptic_;
    ContactMessage contact_;
    int ticks_per_step_ = 10;
    long steps_ = 0;                  ///< physics steps run so far
    double time_s_ = 0.0;
    long ticks_ = 0;
    TickSink* sink_ = nullptr;
};

/// Ticks per physics step for a world object and a haptic rate, rounded to a whole number
/// (exact when the physics rate divides the haptic rate).
int ticks_per_step(const World& world, const SessionSettings& settings);

/// The highest surface point of an object's rest surface nearest its vertical axis: where
/// the built-in "press" motion starts.
Vec3 top_of(const Model& model);

}  // namespace oph::haptics
