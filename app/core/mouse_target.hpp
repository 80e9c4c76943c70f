// Where the mouse wants the grip (m): written by the UI thread, read by the 1 kHz haptic
// loop (through the simulated hand's target function). A sequence lock over three atomics:
// the writer never waits, the reader retries only while a write is in progress, and
// nothing locks or allocates on either side.
#pragma once

#include <atomic>
#include <cstdint>

#include "engine/math.hpp"

namespace oph::app {

class MouseTarget {
public:
    /// One writer thread.
    void set(const Vec3& p_m) {
        const std::uint32_t s = seq_.load(std::memory_order_relaxed);
        seq_.store(s + 1, std::memory_order_relaxed);  // odd: a write is in progress
        std::atomic_thread_fence(std::memory_order_release);
        x_.store(p_m.x(), std::memory_order_relaxed);
        y_.store(p_m.y(), std::memory_order_relaxed);
        z_.store(p_m.z(), std::memory_order_relaxed);
        seq_.store(s + 2, std::memory_order_release);
    }
    /// Any reader thread; never returns a mix of two writes. Retries while a write is in
    /// progress (the UI thread, which writes, never waits here).
    Vec3 get() const {
        Vec3 p;
        while (!try_read(p)) {
        }
        return p;
    }
    /// For the one real-time reader (the haptic loop): a write in progress is retried a
    /// bounded number of times, then the last consistent value is returned, so a preempted
    /// UI thread cannot stall the loop (priority inversion).
    Vec3 get_for_loop() const {
        Vec3 p;
        for (int tries = 0; tries < kMaxTries; ++tries)
            if (try_read(p)) return loop_last_ = p;
        return loop_last_;
    }
    /// Writes so far (each set() adds one).
    std::uint32_t writes() const { return seq_.load(std::memory_order_acquire) / 2; }

private:
    bool try_read(Vec3& p) const {
        const std::uint32_t s0 = seq_.load(std::memory_order_acquire);
        if (s0 & 1u) return false;
        p = Vec3(x_.load(std::memory_order_relaxed), y_.load(std::memory_order_relaxed),
                 z_.load(std::memory_order_relaxed));
        std::atomic_thread_fence(std::memory_order_acquire);
        return seq_.load(std::memory_order_relaxed) == s0;
    }
    static constexpr int kMaxTries = 64;
    std::atomic<std::uint32_t> seq_{0};
    mutable Vec3 loop_last_ = Vec3::Zero();  ///< get_for_loop()'s last consistent value
    std::atomic<double> x_{0.0}, y_{0.0}, z_{0.0};
};

}  // namespace oph::app
