// The app's core, shared by the window (op-haptics), the offscreen snapshot
// (op-haptics-cli snapshot) and the headless app-loop test. No GL, no ImGui:
//   - load a scene into a world, a device and a haptic session;
//   - the one parameter-change path the panel uses (apply()), which routes each change to
//     the cheapest safe way into the running simulation;
//   - pause, single step, reset;
//   - the latest state as a plain render::DrawList, and the live plots.
//
// Two runtimes: Threaded (haptics::ThreadedSession: a paced 1 kHz haptic thread and a
// physics thread; changes reach them through lock-free triple buffers, the mouse through
// a sequence lock) for the window, and Lockstep (haptics::HapticSession on the caller's
// thread, advanced by advance()) for snapshots and tests: same inputs, same result.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "app/core/mouse_target.hpp"
#include "app/core/plots.hpp"
#include "app/core/probe_worker.hpp"
#include "engine/world.hpp"
#include "haptics/devices/device.hpp"
#include "app/study/accuracy_probe.hpp"
#include "haptics/devices/spidar/spidar_frame.hpp"
#include "haptics/tool/tool.hpp"
#include "haptics/record/tick_log_writer.hpp"
#include "render/draw_list.hpp"

namespace oph::haptics {
struct TickRecord;
class HapticSession;
class ThreadedSession;
}  // namespace oph::haptics

namespace oph::app {

/// Everything the panel edits (SI units).
struct AppParams {
    std::string scene = "bunny";       ///< a shipped scene name or a .toml path
    CouplingDesc coupling;             ///< kind, k_f, b_f, k_c, proxy radius, shading, friction
    SolverSettings solver;             ///< stiffness, n_s, substeps, dt_s (of the touched object)
    /// The touched object's particle count N (0: the scene's own). A change rebuilds the
    /// object with N particles, at rest, and a new session (Applied::Rebuilt).
    int particles = 0;
    /// A key of the device table (haptics/devices/registry): a kind driven by a target
    /// follows the mouse; a kind that plays a path plays `trajectory`; real hardware is
    /// held by the user. Default: the simulated SPIDAR-G6 held by a mouse-driven hand.
    std::string device = "spidar-sim";
    std::string trajectory = "press";  ///< a path-playing device: "press" or a CSV path
    double press_depth_m = 0.01;       ///< depth of the built-in press below the object's top
    /// Where the built-in press comes down: false = over haptics::top_of (the highest,
    /// most central point); true = over the highest rest vertex near press_at_xz_m, a
    /// horizontal (x, z) offset from the centre of the object's rest bounds (m).
    bool press_at = false;
    double press_at_xz_m[2] = {0.0, 0.0};
    std::string spidar_frame = "X5";   ///< SPIDAR-G6 frame (assets/spidar/NAME.toml or a path)
    std::string spidar_port;           ///< real SPIDAR-G6 serial port ("" = probe)
    /// What the user holds (haptics/tool/tool.hpp): "" = the scene's [tool], else a built-in
    /// ("sphere", "capsule") or a tool file's path. A change rebuilds the session on the same
    /// world state (Applied::Rebuilt).
    std::string tool;
};

/// `to` with `from`'s device, press and tool options (device, trajectory, press depth and
/// point, SPIDAR-G6 frame and port, tool): what stays the user's when a new scene's defaults
/// come in.
AppParams with_device_of(AppParams to, const AppParams& from);

/// The surface point the built-in press starts over (see AppParams::press_at).
Vec3 press_point(const Model& model, const AppParams& params);

/// A surface of `model` (its rest triangles) at `positions_m` with `normals` into `out`'s
/// surface arrays: what the app draws of an object, for any state of it (AppCore's latest,
/// or a moment a command kept).
void fill_surface(render::DrawList& out, const Model& model, const std::vector<Vec3>& positions_m,
                  const std::vector<Vec3>& normals);

/// `out`'s surface colours from each vertex's displacement from `model`'s rest surface:
/// report::sequential_color of d / scale_m (0 at rest, the darkest at scale_m and beyond).
/// The one colouring the app's view, the snapshots and `demo` share.
void color_by_displacement(render::DrawList& out, const Model& model, const std::vector<Vec3>& positions_m,
                           double scale_m);

/// What a haptic tick shows: the proxy, the device end-point and the rendered force (SI).
struct HapticMarks {
    Vec3 proxy_m = Vec3::Zero();
    double proxy_radius_m = 0.0;
    Vec3 device_m = Vec3::Zero();
    Vec3 force_N = Vec3::Zero();
    bool contact = false;
    Vec3 contact_point_m = Vec3::Zero();  ///< in contact: the primary contact's point and
    Vec3 contact_normal = Vec3::Zero();   ///< unit normal (drawn as an arrow when set)
};
/// `marks` into `out`, with the marker size and force scale of `model` (1 N is drawn as a
/// tenth of the object), the contact normal 0.08 object sizes long, and the coupling spring
/// coloured by its stretch |u - l|: green when slack, red at stretch_scale_m and beyond.
void fill_haptic_marks(render::DrawList& out, const Model& model, const HapticMarks& marks,
                       double stretch_scale_m = 0.005);

enum class Runtime { Lockstep, Threaded };

/// How apply() took a change.
enum class Applied {
    Nothing,  ///< nothing changed
    Live,     ///< into the running session (coupling and solver: no restart)
    Rebuilt,  ///< a new session on the same world state (dt, device), or a new scene or
              ///< particle count (the object rebuilt at rest)
};

/// The haptic loop's timing (threaded runtime).
struct HapticRate {
    bool measured = false;
    double rate_hz = 0.0;        ///< 1 / median period
    double p99_period_us = 0.0;
    double p99_jitter_us = 0.0;  ///< p99 period - nominal period
    double tick_compute_us = 0.0;///< mean compute per tick
    unsigned long overruns = 0;
};

class AppCore {
public:
    explicit AppCore(Runtime runtime);
    ~AppCore();
    AppCore(const AppCore&) = delete;
    AppCore& operator=(const AppCore&) = delete;

    /// The settings a scene starts with: its coupling (the haptic constraint when it names
    /// none) and its first object's solver. Throws SceneError.
    static AppParams defaults_for(const std::string& scene);

    /// Builds world, device and session from `params` (validated first: the world stays as
    /// it was on an error). Throws SceneError, ModelError or std::invalid_argument naming the
    /// field and value.
    void load(const AppParams& params);
    /// The panel's change path. A new scene loads that scene with its own defaults; a new
    /// dt or device rebuilds the session on the current world state; coupling, stiffness,
    /// n_s and substeps go into the running session without a restart.
    Applied apply(const AppParams& params);
    /// Reloads the current parameters: the object back at rest.
    void reset();
    /// load(), with every tick of the new session recorded to `log_path` (a 1 kHz tick log
    /// and its sidecar, docs/recording.md): lossless in lockstep, through the real-time ring
    /// (drops counted) when threaded. A study's interval. std::runtime_error naming the log
    /// when it cannot be written (the scene is then loaded and runs unrecorded).
    void load_recorded(const AppParams& params, const std::string& log_path);
    /// What a recorded session ran: its log, and the haptic loop's overruns (0 in lockstep).
    struct RecordingSummary {
        haptics::TickLogSummary log;
        unsigned long overruns = 0;
    };
    /// Ends the recording: stops the session, closes the log (std::runtime_error naming it on
    /// a write error), and loads `next` (or the same parameters again), unrecorded, the object
    /// at rest.
    RecordingSummary end_recording(const AppParams* next = nullptr);
    bool recording() const { return log_ != nullptr; }
    void set_paused(bool paused);
    bool paused() const { return paused_; }
    /// One physics step while paused (Lockstep: now; Threaded: at the physics thread's next
    /// period).
    void single_step();

    /// Lockstep: runs `physics_steps` steps' worth of haptic ticks (nothing while paused).
    void advance(int physics_steps);
    /// Threaded: copies the latest tick, physics step and loop timing into the plots and
    /// the draw state. Call once per frame. (Lockstep updates them in advance().)
    void poll();

    /// The latest state as a draw list (the surface, particles, groups, proxy, device,
    /// force) with `show` as its toggles.
    void fill_draw_list(render::DrawList& out, const render::ShowFlags& show) const;

    /// The mouse's grip target (the Mouse device reads it in the haptic loop).
    MouseTarget& mouse_target() { return mouse_; }
    /// Where the grip starts: 1 cm above the object's top.
    Vec3 grip_home_m() const { return grip_home_m_; }
    /// The touched object's rest bounds (m).
    const Aabb& rest_bounds_m() const { return rest_bounds_m_; }

    const AppParams& params() const { return params_; }
    Runtime runtime() const { return runtime_; }
    /// Sessions built so far (each load, reset and session rebuild adds one).
    long generation() const { return generation_; }
    /// Loads so far (load(), reset(), a new scene or particle count: the object at rest);
    /// a rebuild on the same world state (a new rate or device) adds none.
    long loads() const { return loads_; }
    const Plots& plots() const { return plots_; }
    HapticRate haptic_rate() const { return rate_; }
    const haptics::DeviceCapabilities& device_capabilities() const { return device_->capabilities(); }
    /// The tool the session holds (params().tool resolved; the scene's when that is "").
    const haptics::ToolDesc& tool() const { return tool_; }
    /// The latest tick's torque on the user (N m; zero with the 3-DOF sphere).
    Vec3 torque_Nm() const { return tick_.torque_Nm; }
    /// The latest tick's proxy orientation (the identity with the 3-DOF sphere).
    Quat proxy_orientation() const { return tick_.proxy_orientation; }
    Quat device_orientation() const { return tick_.device_orientation; }
    /// Whether the latest tick (as poll() or advance() copied it) had the proxy in contact.
    bool in_contact() const { return tick_.contact; }
    /// Simulated time (s): the latest tick's.
    double time_s() const { return tick_.time_s; }
    long physics_steps() const { return steps_; }
    /// Mean Deform + Blend time of the last steps (µs); 0 when timing is off.
    double step_time_us() const { return step_time_us_; }
    /// Lockstep: timing is not recorded (the plots get zeros) so two runs give equal plots.
    void set_measure_timing(bool on) { measure_timing_ = on; }
    bool measure_timing() const { return measure_timing_; }
    /// The touched object (its model and the state of the latest published step).
    const WorldObject& object() const { return world_->objects.front(); }
    /// Largest distance of a surface vertex from its rest position (m), in the latest view.
    double max_surface_displacement_m() const;

    /// What accuracy costs (issue 7): the study's probe on a copy of the latest state at the
    /// live settings against a finer reference step (probe_reference(): at least 2x the live
    /// n_s and substeps, never below 64 x 16). Threaded: poll() hands a job to a low-priority
    /// worker thread once a second and takes its result lock-free; Lockstep: call
    /// measure_accuracy() (on this thread). nullptr before the first estimate.
    void measure_accuracy();
    const study::AccuracyEstimate* accuracy() const { return accuracy_valid_ ? &accuracy_ : nullptr; }
    /// The reference the shown estimate was measured against.
    const study::ProbeSettings& accuracy_reference() const { return accuracy_reference_; }

private:
    /// The probe's job from the latest copy of the model, state, solver and contact.
    void fill_probe_job();
    struct TickView {
        double time_s = 0.0;
        Vec3 device_m = Vec3::Zero(), proxy_m = Vec3::Zero(), particle_m = Vec3::Zero(), force_N = Vec3::Zero();
        Quat device_orientation = Quat::Identity();
        Quat proxy_orientation = Quat::Identity();
        Vec3 torque_Nm = Vec3::Zero();
        bool contact = false;
        Vec3 contact_point_m = Vec3::Zero(), contact_normal = Vec3::Zero();
    };
    /// Makes the device and the session on `world`; a threaded session is made but not
    /// started, so the caller may still read the world (start_session() then starts it).
    void build_session(World& world, const AppParams& params);
    /// params.tool resolved against the loaded scene's: SceneError naming the file, or
    /// ModelError naming the coupling field a tool cannot run with.
    haptics::ToolDesc tool_of(const AppParams& params, const haptics::ToolDesc& scene_tool) const;
    /// Starts the threaded session's loops (nothing for lockstep): from here on the physics
    /// thread owns the world, and this thread reads it only through the session's views.
    void start_session();
    /// The view from the world itself: lockstep, or a threaded session not yet started.
    void take_view_from_world();
    void take_tick(const haptics::TickRecord& r);
    void record_tick();  ///< force and heights: one sample per frame (threaded) or step (lockstep)
    void record_step(double deform_us, double blend_us, double haptic_us);  ///< Fig. 8: one per new step
    void run_lockstep_step();

    Runtime runtime_;
    AppParams params_;
    std::unique_ptr<World> world_;
    MouseTarget mouse_;
    std::unique_ptr<haptics::Device> device_;
    std::unique_ptr<haptics::HapticSession> lockstep_;
    std::unique_ptr<haptics::ThreadedSession> threaded_;
    std::unique_ptr<haptics::TickLogWriter> log_;  ///< load_recorded(): the session's ticks
    std::string record_path_;                      ///< the log load() opens (then cleared)
    std::string scene_path_;                       ///< the loaded scene's file
    haptics::ToolDesc scene_tool_;                 ///< the loaded scene's [tool]
    haptics::ToolDesc tool_;                       ///< the running session's tool
    Vec3 grip_home_m_ = Vec3::Zero();
    Aabb rest_bounds_m_;
    bool paused_ = false;
    bool measure_timing_ = true;
    long steps_ = 0;
    long last_view_step_ = -1;
    double step_time_us_ = 0.0;
    double last_rate_poll_s_ = -1.0;
    HapticRate rate_;
    Plots plots_;
    long ticks_ = 0;  ///< lockstep: ticks run
    Model model_copy_;  ///< the touched object's model as the UI knows it (the probe's input)
    State probe_state_;
    haptics::ContactMessage probe_contact_;
    ProbeRunner probe_;                         ///< lockstep: on this thread
    std::unique_ptr<ProbeWorker> probe_worker_; ///< threaded: its own thread
    ProbeJob probe_job_;                        ///< reused: the copy handed to the worker
    long generation_ = 0;                       ///< loads and session rebuilds so far
    long loads_ = 0;                            ///< loads that succeeded so far
    study::ProbeSettings accuracy_reference_;
    study::AccuracyEstimate accuracy_;
    bool accuracy_valid_ = false;
    double last_probe_s_ = -1.0;
    bool has_strings_ = false;
    haptics::SpidarFrame spidar_frame_;  ///< the simulated SPIDAR-G6's frame (strings)
    Vec3 spidar_centre_m_ = Vec3::Zero();
    // the latest view (copied from the session: the renderer never reads live buffers)
    TickView tick_;
    std::vector<Vec3> particles_m_, surface_m_, normals_;
    std::vector<Quat> orientations_;
    std::vector<Quat> group_rotations_;  ///< R_G of the latest step (the goals' rotation)
};


}  // namespace oph::app
