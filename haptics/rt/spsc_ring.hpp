// A lock-free single-producer / single-consumer ring of fixed-size records: the 1 kHz haptic
// thread pushes one record per tick, a lower-priority writer thread pops them in batches
// and does the I/O (libbarrett's pattern, not HAPI's flush per row in the servo thread).
//
// Capacity is a power of two, sized once. The producer owns `head_`, the consumer `tail_`;
// each reads the other's index with acquire and publishes its own with release, so a slot
// is written only while the consumer cannot reach it and read only while the producer
// cannot. A push into a full ring is refused and counted (dropped()), never waited for: the
// haptic loop must not block on a slow disk. No allocation after construction.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace oph::haptics {

template <class T>
class SpscRing {
    static_assert(std::is_copy_assignable_v<T> && std::is_default_constructible_v<T>,
                  "SpscRing<T>: T must be default-constructible and copy-assignable");

public:
    /// `capacity` records, a power of two in [2, 2^26]; std::invalid_argument otherwise.
    explicit SpscRing(std::size_t capacity) : capacity_(capacity), mask_(capacity - 1) {
        if (capacity < 2 || capacity > (std::size_t{1} << 26) || (capacity & (capacity - 1)) != 0)
            throw std::invalid_argument("SpscRing: capacity " + std::to_string(capacity) +
                                        " is not a power of two in [2, 67108864]");
        slots_ = std::make_unique<T[]>(capacity);
    }
    SpscRing(const SpscRing&) = delete;
    SpscRing& operator=(const SpscRing&) = delete;

    std::size_t capacity() const { return capacity_; }

    // ---- producer side (one thread) -------------------------------------------------------

    /// Copies `value` into the ring; false (and one more dropped()) when it is full.
    bool try_push(const T& value) noexcept {
        const std::uint64_t head = head_.load(std::memory_order_relaxed);
        if (head - tail_.load(std::memory_order_acquire) >= capacity_) {
            dropped_.fetch_add(1, std::memory_order_relaxed);
            return false;
        }
        slots_[static_cast<std::size_t>(head) & mask_] = value;
        head_.store(head + 1, std::memory_order_release);
        return true;
    }

    /// Whether a push now would be refused (exact on the producer's thread).
    bool full() const noexcept {
        return head_.load(std::memory_order_relaxed) - tail_.load(std::memory_order_acquire) >= capacity_;
    }

    /// Pushes refused because the ring was full (any thread).
    std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }
    /// Pushes accepted so far (any thread).
    std::uint64_t pushed() const noexcept { return head_.load(std::memory_order_acquire); }

    // ---- consumer side (one thread) -------------------------------------------------------

    /// Moves up to out.size() of the oldest records into `out`; returns how many.
    std::size_t pop(std::span<T> out) noexcept {
        const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
        const std::uint64_t available = head_.load(std::memory_order_acquire) - tail;
        const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(available, out.size()));
        for (std::size_t k = 0; k < n; ++k) out[k] = slots_[static_cast<std::size_t>(tail + k) & mask_];
        tail_.store(tail + n, std::memory_order_release);
        return n;
    }

    /// Records waiting (exact on the consumer's thread; a lower bound elsewhere).
    std::size_t size() const noexcept {
        return static_cast<std::size_t>(head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire));
    }

private:
    std::size_t capacity_;
    std::size_t mask_;
    std::unique_ptr<T[]> slots_;
    alignas(64) std::atomic<std::uint64_t> head_{0};  // next slot the producer writes
    alignas(64) std::atomic<std::uint64_t> tail_{0};  // next slot the consumer reads
    alignas(64) std::atomic<std::uint64_t> dropped_{0};
};

}  // namespace oph::haptics
