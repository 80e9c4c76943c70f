// The multi-rate runtime (method.md section 5): the haptic side on its own thread, paced at
// the haptic rate (1 kHz default), and the physics side on another, at the physics rate.
// They exchange plain-data messages through lock-free triple buffers: the haptic loop never
// waits for a physics step, allocates nothing, takes no lock and logs nothing.
#pragma once

#include <atomic>
#include <memory>
#include <thread>

#include "haptics/rt/paced_loop.hpp"
#include "haptics/session/session.hpp"
#include "haptics/rt/triple_buffer.hpp"

namespace oph::haptics {

/// What an observer (the app's view) sees of the latest physics step: plain data, sized once.
struct PhysicsView {
    State state;                      ///< the touched object's state after the step
    ContactMessage contact;           ///< the contact that step coupled to
    std::vector<Vec3> surface_m;      ///< blended surface
    std::vector<Vec3> normals;  ///< as last blended: stale while SessionSettings::publish_normals is off (headless)
    PhysicsStepReport report;         ///< the step's timing by phase
    long step = 0;
};

class ThreadedSession {
public:
    /// The world and device must outlive the session. Throws ModelError for bad settings.
    ThreadedSession(World& world, Device& device, const SessionSettings& settings);
    ~ThreadedSession();
    ThreadedSession(const ThreadedSession&) = delete;
    ThreadedSession& operator=(const ThreadedSession&) = delete;

    /// Starts both threads (asks for real-time scheduling for the haptic one: the result is
    /// in realtime()). Returns at once.
    void start();
    /// Stops both threads and joins them.
    void stop();
    bool running() const { return running_; }

    /// Whether SCHED_FIFO was granted to the haptic thread, and why not.
    const RealtimeResult& realtime() const { return realtime_; }
    TimingStats haptic_stats() const { return haptic_loop_.stats(); }
    TimingStats physics_stats() const { return physics_loop_.stats(); }
    long haptic_ticks() const { return haptic_ticks_.load(std::memory_order_relaxed); }
    long physics_steps() const { return physics_steps_.load(std::memory_order_relaxed); }
    /// The latest tick, for one observer thread (a UI, a recorder), without locking.
    TickRecord latest_tick();
    /// Before start(): keep every tick of the run in a buffer of `capacity` records sized
    /// here (ticks beyond it are counted, not kept). The haptic thread writes each record
    /// into its own slot: no allocation, no lock.
    void record_ticks(std::size_t capacity);
    /// After stop(): the ticks kept, in order.
    std::vector<TickRecord> recorded_ticks() const;
    /// Before start(): the haptic thread gives every tick to `sink` (a recorder's ring), which
    /// must outlive the run (stop() first).
    void set_tick_sink(TickSink* sink);
    /// The device reading the haptic side started from (a recorder's sidecar keeps it).
    const DeviceSample& first_reading() const { return haptic_->first_reading(); }
    /// The settings it was made with (a recorder's sidecar keeps them).
    const SessionSettings& settings() const { return settings_; }
    /// Changes the coupling live (kind, k_f, k_c, proxy options) from one control thread:
    /// validated here, then picked up by each loop at its next tick through a triple buffer.
    void set_coupling(const CouplingDesc& coupling);

    // ---- live control from one UI thread (the app) ----------------------------------------
    /// Changes the touched object's stiffness, n_s and substeps live: validated here
    /// (ModelError), applied by the physics thread between two steps. dt_s must stay as it
    /// is (it sets the physics thread's rate): a new dt needs a new session.
    void set_solver(const SolverSettings& solver);
    /// Pauses the physics steps; the haptic loop keeps running on the frozen surface.
    void set_paused(bool paused) { paused_.store(paused, std::memory_order_relaxed); }
    bool paused() const { return paused_.load(std::memory_order_relaxed); }
    /// While paused: one more physics step.
    void request_step() { step_requests_.fetch_add(1, std::memory_order_relaxed); }
    /// The latest physics step's particles and surface, for one observer thread, without
    /// locking. The reference stays valid until the next call.
    const PhysicsView& latest_view();

private:
    void publish_view(const PhysicsStepReport& report);
    World& world_;
    SessionSettings settings_;
    PhysicsSide physics_;
    TripleBuffer<SurfaceSnapshot> surfaces_;   ///< physics -> haptic
    TripleBuffer<ContactMessage> contacts_;    ///< haptic -> physics
    TripleBuffer<TickRecord> ticks_;           ///< haptic -> observers
    TripleBuffer<CouplingDesc> haptic_coupling_;   ///< control -> haptic
    TripleBuffer<CouplingDesc> physics_coupling_;  ///< control -> physics
    TripleBuffer<SolverSettings> physics_solver_;  ///< control -> physics
    TripleBuffer<PhysicsView> views_;              ///< physics -> observer
    std::atomic<bool> paused_{false};
    std::atomic<int> step_requests_{0};
    std::unique_ptr<HapticSide> haptic_;
    PacedLoop haptic_loop_;
    PacedLoop physics_loop_;
    std::atomic<bool> stop_{false};
    std::atomic<long> haptic_ticks_{0};
    std::vector<TickRecord> recorded_;             ///< sized by record_ticks(), haptic thread writes
    std::atomic<std::size_t> recorded_count_{0};
    TickSink* sink_ = nullptr;                     ///< set before start(), read by the haptic thread
    std::atomic<long> physics_steps_{0};
    std::thread haptic_thread_;
    std::thread physics_thread_;
    RealtimeResult realtime_;
    bool running_ = false;
};

}  // namespace oph::haptics
