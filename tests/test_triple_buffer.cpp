// The lock-free triple buffer: latest value wins, the reader's value is stable until it
// reads again, and under a concurrent writer no read is ever torn or goes backwards.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <thread>

#include "haptics/devices/device.hpp"
#include "haptics/rt/triple_buffer.hpp"

namespace oph::haptics {
namespace {

struct Stamp {
    std::uint64_t field[16] = {};  ///< every field = the counter; 128 bytes, two cache lines
};

Stamp stamp(std::uint64_t k) {
    Stamp s;
    for (auto& f : s.field) f = k;
    return s;
}

TEST(TripleBuffer, ReadBeforeAnyWriteGivesTheInitialValue) {
    TripleBuffer<Stamp> tb(stamp(7));
    EXPECT_FALSE(tb.has_fresh());
    EXPECT_FALSE(tb.update());
    EXPECT_EQ(tb.read().field[0], 7u);
    EXPECT_EQ(tb.read().field[15], 7u);
}

TEST(TripleBuffer, LatestValueWinsAndIsTakenOnce) {
    TripleBuffer<Stamp> tb;
    tb.write(stamp(1));
    tb.write(stamp(2));
    tb.write(stamp(3));
    EXPECT_TRUE(tb.has_fresh());
    EXPECT_EQ(tb.read().field[0], 3u);
    EXPECT_FALSE(tb.has_fresh());
    EXPECT_FALSE(tb.update());  // nothing newer
    EXPECT_EQ(tb.read().field[0], 3u);
}

TEST(TripleBuffer, ReadersValueIsStableWhileTheWriterGoesOn) {
    TripleBuffer<Stamp> tb;
    tb.write(stamp(10));
    const Stamp& held = tb.read();
    ASSERT_EQ(held.field[3], 10u);
    // the writer cycles through the two other slots many times: the reader's slot is never one
    for (std::uint64_t k = 11; k < 100; ++k) {
        Stamp& w = tb.write_buffer();
        EXPECT_NE(&w, &held);
        w = stamp(k);
        tb.publish();
        EXPECT_EQ(held.field[3], 10u);
    }
    EXPECT_EQ(tb.read().field[3], 99u);
}

TEST(TripleBuffer, HoldsDeviceSamples) {
    DeviceSample s;
    s.position_m = Vec3(1, 2, 3);
    TripleBuffer<DeviceSample> tb;
    tb.write(s);
    EXPECT_EQ(tb.read().position_m, Vec3(1, 2, 3));
}

TEST(TripleBuffer, ConcurrentMillionWritesNeverTornAndMonotone) {
    constexpr std::uint64_t kWrites = 1'000'000;
    TripleBuffer<Stamp> tb(stamp(0));
    std::atomic<bool> reader_started{false};
    std::atomic<std::uint64_t> reader_latest{0};
    std::atomic<bool> give_up{false};
    const auto t_begin = std::chrono::steady_clock::now();
    const auto deadline = t_begin + std::chrono::seconds(30);

    std::thread writer([&] {
        while (!reader_started.load(std::memory_order_acquire)) std::this_thread::yield();
        for (std::uint64_t k = 1; k <= kWrites; ++k) {
            Stamp& w = tb.write_buffer();
            for (auto& f : w.field) f = k;  // field by field, so a torn read would show
            tb.publish();
            if (k == kWrites / 2) {
                // make sure the reader takes at least one value mid-stream (interleaving is then
                // certain, not a matter of scheduling luck); bounded wait
                while (reader_latest.load(std::memory_order_acquire) == 0 &&
                       std::chrono::steady_clock::now() < deadline)
                    std::this_thread::yield();
            }
        }
    });

    std::uint64_t torn = 0, backwards = 0, distinct = 0, last = 0;
    reader_started.store(true, std::memory_order_release);
    while (true) {
        const bool fresh = tb.update();
        const Stamp& s = tb.front();
        const std::uint64_t k = s.field[0];
        for (auto f : s.field)
            if (f != k) ++torn;
        if (k < last) ++backwards;
        if (fresh) {
            ++distinct;
            if (k == last) ++backwards;  // a fresh value must be strictly newer
        }
        last = k;
        reader_latest.store(k, std::memory_order_release);
        if (k == kWrites) break;
        if (std::chrono::steady_clock::now() > deadline) {
            give_up = true;
            break;
        }
    }
    writer.join();
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_begin).count();
    EXPECT_FALSE(give_up) << "the reader never saw the last write within 30 s";
    EXPECT_EQ(torn, 0u);
    EXPECT_EQ(backwards, 0u);
    EXPECT_EQ(last, kWrites);
    EXPECT_GE(distinct, 2u);  // a value from mid-stream and the last one at least
    EXPECT_LT(seconds, 30.0);
    RecordProperty("distinct_reads", static_cast<int>(distinct));
}

}  // namespace
}  // namespace oph::haptics
