#include "haptics/session/threaded_session.hpp"

namespace oph::haptics {

namespace {

PacedLoopConfig loop_at(double rate_hz) {
    PacedLoopConfig c;
    c.rate_Hz = rate_hz;
    return c;
}

// every view slot starts sized like this, so publishing one allocates nothing
PhysicsView first_view(const WorldObject& o, const SurfaceSnapshot& surface) {
    PhysicsView v;
    v.state = o.state;
    v.surface_m = surface.positions_m;
    v.normals = surface.normals;
    return v;
}

}  // namespace

ThreadedSession::ThreadedSession(World& world, Device& device, const SessionSettings& settings)
    : world_(world),
      settings_(settings),
      physics_(world, settings),
      surfaces_(physics_.make_snapshot()),
      haptic_coupling_(settings.coupling),
      physics_coupling_(settings.coupling),
      physics_solver_(physics_.object().model.solver),
      views_(first_view(physics_.object(), surfaces_.front())),
      haptic_loop_(loop_at(settings.haptic_rate_hz)),
      physics_loop_(loop_at(1.0 / physics_.object().model.solver.dt_s)) {
    haptic_ = std::make_unique<HapticSide>(physics_.object().model, device, settings, surfaces_.front());
}

void ThreadedSession::publish_view(const PhysicsStepReport& report) {
    const WorldObject& o = physics_.object();
    PhysicsView& v = views_.write_buffer();
    v.state = o.state;  // equal sizes: no allocation
    v.contact = contacts_.front();
    v.surface_m = o.surface.positions_m;
    if (o.surface.normals_current) v.normals = o.surface.normals;  // else as last published
    v.report = report;
    v.step = physics_steps_.load(std::memory_order_relaxed);
    views_.publish();
}

void ThreadedSession::set_solver(const SolverSettings& solver) {
    if (solver.dt_s != physics_.object().model.solver.dt_s)
        throw ModelError("session: solver.dt_s cannot change in a running session (it sets the physics rate)");
    if (const std::string p = solver_problem(solver); !p.empty()) throw ModelError(p);
    physics_solver_.write(solver);
}

const PhysicsView& ThreadedSession::latest_view() {
    views_.update();
    return views_.front();
}

ThreadedSession::~ThreadedSession() { stop(); }

void ThreadedSession::record_ticks(std::size_t capacity) {
    if (running_) throw ModelError("session: record_ticks() must come before start()");
    recorded_.assign(capacity, TickRecord{});
    recorded_count_.store(0, std::memory_order_relaxed);
}

void ThreadedSession::set_tick_sink(TickSink* sink) {
    if (running_) throw ModelError("session: set_tick_sink() must come before start()");
    sink_ = sink;
}

std::vector<TickRecord> ThreadedSession::recorded_ticks() const {
    const std::size_t n = recorded_count_.load(std::memory_order_acquire);
    return std::vector<TickRecord>(recorded_.begin(), recorded_.begin() + static_cast<std::ptrdiff_t>(n));
}

void ThreadedSession::start() {
    if (running_) return;
    stop_ = false;
    running_ = true;
    std::atomic<bool> asked{false};
    haptic_thread_ = std::thread([this, &asked] {
        realtime_ = request_realtime_scheduling();
        asked = true;
        haptic_loop_.run(
            [this](double t) {
                surfaces_.update();  // the latest surface, if a new one was published
                // a live coupling change (CouplingDesc is plain data: no allocation)
                if (haptic_coupling_.update()) haptic_->set_coupling(haptic_coupling_.front());
                ContactMessage& msg = contacts_.write_buffer();
                const TickRecord r = haptic_->tick(t, surfaces_.front(), msg);
                contacts_.publish();
                ticks_.write(r);
                if (const std::size_t n = recorded_count_.load(std::memory_order_relaxed); n < recorded_.size()) {
                    recorded_[n] = r;
                    recorded_count_.store(n + 1, std::memory_order_release);
                }
                if (sink_) sink_->on_tick(r);
                haptic_ticks_.fetch_add(1, std::memory_order_relaxed);
            },
            stop_);
    });
    while (!asked) std::this_thread::yield();  // realtime_ is set before start() returns
    physics_thread_ = std::thread([this] {
        physics_loop_.run(
            [this](double) {
                contacts_.update();
                if (physics_coupling_.update()) {
                    physics_.set_coupling(physics_coupling_.front());
                    wake(physics_.object());
                }
                if (physics_solver_.update()) oph::set_solver(physics_.object(), physics_solver_.front());
                if (paused_.load(std::memory_order_relaxed)) {
                    if (step_requests_.load(std::memory_order_relaxed) <= 0) return;
                    step_requests_.fetch_sub(1, std::memory_order_relaxed);
                }
                const PhysicsStepReport report = physics_.step(contacts_.front(), surfaces_.write_buffer());
                surfaces_.publish();
                physics_steps_.fetch_add(1, std::memory_order_relaxed);
                publish_view(report);
            },
            stop_);
    });
}

void ThreadedSession::stop() {
    if (!running_) return;
    stop_ = true;
    if (haptic_thread_.joinable()) haptic_thread_.join();
    if (physics_thread_.joinable()) physics_thread_.join();
    running_ = false;
}

void ThreadedSession::set_coupling(const CouplingDesc& coupling) {
    SessionSettings s = settings_;
    s.coupling = coupling;
    if (const std::string p = session_problem(s, world_); !p.empty()) throw ModelError("session: " + p);
    settings_ = s;
    haptic_coupling_.write(coupling);
    physics_coupling_.write(coupling);
}

TickRecord ThreadedSession::latest_tick() {
    ticks_.update();
    return ticks_.front();
}

}  // namespace oph::haptics
