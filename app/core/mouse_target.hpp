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
    /// Any reader thread; never returns a mix of two writes.
    Vec3 get() const {
        for (;;) {
            const std::uint32_t s0 = seq_.load(std::memory_order_acquire);
            if (s0 & 1u) continue;
            const Vec3 p(x_.load(std::memory_order_relaxed), y_.load(std::memory_order_relaxed),
                         z_.load(std::memory_order_relaxed));
            std::atomic_thread_fence(std::memory_order_acquire);
            if (seq_.load(std::memory_order_relaxed) == s0) return p;
        }
    }
    /// Writes so far (each set() adds one).
    std::uint32_t writes() const { return seq_.load(std::memory_order_acquire) / 2; }

private:
    std::atomic<std::uint32_t> seq_{0};
    std::atomic<double> x_{0.0}, y_{0.0}, z_{0.0};
};

}  // namespace oph::app
