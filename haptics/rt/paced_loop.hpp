// The periodic loop of a thread that runs at a fixed rate: the 1 kHz haptic loop (method.md
// section 5), or 100 Hz physics. Pacing with std::chrono::steady_clock: sleep until shortly
// before each deadline, then spin to it. Deadlines are absolute (deadline_k = anchor + k T),
// so the period does not drift; a tick that starts more than (overrun_factor - 1) T late
// re-anchors the schedule at its actual start instead of running a burst of catch-up ticks.
//
// Each tick's period (start to start) and compute time (start to end of the tick function)
// go into a preallocated ring of atomics: nothing allocates, locks or logs inside the loop.
// stats() copies the ring, from any thread at any time, and computes the percentiles on the
// copy (method.md section 8).
#pragma once

#include <atomic>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "haptics/rt/stats.hpp"  // percentile_sorted: the percentiles below

namespace oph::haptics {

/// How a PacedLoop runs. validate() says what is wrong with it.
struct PacedLoopConfig {
    double rate_Hz = 1000.0;            ///< ticks per second, in [kMinRate_Hz, kMaxRate_Hz]
    double spin_margin_s = 200e-6;      ///< sleep until this long before a deadline, then spin;
                                        ///< 0 = sleep only; must be < one period
    double overrun_factor = 1.5;        ///< a period > factor x nominal is an overrun (> 1)
    std::size_t history_ticks = 1u << 16;  ///< ring size: the statistics cover the last this many
                                           ///< ticks (65536 = 65 s at 1 kHz); in
                                           ///< [16, kMaxHistoryTicks]

    static constexpr double kMinRate_Hz = 1.0;
    static constexpr double kMaxRate_Hz = 10000.0;
    static constexpr std::size_t kMaxHistoryTicks = std::size_t{1} << 24;  ///< 16.8 M (256 MiB)

    double period_s() const { return 1.0 / rate_Hz; }
};

/// Empty when `c` is usable, else a message naming the field, its value and the allowed range.
std::string validate(const PacedLoopConfig& c);

/// Timing of a loop (method.md section 8). Periods are start-to-start times of consecutive
/// ticks; compute time is the time spent in the tick function. All times in seconds.
struct TimingStats {
    double nominal_period_s = 0.0;
    std::uint64_t ticks = 0;       ///< ticks run in total
    std::uint64_t samples = 0;     ///< periods in the statistics below (the last <= history)
    std::uint64_t overruns = 0;    ///< periods > overrun_factor x nominal (all ticks, not only
                                   ///< the ones still in the history)
    std::uint64_t reanchors = 0;   ///< times the schedule was re-anchored after a late start
    double period_mean_s = 0.0;
    double period_stddev_s = 0.0;  ///< population standard deviation (divides by n)
    double period_min_s = 0.0;
    double period_p50_s = 0.0;
    double period_p99_s = 0.0;
    double period_p999_s = 0.0;
    double period_max_s = 0.0;
    double compute_mean_s = 0.0;
    double compute_p50_s = 0.0;
    double compute_p99_s = 0.0;
    double compute_max_s = 0.0;
};

/// Statistics of the given periods and compute times (any order; copied and sorted here); the
/// percentiles are haptics::percentile_sorted's (haptics/rt/stats.hpp).
/// `overruns` counts the periods > overrun_factor x nominal among these; ticks = samples =
/// periods.size().
TimingStats compute_timing_stats(std::span<const double> periods_s, std::span<const double> compute_s,
                                 double nominal_period_s, double overrun_factor = 1.5);

/// A non-owning reference to a callable void(double), so the loop calls the tick without
/// std::function (no allocation, one indirect call). The callable must outlive the call.
class TickRef {
public:
    template <class F>
        requires std::invocable<F&, double> && (!std::same_as<std::remove_cvref_t<F>, TickRef>)
    TickRef(F& f)  // NOLINT: implicit on purpose
        : object_(const_cast<void*>(static_cast<const void*>(std::addressof(f)))),
          call_([](void* o, double t) { (*static_cast<F*>(o))(t); }) {}
    void operator()(double t) const { call_(object_, t); }

private:
    void* object_;
    void (*call_)(void*, double);
};

class PacedLoop {
public:
    /// Throws std::invalid_argument with validate()'s message for a bad config. Allocates the
    /// timing ring here, once.
    explicit PacedLoop(const PacedLoopConfig& config = {});
    PacedLoop(const PacedLoop&) = delete;
    PacedLoop& operator=(const PacedLoop&) = delete;

    /// Calls tick(t) once per period until `stop` is true (checked before each tick, so it
    /// ends within one period of being set). t (s) is the tick's actual start time, measured
    /// from the start of this run(). The first tick runs at once. One run at a time (a second
    /// concurrent call throws std::logic_error); statistics accumulate across runs.
    template <class F>
        requires std::invocable<F&, double>
    void run(F&& tick, const std::atomic<bool>& stop) {
        run_impl(TickRef(tick), &stop, 0);
    }

    /// Calls tick(t) exactly n times (or until `stop`, when given, is set).
    template <class F>
        requires std::invocable<F&, double>
    void run_ticks(F&& tick, std::uint64_t n, const std::atomic<bool>* stop = nullptr) {
        if (n > 0) run_impl(TickRef(tick), stop, n);
    }

    /// A copy of the timing so far, from any thread, while running or not (allocates: call it
    /// outside the loop). Covers the last config().history_ticks ticks.
    TimingStats stats() const;

    /// The recorded periods and compute times (s), oldest first: the data behind stats().
    void copy_history(std::vector<double>& periods_s, std::vector<double>& compute_s) const;

    /// Forgets all timing. Not while running (throws std::logic_error).
    void reset_stats();

    std::uint64_t ticks() const { return ticks_.load(std::memory_order_relaxed); }
    bool running() const { return running_.load(std::memory_order_relaxed); }
    const PacedLoopConfig& config() const { return config_; }

private:
    void run_impl(TickRef tick, const std::atomic<bool>* stop, std::uint64_t max_ticks);
    void record(double period_s, double compute_s);
    std::size_t ring_slots() const { return config_.history_ticks + 1; }

    PacedLoopConfig config_;
    // The ring: entry i (i = 0, 1, ...) lives in slot i % ring_slots(). Written by the loop
    // thread only, read by stats() with the seqlock-style check described in the .cpp.
    std::unique_ptr<std::atomic<double>[]> period_ring_s_;
    std::unique_ptr<std::atomic<double>[]> compute_ring_s_;
    std::atomic<std::uint64_t> head_{0};      ///< entries written (the next entry's index)
    std::atomic<std::uint64_t> ticks_{0};
    std::atomic<std::uint64_t> overruns_{0};
    std::atomic<std::uint64_t> reanchors_{0};
    std::atomic<bool> running_{false};
};

/// Outcome of asking for real-time scheduling. Never silent: `message` says what happened
/// and, when refused, why and what would grant it.
struct RealtimeResult {
    bool granted = false;
    int priority = 0;     ///< the SCHED_FIFO priority asked for
    std::string message;
};

/// Asks for SCHED_FIFO at `priority` (1..99 on Linux) for the calling thread, via
/// pthread_setschedparam. Call it from the thread that will run the loop, before the loop.
/// Refusal (EPERM without CAP_SYS_NICE or an RLIMIT_RTPRIO) leaves the thread as it was.
RealtimeResult request_realtime_scheduling(int priority = 80);

}  // namespace oph::haptics
