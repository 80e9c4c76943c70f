// The SPIDAR-G6 UART driver against the board emulator on a pseudo-terminal
// (shared/docs/spidar-uart.md): enumeration, negotiation, currents, counts, faults, reconnect.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/spidar_board_emulator.hpp"
#include "haptics/devices/spidar/uart/spidar_uart.hpp"

namespace oph::haptics {
namespace {

using Clock = std::chrono::steady_clock;
using Emulator = SpidarBoardEmulator;

/// Correctness tests wait generously for replies (a loaded CI machine); only the stall test
/// runs with the driver's default budget.
SpidarUartOptions relaxed(const std::string& port) {
    SpidarUartOptions o;
    o.port = port;
    o.reply_timeout_us = 50000;
    o.probe_timeout_us = 60000;  // per id: 7 absent ids cost 0.42 s
    return o;
}

Emulator::Options boards(std::vector<int> ids) {
    Emulator::Options o;
    o.boards.clear();
    for (int id : ids) o.boards.push_back({id, uart::kB5mModel});
    return o;
}

/// Waits (up to 1 s) until the emulated board has applied `n` CI_CURRENT packets.
bool wait_for_commands(const Emulator& emu, int id, std::uint64_t n) {
    const auto t0 = Clock::now();
    while (emu.current_commands(id) < n)
        if (Clock::now() - t0 > std::chrono::seconds(1)) return false;
    return true;
}

std::string expect_throw(const SpidarUartOptions& o) {
    try {
        SpidarUart d(o);
    } catch (const std::runtime_error& e) {
        return e.what();
    }
    ADD_FAILURE() << "SpidarUart(" << o.port << ") did not throw";
    return "";
}

/// A private directory for symlinks, removed at the end of the test.
struct TempDir {
    std::string path;
    TempDir() {
        char tmpl[] = "/tmp/oph_spidar_XXXXXX";
        path = ::mkdtemp(tmpl);
    }
    ~TempDir() { std::filesystem::remove_all(path); }
};

TEST(SpidarUart, EnumeratesOneB5mWithTheFirmwareDefaultId) {
    Emulator emu(Emulator::Options{});  // one B5M, id 1
    SpidarUart d(relaxed(emu.port()));
    ASSERT_EQ(d.boards().size(), 1u);
    const SpidarBoardInfo& b = d.boards()[0];
    EXPECT_EQ(b.id, 1);
    EXPECT_EQ(b.model, 7);
    EXPECT_EQ(b.n_target, 12);
    EXPECT_EQ(b.n_motor, 8);
    EXPECT_EQ(b.n_current, 0);  // the firmware reports 0 ...
    EXPECT_EQ(b.n_force, 4);
    EXPECT_EQ(d.motor_count(), 8);  // ... the host's table gives the 8 D/A channels
    EXPECT_EQ(emu.headers_seen(1, uart::kBoardInfo), 1u);  // probed once, under its own id
    EXPECT_EQ(emu.current_commands(1), 1u);                 // the start-up exchange
    // every probe's 66 zeros were skipped between packets (8 ids probed)
    EXPECT_GE(emu.skipped_bytes(1), 8u * (uart::kProbeLeadingZeros + uart::kProbeTrailingZeros));
    EXPECT_NE(d.describe().find(emu.port()), std::string::npos) << d.describe();
    EXPECT_NE(d.describe().find("B5M (model 7), 8 motors, 8 currents (board reports 0), 4 forces"),
              std::string::npos)
        << d.describe();
}

TEST(SpidarUart, EnumeratesTwoBoardsAndNumbersChannelsBoardByBoard) {
    Emulator emu(boards({5, 2}));
    SpidarUart d(relaxed(emu.port()));
    ASSERT_EQ(d.boards().size(), 2u);
    EXPECT_EQ(d.boards()[0].id, 2);  // probed in id order
    EXPECT_EQ(d.boards()[1].id, 5);
    EXPECT_EQ(d.motor_count(), 16);
    std::array<std::int32_t, 8> p2{}, p5{};
    for (int i = 0; i < 8; ++i) {
        p2[static_cast<std::size_t>(i)] = 100 + i;
        p5[static_cast<std::size_t>(i)] = -200 - i;
    }
    emu.set_positions(2, p2);
    emu.set_positions(5, p5);
    std::array<double, 16> volts{};
    volts[1] = 0.1;   // board 2, slot 1
    volts[9] = -0.2;  // board 5, slot 1: current channel 9, not motor index 1 of that board
    std::array<std::int32_t, 16> counts{};
    ASSERT_TRUE(d.exchange(volts, counts));
    for (int i = 0; i < 8; ++i) {
        EXPECT_EQ(counts[static_cast<std::size_t>(i)], 100 + i);
        EXPECT_EQ(counts[static_cast<std::size_t>(8 + i)], -200 - i);
    }
    ASSERT_TRUE(wait_for_commands(emu, 2, 2));
    ASSERT_TRUE(wait_for_commands(emu, 5, 2));
    EXPECT_EQ(emu.currents(2)[1], 124);   // trunc(0.1 x 4096/3.3 = 124.1)
    EXPECT_EQ(emu.currents(5)[1], -248);  // trunc(-248.2)
    EXPECT_EQ(emu.currents(2)[0], 0);
    EXPECT_EQ(emu.currents(5)[0], 0);
}

TEST(SpidarUart, NegotiatesEveryBoardsCommandLengths) {
    Emulator emu(boards({0, 3}));
    std::array<std::int32_t, 8> p0{};
    p0.fill(-1234);
    emu.set_positions(0, p0);  // read by the start-up exchange
    SpidarUart d(relaxed(emu.port()));
    for (int board : {0, 3}) {
        for (int target : {0, 3}) {
            const auto t = emu.negotiated_lengths(board, target);
            ASSERT_TRUE(t.has_value()) << "board " << board << " has no table for id " << target;
            EXPECT_EQ(*t, uart::kB5mCommandLength);
        }
        for (int absent : {1, 2, 4, 5, 6, 7}) EXPECT_FALSE(emu.negotiated_lengths(board, absent).has_value());
        EXPECT_EQ(emu.headers_seen(board, uart::kSetCmdLen), 1u);
    }
    // board id 0: its NONE header is 0x00, the padding byte, which no board may take for a
    // packet; ticks work and no reply-less header confuses the reader
    std::array<double, 16> volts{};
    std::array<std::int32_t, 16> counts{};
    for (int tick = 0; tick < 20; ++tick) ASSERT_TRUE(d.exchange(volts, counts)) << "tick " << tick;
    EXPECT_EQ(counts[0], -1234);
    EXPECT_EQ(counts[8], 0);
    EXPECT_EQ(emu.headers_seen(0, uart::kNone), 0u);
    EXPECT_EQ(d.stats().resyncs, 0u);
}

TEST(SpidarUart, TheAutomaticReplyBudgetGrowsWithTheBoards) {
    Emulator emu(boards({2, 6}));
    SpidarUartOptions o = relaxed(emu.port());
    o.reply_timeout_us = 0;  // auto: 600 us + the second board's 61 bytes x 5 us at 2 Mbit/s
    SpidarUart d(o);
    EXPECT_NE(d.describe().find("reply timeout 905 us"), std::string::npos) << d.describe();
}

TEST(SpidarUart, WritesTheEncoderMaskOnlyWhenAsked) {
    Emulator emu(boards({1, 2}));
    {
        SpidarUart d(relaxed(emu.port()));  // as Springhead: no SET_PARAM
        EXPECT_EQ(emu.headers_seen(1, uart::kSetParam), 0u);
    }
    SpidarUartOptions o = relaxed(emu.port());
    o.encoder_mask = 0x000000A5u;
    SpidarUart d(o);
    EXPECT_EQ(emu.headers_seen(1, uart::kSetParam), 1u);
    EXPECT_EQ(emu.encoder_mask(1), 0xA5u);
    EXPECT_EQ(emu.encoder_mask(2), 0xA5u);
    // the 34-byte packets were framed right: the CI_CURRENT that followed was understood
    std::array<double, 16> volts{};
    volts[15] = 0.5;
    std::array<std::int32_t, 16> counts{};
    ASSERT_TRUE(d.exchange(volts, counts));
    ASSERT_TRUE(wait_for_commands(emu, 2, 3));
    EXPECT_EQ(emu.currents(2)[7], 620);  // trunc(0.5 x 4096 / 3.3 = 620.6)
}

TEST(SpidarUart, VoltsBecomeClampedSdecDigitsWithTheX5rSigns) {
    // method: 0.091 V/N on even motors, -0.091 on odd; 6 N -> 677 digits, 0.3 N -> 33 (spidar-uart.md §6)
    EXPECT_EQ(SpidarUart::volts_to_digits(6.0 * 0.091), 677);
    EXPECT_EQ(SpidarUart::volts_to_digits(0.3 * -0.091), -33);
    EXPECT_EQ(SpidarUart::volts_to_digits(3.3), 1024);     // not 4095: the board saturates at 1024
    EXPECT_EQ(SpidarUart::volts_to_digits(-100.0), -1024);
    EXPECT_EQ(SpidarUart::volts_to_digits(std::nan("")), 0);

    Emulator emu(Emulator::Options{});
    SpidarUart d(relaxed(emu.port()));
    const std::array<double, 8> volts = {6.0 * 0.091, 6.0 * -0.091, 0.3 * 0.091, 0.3 * -0.091, 5.0, -5.0, 0.0, 1e-4};
    std::array<std::int32_t, 8> counts{};
    ASSERT_TRUE(d.exchange(volts, counts));
    ASSERT_TRUE(wait_for_commands(emu, 1, 2));
    const std::array<std::int16_t, 8> expected = {677, -677, 33, -33, 1024, -1024, 0, 0};
    EXPECT_EQ(emu.currents(1), expected);
}

TEST(SpidarUart, RepliesPredateTheirPacketsCurrents) {
    // The board snapshots at header time and applies the currents after the last byte, so
    // tick k's counts show the currents of ticks < k (spidar-uart.md §6: one tick of lag).
    Emulator emu(Emulator::Options{});
    emu.set_motion([](int, std::span<std::int32_t> pos, std::span<const std::int16_t> cur) {
        for (std::size_t i = 0; i < pos.size(); ++i) pos[i] += cur[i];  // 1 count per digit per tick
    });
    SpidarUart d(relaxed(emu.port()));
    std::array<std::int32_t, 8> counts{};
    std::array<double, 8> volts{};
    volts[0] = 100.0 / uart::kDigitsPerVolt + 1e-9;  // 100 digits
    volts[3] = -50.0 / uart::kDigitsPerVolt - 1e-9;  // -50 digits
    ASSERT_TRUE(d.exchange(volts, counts));
    EXPECT_EQ(counts[0], 0);  // snapshot before these currents
    ASSERT_TRUE(wait_for_commands(emu, 1, 2));
    ASSERT_TRUE(d.exchange(volts, counts));
    EXPECT_EQ(counts[0], 100);
    EXPECT_EQ(counts[3], -50);
    ASSERT_TRUE(wait_for_commands(emu, 1, 3));
    ASSERT_TRUE(d.exchange(volts, counts));
    EXPECT_EQ(counts[0], 200);
    EXPECT_EQ(counts[3], -100);
}

TEST(SpidarUart, ALateReplyIsTheHeaderTimeSnapshotAndIsTakenNextTick) {
    // The board answers 20 ms after the header, far past the driver's 300 us budget (and past
    // any preemption of this test on a loaded machine): the first tick reports a miss; each
    // later tick's drain takes the previous tick's late reply (new counts: the tick reports
    // true), which holds the positions at header time, not those set while it was pending.
    Emulator::Options eo;
    eo.reply_delay_us = 20000;
    Emulator emu(eo);
    SpidarUartOptions o = relaxed(emu.port());
    o.reply_timeout_us = 300;
    SpidarUart d(o);
    std::array<std::int32_t, 8> pos{}, counts{};
    const std::array<double, 8> volts{};
    for (int tick = 1; tick <= 5; ++tick) {
        pos.fill(10 * tick);
        emu.set_positions(1, pos);
        EXPECT_EQ(d.exchange(volts, counts), tick > 1) << "tick " << tick;
        EXPECT_EQ(counts[0], 10 * (tick - 1)) << "tick " << tick;  // the previous tick's late reply
        // once the board has parsed this tick's header (its thread may lag on a busy machine),
        // new positions must not appear in the reply it is about to send
        const auto t0 = Clock::now();
        while (emu.headers_seen(1, uart::kCurrent) < static_cast<std::uint64_t>(tick + 1) &&
               Clock::now() - t0 < std::chrono::seconds(1)) {
        }
        pos.fill(-999);
        emu.set_positions(1, pos);
        std::this_thread::sleep_for(std::chrono::milliseconds(40));
    }
    EXPECT_EQ(d.stats().dropped_replies, 1u);  // only the first tick brought nothing
    EXPECT_EQ(d.stats().resyncs, 0u);
}

TEST(SpidarUart, CountsUnwrapAcrossThe16BitWrapBothWays) {
    Emulator emu(Emulator::Options{});
    // start next to the int16 and uint16 boundaries; X5R: paying out lowers even motors' counts
    const std::array<std::int32_t, 8> start = {-32000, 32000, 1000, 65000, -65000, 32767, -32768, 0};
    emu.set_positions(1, start);
    SpidarUart d(relaxed(emu.port()));
    std::array<std::int32_t, 8> pos = start, counts{}, offset{};
    for (std::size_t i = 0; i < 8; ++i)  // the driver starts at the sign-extended 16-bit value
        offset[i] = start[i] - static_cast<std::int16_t>(static_cast<std::uint16_t>(start[i]));
    const std::array<double, 8> volts{};
    for (int tick = 0; tick < 300; ++tick) {
        for (std::size_t i = 0; i < 8; ++i) {
            const std::int32_t step = 97 + 61 * static_cast<std::int32_t>(i);  // <= 524 counts per tick
            pos[i] += (i % 2 == 0) ? -step : step;
        }
        emu.set_positions(1, pos);
        ASSERT_TRUE(d.exchange(volts, counts)) << "tick " << tick;
        for (std::size_t i = 0; i < 8; ++i) ASSERT_EQ(counts[i], pos[i] - offset[i]) << "motor " << i << " tick " << tick;
    }
    // 300 ticks moved every motor by 29,100 to 157,200 counts: past the int16 range and
    // across the 16-bit wrap several times, both directions
    EXPECT_LT(counts[0], -32768 - 20000);
    EXPECT_GT(counts[7], 2 * 65536);
    EXPECT_EQ(d.stats().dropped_replies, 0u);
    EXPECT_EQ(d.stats().exchanges, 300u);
    // one CI_CURRENT per tick and no per-tick BOARD_INFO (the reference's leftover probe)
    EXPECT_EQ(emu.headers_seen(1, uart::kCurrent), 301u);  // + the start-up exchange
    EXPECT_EQ(emu.headers_seen(1, uart::kBoardInfo), 1u);
}

TEST(SpidarUart, AnImplausibleJumpIsTakenOnlyAtTheSpeedBound) {
    // No checksum: a reply that moves a string more than max_count_step per elapsed tick is
    // taken for a false header. A real 3000-count move is accepted once 3 ticks have passed.
    Emulator emu(Emulator::Options{});
    SpidarUartOptions o = relaxed(emu.port());
    o.max_count_step = 1024;
    SpidarUart d(o);
    std::array<std::int32_t, 8> pos{}, counts{};
    pos[0] = 3000;
    emu.set_positions(1, pos);
    const std::array<double, 8> volts{};
    EXPECT_FALSE(d.exchange(volts, counts));  // bound 1024
    EXPECT_EQ(counts[0], 0);
    EXPECT_FALSE(d.exchange(volts, counts));  // bound 2048
    EXPECT_TRUE(d.exchange(volts, counts));   // bound 3072
    EXPECT_EQ(counts[0], 3000);
    EXPECT_EQ(d.stats().dropped_replies, 2u);
}

TEST(SpidarUart, DroppedBytesResynchroniseAndAreCounted) {
    Emulator emu(Emulator::Options{});
    SpidarUart d(relaxed(emu.port()));
    std::array<std::int32_t, 8> pos{}, counts{};
    const std::array<double, 8> volts{};
    ASSERT_TRUE(d.exchange(volts, counts));
    emu.drop_reply_bytes(3, 7);  // the next 3 replies are 34 bytes instead of 41
    std::vector<bool> ok;
    for (int tick = 1; tick <= 10; ++tick) {
        pos.fill(10 * tick);
        emu.set_positions(1, pos);
        ok.push_back(d.exchange(volts, counts));
        if (ok.back()) {
            for (std::size_t i = 0; i < 8; ++i) ASSERT_EQ(counts[i], 10 * tick) << "tick " << tick;
        } else {
            for (std::size_t i = 0; i < 8; ++i) ASSERT_EQ(counts[i], 0) << "held value, tick " << tick;
        }
    }
    const std::vector<bool> expected = {false, false, false, true, true, true, true, true, true, true};
    EXPECT_EQ(ok, expected);
    EXPECT_EQ(d.stats().dropped_replies, 3u);
    EXPECT_EQ(d.stats().resyncs, 3u);  // each short packet discarded once, at the next tick
}

TEST(SpidarUart, GarbageOnTheLineIsSkippedAndCounted) {
    Emulator emu(Emulator::Options{});
    SpidarUart d(relaxed(emu.port()));
    std::array<std::int32_t, 8> pos{}, counts{};
    const std::array<double, 8> volts{};
    emu.inject_garbage(5, 40);  // 40 random bytes before each of the next 5 replies
    for (int tick = 1; tick <= 10; ++tick) {
        for (std::size_t i = 0; i < 8; ++i) pos[i] = 37 * tick * (i % 2 ? 1 : -1);
        emu.set_positions(1, pos);
        ASSERT_TRUE(d.exchange(volts, counts)) << "tick " << tick;
        for (std::size_t i = 0; i < 8; ++i) ASSERT_EQ(counts[i], pos[i]) << "tick " << tick;
    }
    EXPECT_EQ(d.stats().dropped_replies, 0u);
    EXPECT_EQ(d.stats().resyncs, 5u);  // one run of skipped bytes per garbage burst
}

TEST(SpidarUart, ASilentBoardDoesNotStallTheLoopAndRecovers) {
    Emulator emu(Emulator::Options{});
    SpidarUartOptions o;  // the driver's default reply budget (auto: 600 us for one board)
    o.port = emu.port();
    SpidarUart d(o);
    std::array<std::int32_t, 8> pos{}, counts{};
    const std::array<double, 8> volts{};
    emu.set_silent(1, true);
    pos.fill(400);
    emu.set_positions(1, pos);
    const auto dropped0 = d.stats().dropped_replies;
    double worst_s = 0.0;
    std::array<double, 100> tick_s{};
    const auto t0 = Clock::now();
    for (int tick = 0; tick < 100; ++tick) {
        const auto ts = Clock::now();
        ASSERT_FALSE(d.exchange(volts, counts));
        tick_s[static_cast<std::size_t>(tick)] = std::chrono::duration<double>(Clock::now() - ts).count();
        worst_s = std::max(worst_s, tick_s[static_cast<std::size_t>(tick)]);
        ASSERT_EQ(counts[0], 0);  // the last good value is held
    }
    const double total_s = std::chrono::duration<double>(Clock::now() - t0).count();
    std::sort(tick_s.begin(), tick_s.end());
    // A stall bound, not a speed target: the reference driver spends ~165 ms per missing
    // header; here a silent tick costs its 600 us budget plus scheduling. The margins allow
    // for a loaded machine (2 cores shared): each tick < 20 ms, the median < 2 ms.
    EXPECT_LT(worst_s, 0.020);
    EXPECT_LT(0.5 * (tick_s[49] + tick_s[50]), 0.002);
    EXPECT_GE(tick_s[0], 600e-6);  // every tick did wait its budget for the reply
    EXPECT_GE(total_s, 100 * 600e-6);
    EXPECT_NE(d.describe().find("reply timeout 600 us"), std::string::npos) << d.describe();
    EXPECT_EQ(d.stats().dropped_replies - dropped0, 100u);

    emu.set_silent(1, false);
    int ticks_to_recover = 0;
    while (!d.exchange(volts, counts) && ticks_to_recover < 200) ++ticks_to_recover;
    EXPECT_LT(ticks_to_recover, 200);
    EXPECT_EQ(counts[0], 400);
    EXPECT_EQ(counts[7], 400);
}

// A USB bridge that delivers every reply 0.8 or 1.2 ms late (past the 600 us budget): each
// tick takes the previous tick's reply, reports true and the counts keep moving.
TEST(SpidarUart, ASteadyLateReplyKeepsTheCountsUpdating) {
    for (const long latency_us : {800L, 1200L}) {
        Emulator::Options eo;
        eo.reply_delay_us = latency_us;
        Emulator emu(eo);
        SpidarUartOptions o = relaxed(emu.port());
        o.reply_timeout_us = 0;  // the automatic 600 us budget, shorter than the latency
        SpidarUart d(o);
        std::array<std::int32_t, 8> pos{}, counts{};
        const std::array<double, 8> volts{};
        int fresh = 0, moved = 0;
        std::int32_t last = 0;
        auto next = Clock::now();
        for (int tick = 1; tick <= 100; ++tick) {
            next += std::chrono::milliseconds(1);  // paced at 1 kHz
            std::this_thread::sleep_until(next);
            pos.fill(3 * tick);  // the string moves 3 counts per tick
            emu.set_positions(1, pos);
            if (d.exchange(volts, counts)) ++fresh;
            if (counts[0] != last) ++moved;
            last = counts[0];
        }
        // loaded-machine margins; without taking late replies no tick would be fresh
        EXPECT_GT(fresh, 60) << latency_us << " us";
        EXPECT_GT(moved, 60) << latency_us << " us";
        EXPECT_GE(counts[0], 3 * 90) << latency_us << " us: at most a few ticks behind";
    }
}

TEST(SpidarUart, ReconnectsWhenThePortComesBack) {
    TempDir dir;
    Emulator::Options eo;
    eo.link_path = dir.path + "/ttyUSB0";  // a stable name, like a udev symlink
    Emulator emu(eo);
    // the relaxed 50 ms reply budget: a 5 ms one missed the first reply on a loaded machine
    // (a clean-clone CI run with other builds beside it); without a port an exchange waits
    // for nothing whatever the budget
    SpidarUartOptions o = relaxed(eo.link_path);
    o.reconnect_interval_ms = 5;
    SpidarUart d(o);
    std::array<std::int32_t, 8> pos{}, counts{};
    const std::array<double, 8> volts{};
    pos.fill(-300);
    emu.set_positions(1, pos);
    ASSERT_TRUE(d.exchange(volts, counts));
    EXPECT_EQ(counts[2], -300);

    emu.unplug();
    EXPECT_FALSE(d.exchange(volts, counts));  // sees the hang-up
    EXPECT_FALSE(d.connected());
    // no device until the reopener has the port back: each tick says so, and fast
    const auto lost_at = Clock::now();
    while (d.last_reopen_error() == 0 && Clock::now() - lost_at < std::chrono::seconds(3)) {
        const auto t = Clock::now();
        EXPECT_FALSE(d.exchange(volts, counts));
        EXPECT_LT(Clock::now() - t, std::chrono::milliseconds(50)) << "an exchange with no port waits for nothing";
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    EXPECT_EQ(d.last_reopen_error(), ENOENT);  // the link is gone while unplugged
    EXPECT_EQ(d.stats().reconnects, 0u);
    EXPECT_EQ(counts[2], -300);

    pos.fill(-700);
    emu.set_positions(1, pos);
    emu.replug();
    bool back = false;
    const auto t0 = Clock::now();
    while (!back && Clock::now() - t0 < std::chrono::seconds(3)) {
        back = d.exchange(volts, counts);
        if (!back) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    ASSERT_TRUE(back);
    EXPECT_TRUE(d.connected());
    EXPECT_EQ(d.stats().reconnects, 1u);
    EXPECT_EQ(counts[2], -700);
    EXPECT_EQ(emu.headers_seen(1, uart::kSetCmdLen), 2u);  // renegotiated on the new line
}

TEST(SpidarUart, AMissingPortIsNamedWithTheError) {
    const std::string msg = expect_throw(relaxed("/dev/ttyUSB_oph_missing"));
    EXPECT_NE(msg.find("cannot open serial port '/dev/ttyUSB_oph_missing'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("No such file or directory"), std::string::npos) << msg;

    TempDir dir;
    const std::string file = dir.path + "/not_a_tty";
    ::close(::open(file.c_str(), O_CREAT | O_WRONLY, 0600));
    const std::string msg2 = expect_throw(relaxed(file));
    EXPECT_NE(msg2.find("not a serial port"), std::string::npos) << msg2;
    EXPECT_NE(msg2.find(file), std::string::npos) << msg2;
}

TEST(SpidarUart, OutOfRangeOptionsAreNamed) {
    SpidarUartOptions o = relaxed("/dev/null");
    o.max_count_step = 0;
    try {
        SpidarUart d(o);
        ADD_FAILURE() << "no error";
    } catch (const std::invalid_argument& e) {
        EXPECT_STREQ(e.what(), "SpidarUartOptions.max_count_step = 0: expected 1 to 32768");
    }
    o = relaxed("/dev/null");
    o.reply_timeout_us = -5;
    EXPECT_THROW(SpidarUart d(o), std::invalid_argument);
    o = relaxed("");
    EXPECT_THROW(SpidarUart d(o), std::invalid_argument);
}

TEST(SpidarUart, APortWithoutBoardsSaysWhatWasTried) {
    // a pty nobody answers on
    const int m = ::posix_openpt(O_RDWR | O_NOCTTY);
    ASSERT_GE(m, 0);
    ASSERT_EQ(::grantpt(m), 0);
    ASSERT_EQ(::unlockpt(m), 0);
    const std::string slave = ::ptsname(m);
    SpidarUartOptions o = relaxed(slave);
    o.probe_timeout_us = 2000;
    const std::string msg = expect_throw(o);
    ::close(m);
    EXPECT_NE(msg.find("no SPIDAR motor board answered on '" + slave + "'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("probed board ids 0-7"), std::string::npos) << msg;
}

TEST(SpidarUart, AnUnsupportedModelIsNamedNotDereferenced) {
    Emulator::Options eo;
    eo.boards = {{4, 3}};  // a B2M at id 4
    Emulator emu(eo);
    const std::string msg = expect_throw(relaxed(emu.port()));
    EXPECT_NE(msg.find("id 4: B2M (model 3)"), std::string::npos) << msg;
    EXPECT_NE(msg.find("B5M (model 7) only"), std::string::npos) << msg;
}

}  // namespace
}  // namespace oph::haptics
