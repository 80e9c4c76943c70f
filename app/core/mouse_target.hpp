// Where the mouse wants the grip: its position (m) and orientation, written by the UI thread,
// read by the 1 kHz haptic loop (through the simulated hand's target functions). A sequence
// lock over seven atomics: the writer never waits, the reader retries only while a write is
// in progress, and nothing locks or allocates on either side. The orientation starts at the
// identity (the grip's calibration pose); a modifier drag in the window turns it.
#pragma once

#include <atomic>
#include <cstdint>

#include "engine/math.hpp"

namespace oph::app {

class MouseTarget {
public:
    /// One writer thread. The position; the orientation stays.
    void set(const Vec3& p_m) { write(p_m, written_q_); }
    /// One writer thread. The orientation (normalised; a non-finite or zero one is ignored);
    /// the position stays.
    void set_orientation(const Quat& q) {
        if (!q.coeffs().allFinite() || !(q.norm() > 0.0)) return;
        write(written_p_, q.normalized());
    }
    /// Any reader thread; never returns a mix of two writes. Retries while a write is in
    /// progress (the UI thread, which writes, never waits here).
    Vec3 get() const {
        Pose p;
        while (!try_read(p)) {
        }
        return p.position_m;
    }
    Quat orientation() const {
        Pose p;
        while (!try_read(p)) {
        }
        return p.orientation;
    }
    /// For the one real-time reader (the haptic loop): a write in progress is retried a
    /// bounded number of times, then the last consistent value is returned, so a preempted
    /// UI thread cannot stall the loop (priority inversion).
    Vec3 get_for_loop() const { return pose_for_loop().position_m; }
    Quat orientation_for_loop() const { return pose_for_loop().orientation; }
    /// Writes so far (each set() and set_orientation() adds one).
    std::uint32_t writes() const { return seq_.load(std::memory_order_acquire) / 2; }

private:
    struct Pose {
        Vec3 position_m = Vec3::Zero();
        Quat orientation = Quat::Identity();
    };
    void write(const Vec3& p_m, const Quat& q) {
        written_p_ = p_m;
        written_q_ = q;
        const std::uint32_t s = seq_.load(std::memory_order_relaxed);
        seq_.store(s + 1, std::memory_order_relaxed);  // odd: a write is in progress
        std::atomic_thread_fence(std::memory_order_release);
        for (int k = 0; k < 3; ++k) p_[k].store(p_m[k], std::memory_order_relaxed);
        q_[0].store(q.w(), std::memory_order_relaxed);
        q_[1].store(q.x(), std::memory_order_relaxed);
        q_[2].store(q.y(), std::memory_order_relaxed);
        q_[3].store(q.z(), std::memory_order_relaxed);
        seq_.store(s + 2, std::memory_order_release);
    }
    bool try_read(Pose& p) const {
        const std::uint32_t s0 = seq_.load(std::memory_order_acquire);
        if (s0 & 1u) return false;
        p.position_m = Vec3(p_[0].load(std::memory_order_relaxed), p_[1].load(std::memory_order_relaxed),
                            p_[2].load(std::memory_order_relaxed));
        p.orientation = Quat(q_[0].load(std::memory_order_relaxed), q_[1].load(std::memory_order_relaxed),
                             q_[2].load(std::memory_order_relaxed), q_[3].load(std::memory_order_relaxed));
        std::atomic_thread_fence(std::memory_order_acquire);
        return seq_.load(std::memory_order_relaxed) == s0;
    }
    // The loop's own last consistent pose; the position and orientation functions share it.
    Pose pose_for_loop() const {
        Pose p;
        for (int tries = 0; tries < kMaxTries; ++tries)
            if (try_read(p)) return loop_last_ = p;
        return loop_last_;
    }
    static constexpr int kMaxTries = 64;
    std::atomic<std::uint32_t> seq_{0};
    mutable Pose loop_last_;  ///< pose_for_loop()'s last consistent value (the loop's thread only)
    Vec3 written_p_ = Vec3::Zero();        ///< the writer's own copy (the writer's thread only)
    Quat written_q_ = Quat::Identity();
    std::atomic<double> p_[3] = {0.0, 0.0, 0.0};
    std::atomic<double> q_[4] = {1.0, 0.0, 0.0, 0.0};  ///< w, x, y, z
};

}  // namespace oph::app
