// A lock-free single-producer / single-consumer triple buffer (method.md section 5): the
// 100 Hz physics thread publishes plain-data snapshots and the 1 kHz haptic thread reads
// the latest one, and neither ever waits for the other.
//
// Three slots. At any moment the writer owns one ("back"), the reader owns one ("front"),
// and the third ("middle") is parked in one atomic word together with a "fresh" bit that
// says whether the middle slot holds a value the reader has not taken yet.
//   writer: fill back, then exchange(back | fresh) with the word: the old middle becomes
//           the new back. Wait-free: one atomic exchange, whatever the reader is doing.
//   reader: if the word's fresh bit is set, exchange(front) with it: the old middle (the
//           latest complete value) becomes the new front. Wait-free as well.
// A value is never torn: a slot is only written while no one but the writer can reach it,
// and only read while no one but the reader can reach it. No allocation after
// construction; each side touches only its own index and the shared word.
#pragma once

#include <atomic>
#include <cstdint>
#include <type_traits>

namespace oph::haptics {

template <class T>
class TripleBuffer {
    static_assert(std::is_copy_assignable_v<T> && std::is_default_constructible_v<T>,
                  "TripleBuffer<T>: T must be default-constructible and copy-assignable");

public:
    /// Every slot starts as a copy of `initial`, so read() before the first publish gives it.
    /// For a T that owns memory (a preallocated std::vector), size `initial` fully here and
    /// then fill write_buffer() in place without resizing: nothing allocates afterwards.
    explicit TripleBuffer(const T& initial = T{}) {
        for (auto& s : slots_) s.value = initial;
    }
    TripleBuffer(const TripleBuffer&) = delete;
    TripleBuffer& operator=(const TripleBuffer&) = delete;

    // ---- writer side (one thread) -------------------------------------------------------

    /// The slot the writer may fill in place; it holds some older value (not necessarily the
    /// last one written). Valid until the next publish().
    T& write_buffer() { return slots_[back_].value; }

    /// Makes the value in write_buffer() the latest one and takes a new back slot.
    void publish() {
        // release: the writes into slots_[back_] happen-before the reader's acquire of this
        //          word, so the reader sees a complete value.
        // acquire: the reader's reads of the slot we get back (a former front, handed in by
        //          its exchange with release) happen-before our next writes into it.
        const std::uint32_t old = word_.exchange(back_ | kFresh, std::memory_order_acq_rel);
        back_ = old & kIndexMask;
    }

    /// write_buffer() = v; publish().
    void write(const T& v) {
        write_buffer() = v;
        publish();
    }

    // ---- reader side (one thread) -------------------------------------------------------

    /// Takes the latest published value if there is one the reader has not seen; returns
    /// whether it did. Afterwards front() is the latest complete value.
    bool update() {
        // relaxed is enough for the test: a stale "not fresh" only delays the take by one
        // call, and the exchange below is what orders the data.
        if ((word_.load(std::memory_order_relaxed) & kFresh) == 0) return false;
        // acquire: pairs with the writer's release in publish(), so the slot we take is
        //          complete. release: our reads of the old front happen-before the writer
        //          reuses it (its acquire in publish()).
        const std::uint32_t old = word_.exchange(front_, std::memory_order_acq_rel);
        front_ = old & kIndexMask;
        return true;
    }

    /// update(), then the latest complete value. The reference stays valid and unchanged
    /// until the reader's next update() / read().
    const T& read() {
        update();
        return front();
    }

    /// The value the reader holds now (the last one taken), without looking for a newer one.
    const T& front() const { return slots_[front_].value; }

    /// Whether a value the reader has not taken is waiting (either thread may ask; the answer
    /// may be out of date by the time it is used).
    bool has_fresh() const { return (word_.load(std::memory_order_relaxed) & kFresh) != 0; }

private:
    static constexpr std::uint32_t kFresh = 0x4u;      ///< bit 2: the middle slot is unread
    static constexpr std::uint32_t kIndexMask = 0x3u;  ///< bits 0-1: the middle slot's index

    // Each slot on its own cache line(s) so the two threads do not false-share.
    struct alignas(64) Slot {
        T value{};
    };
    Slot slots_[3];

    // The shared word on its own line; the private indices next to the side that uses them.
    alignas(64) std::atomic<std::uint32_t> word_{1u};  ///< middle = slot 1, not fresh
    alignas(64) std::uint32_t back_ = 0;               ///< writer's slot
    alignas(64) std::uint32_t front_ = 2;              ///< reader's slot

    static_assert(std::atomic<std::uint32_t>::is_always_lock_free);
};

}  // namespace oph::haptics
