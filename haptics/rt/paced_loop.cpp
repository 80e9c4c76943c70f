#include "haptics/rt/paced_loop.hpp"

#include <algorithm>
#include <chrono>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <system_error>
#include <thread>

#if defined(__unix__)
#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#endif

namespace oph::haptics {

namespace {

using Clock = std::chrono::steady_clock;
using Nanos = std::chrono::nanoseconds;

double to_seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

/// One pause of a spin-wait: tells the core we are spinning (less power, and the sibling
/// hyper-thread gets the pipeline) without giving up the CPU.
inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#elif defined(__aarch64__)
    __asm__ __volatile__("yield");
#endif
}

/// Sleeps until `margin` before `deadline`, then spins until `deadline`. The sleep hands the
/// CPU back (the OS may wake us late by tens of microseconds: timer slack, scheduling); the
/// spin absorbs that lateness as long as it is below the margin.
void wait_until(Clock::time_point deadline, Nanos margin) {
    const Clock::time_point wake = deadline - margin;
    if (Clock::now() < wake) std::this_thread::sleep_until(wake);
    while (Clock::now() < deadline) cpu_relax();
}

std::string number(double x) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%g", x);
    return buf;
}

}  // namespace

std::string validate(const PacedLoopConfig& c) {
    if (!std::isfinite(c.rate_Hz) || c.rate_Hz < PacedLoopConfig::kMinRate_Hz ||
        c.rate_Hz > PacedLoopConfig::kMaxRate_Hz)
        return "PacedLoop: rate_Hz = " + number(c.rate_Hz) + " is outside [" +
               number(PacedLoopConfig::kMinRate_Hz) + ", " + number(PacedLoopConfig::kMaxRate_Hz) + "] Hz";
    if (!std::isfinite(c.spin_margin_s) || c.spin_margin_s < 0.0 || c.spin_margin_s >= c.period_s())
        return "PacedLoop: spin_margin_s = " + number(c.spin_margin_s) + " s must be in [0, period = " +
               number(c.period_s()) + " s)";
    if (!std::isfinite(c.overrun_factor) || c.overrun_factor <= 1.0)
        return "PacedLoop: overrun_factor = " + number(c.overrun_factor) + " must be finite and > 1";
    if (c.history_ticks < 16 || c.history_ticks > PacedLoopConfig::kMaxHistoryTicks)
        return "PacedLoop: history_ticks = " + std::to_string(c.history_ticks) + " must be in [16, " +
               std::to_string(PacedLoopConfig::kMaxHistoryTicks) + "]";
    return {};
}

TimingStats compute_timing_stats(std::span<const double> periods_s, std::span<const double> compute_s,
                                 double nominal_period_s, double overrun_factor) {
    TimingStats s;
    s.nominal_period_s = nominal_period_s;
    s.ticks = s.samples = periods_s.size();
    if (!periods_s.empty()) {
        std::vector<double> p(periods_s.begin(), periods_s.end());
        std::sort(p.begin(), p.end());
        double sum = 0.0;
        for (double x : p) sum += x;
        s.period_mean_s = sum / static_cast<double>(p.size());
        double ss = 0.0;  // two-pass variance: no cancellation for periods all near 1 ms
        for (double x : p) ss += (x - s.period_mean_s) * (x - s.period_mean_s);
        s.period_stddev_s = std::sqrt(ss / static_cast<double>(p.size()));
        s.period_min_s = p.front();
        s.period_max_s = p.back();
        s.period_p50_s = percentile_sorted(p, 0.50);
        s.period_p99_s = percentile_sorted(p, 0.99);
        s.period_p999_s = percentile_sorted(p, 0.999);
        const double limit = overrun_factor * nominal_period_s;
        s.overruns = static_cast<std::uint64_t>(std::count_if(p.begin(), p.end(), [&](double x) { return x > limit; }));
    }
    if (!compute_s.empty()) {
        std::vector<double> c(compute_s.begin(), compute_s.end());
        std::sort(c.begin(), c.end());
        double sum = 0.0;
        for (double x : c) sum += x;
        s.compute_mean_s = sum / static_cast<double>(c.size());
        s.compute_p50_s = percentile_sorted(c, 0.50);
        s.compute_p99_s = percentile_sorted(c, 0.99);
        s.compute_max_s = c.back();
    }
    return s;
}

PacedLoop::PacedLoop(const PacedLoopConfig& config) : config_(config) {
    if (const std::string err = validate(config_); !err.empty()) throw std::invalid_argument(err);
    // one slot more than the history: the slot the writer may be filling during a copy is
    // never one of the history_ticks entries a copy returns
    period_ring_s_ = std::make_unique<std::atomic<double>[]>(ring_slots());
    compute_ring_s_ = std::make_unique<std::atomic<double>[]>(ring_slots());
    reset_stats();
}

void PacedLoop::reset_stats() {
    if (running()) throw std::logic_error("PacedLoop::reset_stats: not while the loop is running");
    for (std::size_t i = 0; i < ring_slots(); ++i) {
        period_ring_s_[i].store(0.0, std::memory_order_relaxed);
        compute_ring_s_[i].store(0.0, std::memory_order_relaxed);
    }
    head_.store(0, std::memory_order_release);
    ticks_.store(0, std::memory_order_relaxed);
    overruns_.store(0, std::memory_order_relaxed);
    reanchors_.store(0, std::memory_order_relaxed);
}

// Ring protocol (one writer, any number of readers, nobody waits):
//   writer, entry h:  [head == h]  fence(release);  slot[h % N] = data (relaxed);
//                     head = h + 1 (release)
//   reader:           h1 = head (acquire);  copy entries [h1 - H, h1) (relaxed);
//                     fence(acquire);  h2 = head (relaxed)
// with N = H + 1 slots for a history of H entries. If the reader's copy saw any data the
// writer stored for an entry j >= h1 (overwriting entry j - N), the two fences synchronise
// and the reader's h2 >= j. So entries i <= h2 - N may have been overwritten during the copy
// and are dropped; all others are intact. With no writer running (h2 == h1) nothing is
// dropped: the copy starts at h1 - H > h1 - N.
void PacedLoop::record(double period_s, double compute_s) {
    const std::uint64_t h = head_.load(std::memory_order_relaxed);  // only this thread writes it
    const std::size_t slot = static_cast<std::size_t>(h % ring_slots());
    std::atomic_thread_fence(std::memory_order_release);
    period_ring_s_[slot].store(period_s, std::memory_order_relaxed);
    compute_ring_s_[slot].store(compute_s, std::memory_order_relaxed);
    head_.store(h + 1, std::memory_order_release);
}

void PacedLoop::copy_history(std::vector<double>& periods_s, std::vector<double>& compute_s) const {
    const std::uint64_t history = config_.history_ticks;
    const std::uint64_t n = ring_slots();
    const std::uint64_t h1 = head_.load(std::memory_order_acquire);
    const std::uint64_t first = h1 > history ? h1 - history : 0;
    periods_s.resize(static_cast<std::size_t>(h1 - first));
    compute_s.resize(static_cast<std::size_t>(h1 - first));
    for (std::uint64_t i = first; i < h1; ++i) {
        const std::size_t slot = static_cast<std::size_t>(i % n);
        periods_s[static_cast<std::size_t>(i - first)] = period_ring_s_[slot].load(std::memory_order_relaxed);
        compute_s[static_cast<std::size_t>(i - first)] = compute_ring_s_[slot].load(std::memory_order_relaxed);
    }
    std::atomic_thread_fence(std::memory_order_acquire);
    const std::uint64_t h2 = head_.load(std::memory_order_relaxed);
    const std::uint64_t valid_first = std::max(first, h2 + 1 > n ? h2 + 1 - n : std::uint64_t{0});
    const auto drop = static_cast<std::ptrdiff_t>(std::min(valid_first, h1) - first);
    periods_s.erase(periods_s.begin(), periods_s.begin() + drop);
    compute_s.erase(compute_s.begin(), compute_s.begin() + drop);
}

TimingStats PacedLoop::stats() const {
    std::vector<double> periods, compute;
    copy_history(periods, compute);
    TimingStats s = compute_timing_stats(periods, compute, config_.period_s(), config_.overrun_factor);
    s.ticks = ticks_.load(std::memory_order_relaxed);
    s.overruns = overruns_.load(std::memory_order_relaxed);
    s.reanchors = reanchors_.load(std::memory_order_relaxed);
    return s;
}

void PacedLoop::run_impl(TickRef tick, const std::atomic<bool>* stop, std::uint64_t max_ticks) {
    bool idle = false;
    if (!running_.compare_exchange_strong(idle, true, std::memory_order_acq_rel))
        throw std::logic_error("PacedLoop::run: this loop is already running (one run at a time)");
    struct Done {
        std::atomic<bool>& running;
        ~Done() { running.store(false, std::memory_order_release); }
    } done{running_};

    // Integer nanoseconds: exact for 1, 2, 4, 5 kHz; 3 kHz rounds to 333333 ns (1 ppm slow).
    const Nanos period(std::llround(1e9 / config_.rate_Hz));
    const Nanos margin(std::llround(config_.spin_margin_s * 1e9));
    // A start later than this past its deadline re-anchors: with factor 1.5, half a period.
    // Any overrun (period > factor x T) implies such a late start, so every overrun re-anchors.
    const Nanos late_limit(std::llround((config_.overrun_factor - 1.0) * static_cast<double>(period.count())));
    const double overrun_period_s = config_.overrun_factor * to_seconds(period);

    const Clock::time_point t0 = Clock::now();
    Clock::time_point deadline = t0;  // the first tick runs at once
    Clock::time_point prev_start{};
    bool have_prev = false;
    std::uint64_t ticks = ticks_.load(std::memory_order_relaxed);

    for (std::uint64_t k = 0; max_ticks == 0 || k < max_ticks; ++k) {
        // acquire: whatever the stopping thread wrote before setting the flag is visible.
        if (stop != nullptr && stop->load(std::memory_order_acquire)) break;
        wait_until(deadline, margin);
        const Clock::time_point start = Clock::now();
        if (start - deadline > late_limit) {
            // Late (a long tick, or the thread was preempted): anchor the schedule here rather
            // than running back-to-back ticks to catch up with the old one.
            deadline = start;
            reanchors_.fetch_add(1, std::memory_order_relaxed);
        }
        tick(to_seconds(start - t0));
        const Clock::time_point end = Clock::now();
        ticks_.store(++ticks, std::memory_order_relaxed);
        if (have_prev) {
            const double period_s = to_seconds(start - prev_start);
            if (period_s > overrun_period_s) overruns_.fetch_add(1, std::memory_order_relaxed);
            record(period_s, to_seconds(end - start));
        }
        prev_start = start;
        have_prev = true;
        deadline += period;  // absolute: deadline_k = anchor + k T, no accumulated drift
    }
}

RealtimeResult request_realtime_scheduling(int priority) {
    RealtimeResult r;
    r.priority = priority;
#if defined(__unix__)
    const int lo = sched_get_priority_min(SCHED_FIFO);
    const int hi = sched_get_priority_max(SCHED_FIFO);
    if (priority < lo || priority > hi) {
        r.message = "SCHED_FIFO priority " + std::to_string(priority) + " not requested: outside [" +
                    std::to_string(lo) + ", " + std::to_string(hi) + "]";
        return r;
    }
    sched_param sp{};
    sp.sched_priority = priority;
    const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    if (rc == 0) {
        int policy = 0;
        sched_param now{};
        pthread_getschedparam(pthread_self(), &policy, &now);
        r.granted = policy == SCHED_FIFO && now.sched_priority == priority;
        r.message = r.granted ? "SCHED_FIFO priority " + std::to_string(priority) + " granted"
                              : "SCHED_FIFO priority " + std::to_string(priority) +
                                    " accepted but not in effect (policy " + std::to_string(policy) + ")";
        return r;
    }
    r.message = "SCHED_FIFO priority " + std::to_string(priority) + " refused: " +
                std::system_category().message(rc);
    if (rc == EPERM) {
        std::string limit = "unknown";
#if defined(RLIMIT_RTPRIO)
        rlimit rl{};
        if (getrlimit(RLIMIT_RTPRIO, &rl) == 0)
            limit = rl.rlim_cur == RLIM_INFINITY ? "unlimited" : std::to_string(rl.rlim_cur);
#endif
        r.message += " (the process has no CAP_SYS_NICE and its RLIMIT_RTPRIO, `ulimit -r`, is " + limit +
                     "; grant it with an rtprio line in /etc/security/limits.conf, "
                     "`setcap cap_sys_nice+ep` on the binary, or run as root)";
    }
    r.message += "; running at normal priority, expect more timing jitter";
#else
    r.message = "SCHED_FIFO not available on this platform; running at normal priority";
#endif
    return r;
}

}  // namespace oph::haptics
