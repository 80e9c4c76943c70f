// Nothing locks, writes to a file or stream, or opens or closes one inside a haptic tick or a physics
// step (docs/architecture.md: "nothing allocates, locks or logs"). The lock and write
// counters of tests/rt_probe.hpp run on the measuring thread, so the ticks and steps are
// driven in lockstep on this thread, as NoAllocation.* drives them. Under a sanitizer the
// lock and write functions are the sanitizer's own and these tests are skipped; the
// allocation half still runs there (NoAllocation.*).
#include <gtest/gtest.h>

#include <fcntl.h>
#include <pthread.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <functional>
#include <mutex>
#include <shared_mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "haptics/devices/registry/device_registry.hpp"
#include "haptics/devices/spidar/spidar_device.hpp"
#include "haptics/devices/spidar/uart/spidar_uart.hpp"
#include "haptics/devices/trajectory_device.hpp"
#include "haptics/session/session.hpp"
#include "tests/rt_probe.hpp"
#include "tests/support/spidar_board_emulator.hpp"
#include "tests/support/test_support.hpp"

namespace oph {
namespace {

constexpr const char* kSkipReason =
    "a sanitizer owns pthread_mutex_lock and the write family in this build, so the test "
    "program cannot count them (tests/rt_probe.hpp); the normal build runs this test";

// 1000 ticks at 1 kHz and 100 physics steps of a session already in contact
test::RtCounts measure_pressing(haptics::HapticSession& session, int& in_contact) {
    session.run_lockstep(0.6);  // reach contact first, outside the region
    in_contact = 0;
    return test::measure_rt([&] {
        for (int k = 1; k <= 1000; ++k) {
            in_contact += session.tick(0.6 + 1e-3 * k).contact ? 1 : 0;
            if (k % 10 == 0) session.physics_step();
        }
    });
}

TEST(RealtimeCalls, HapticTicksAndPhysicsStepsLockNothingAndWriteNothing) {
    if (!test::counts_locks_and_writes()) GTEST_SKIP() << kSkipReason;
    for (auto kind : {CouplingDesc::Kind::None, CouplingDesc::Kind::HapticConstraint, CouplingDesc::Kind::ForceBased,
                      CouplingDesc::Kind::Xpbd}) {
        World world = make_world(find_scene("paper-box"), true);
        const Vec3 top = haptics::top_of(world.objects.at(0).model);
        haptics::DeviceCapabilities caps;
        haptics::TrajectoryDevice device(haptics::make_press_trajectory(top, 0.004), caps);
        haptics::SessionSettings ss;
        ss.coupling.kind = kind;
        ss.coupling.force_shading = true;
        haptics::HapticSession session(world, device, ss);
        int in_contact = 0;
        const test::RtCounts c = measure_pressing(session, in_contact);
        EXPECT_EQ(c.locks, 0) << to_string(kind);
        EXPECT_EQ(c.writes, 0) << to_string(kind);
        EXPECT_EQ(c.port_calls, 0) << to_string(kind);
        EXPECT_EQ(c.allocations, 0) << to_string(kind);
        EXPECT_GT(in_contact, 100) << to_string(kind) << ": the ticks must have been in contact";
    }
}

// The simulated SPIDAR-G6 in the tick: exchange, pose, safety, tensions, volts.
TEST(RealtimeCalls, SpidarTicksLockNothingAndWriteNothing) {
    if (!test::counts_locks_and_writes()) GTEST_SKIP() << kSkipReason;
    World world = make_world(find_scene("paper-box"), true);
    haptics::DeviceRequest q;
    q.kind = "spidar-sim";
    q.trajectory = haptics::make_press_trajectory(haptics::top_of(world.objects.at(0).model), 0.004);
    auto device = haptics::make_device(q);
    ASSERT_NE(dynamic_cast<const haptics::SpidarDevice*>(device.get()), nullptr);
    haptics::SessionSettings ss;
    ss.coupling.kind = CouplingDesc::Kind::HapticConstraint;
    haptics::HapticSession session(world, *device, ss);
    int in_contact = 0;
    const test::RtCounts c = measure_pressing(session, in_contact);
    EXPECT_EQ(c.locks, 0);
    EXPECT_EQ(c.writes, 0);
    EXPECT_EQ(c.port_calls, 0);
    EXPECT_EQ(c.allocations, 0);
    EXPECT_GT(in_contact, 100) << "the ticks must have been in contact";
}

// The engine alone, with every effect that has its own loop: step and blend.
TEST(RealtimeCalls, StepAndBlendLockNothingAndWriteNothing) {
    if (!test::counts_locks_and_writes()) GTEST_SKIP() << kSkipReason;
    ObjectDesc d = builtin_scene("paper-box").objects.at(0);
    d.effects.planes.push_back({Vec3::UnitY(), -0.01, 0.5});
    d.effects.dampings.push_back({1.0});
    test::Sim sim(d);
    std::vector<Vec3> force(sim.model.num_particles(), Vec3(0, -0.01, 0));
    StepInput in;
    in.external_force_N = force;
    const test::RtCounts c = test::measure_rt([&] {
        for (int s = 0; s < 50; ++s) {
            step(sim.model, sim.state, sim.workspace, in);
            blend(sim.model, sim.state, sim.surface);
        }
    });
    EXPECT_EQ(c.locks, 0);
    EXPECT_EQ(c.writes, 0);
    EXPECT_EQ(c.port_calls, 0);
    EXPECT_EQ(c.allocations, 0);
}

// The detector works: each deliberate lock or write inside the region is counted, the same
// calls outside it are not, and another thread's are not.
TEST(RealtimeCalls, TheDetectorSeesLocksAndWrites) {
    if (!test::counts_locks_and_writes()) GTEST_SKIP() << kSkipReason;
    std::mutex m;
    std::recursive_mutex rm;
    std::timed_mutex tm;
    std::shared_mutex sm;
    std::shared_timed_mutex stm;
    pthread_spinlock_t spin;
    ASSERT_EQ(pthread_spin_init(&spin, PTHREAD_PROCESS_PRIVATE), 0);
    std::FILE* null_file = std::fopen("/dev/null", "w");
    ASSERT_NE(null_file, nullptr);
    const int null_fd = ::open("/dev/null", O_WRONLY);
    ASSERT_GE(null_fd, 0);
    std::ofstream null_stream("/dev/null");
    ASSERT_TRUE(null_stream.good());
    volatile int sink = 0;

    const std::vector<std::pair<const char*, std::function<void()>>> locks = {
        {"std::mutex::lock", [&] { m.lock(); m.unlock(); }},
        {"std::lock_guard", [&] { const std::lock_guard<std::mutex> g(m); sink = sink + 1; }},
        {"std::mutex::try_lock", [&] { if (m.try_lock()) m.unlock(); }},
        {"std::recursive_mutex", [&] { rm.lock(); rm.unlock(); }},
        {"std::timed_mutex::try_lock_for", [&] { if (tm.try_lock_for(std::chrono::milliseconds(1))) tm.unlock(); }},
        {"std::shared_mutex::lock_shared", [&] { sm.lock_shared(); sm.unlock_shared(); }},
        {"std::shared_mutex::lock", [&] { sm.lock(); sm.unlock(); }},
        {"std::shared_timed_mutex::try_lock_shared_for",
         [&] { if (stm.try_lock_shared_for(std::chrono::milliseconds(1))) stm.unlock_shared(); }},
        {"std::shared_timed_mutex::try_lock_for", [&] { if (stm.try_lock_for(std::chrono::milliseconds(1))) stm.unlock(); }},
        {"pthread_spin_lock", [&] { pthread_spin_lock(&spin); pthread_spin_unlock(&spin); }},
    };
    for (const auto& [name, f] : locks) {
        const test::RtCounts c = test::measure_rt(f);
        EXPECT_GE(c.locks, 1) << name;
        EXPECT_EQ(c.writes, 0) << name;
    }

    const std::vector<std::pair<const char*, std::function<void()>>> writes = {
        {"fwrite", [&] { std::fwrite("x", 1, 1, null_file); }},
        {"fputs", [&] { std::fputs("x", null_file); }},
        {"fputc", [&] { std::fputc('x', null_file); }},
        {"fprintf", [&] { std::fprintf(null_file, "%d\n", static_cast<int>(sink)); }},
        {"fflush", [&] { std::fflush(null_file); }},
        {"write", [&] { [[maybe_unused]] const ssize_t n = ::write(null_fd, "x", 1); }},
        {"dprintf", [&] { dprintf(null_fd, "%d\n", static_cast<int>(sink)); }},
        {"std::ofstream", [&] { null_stream << "x" << std::flush; }},
    };
    for (const auto& [name, f] : writes) {
        const test::RtCounts c = test::measure_rt(f);
        EXPECT_GE(c.writes, 1) << name;
    }

    // outside the region nothing is counted, and neither is another thread inside it
    m.lock();
    m.unlock();
    std::fwrite("x", 1, 1, null_file);
    const test::RtCounts elsewhere = test::measure_rt([&] {
        std::thread t([&] {
            m.lock();
            m.unlock();
            std::fwrite("x", 1, 1, null_file);
        });
        t.join();
    });
    EXPECT_EQ(elsewhere.writes, 0);
    EXPECT_EQ(elsewhere.locks, 0);

    // opening, configuring and closing a file or device
    const std::vector<std::pair<const char*, std::function<void()>>> port_calls = {
        {"open + close", [&] { ::close(::open("/dev/null", O_RDONLY)); }},
        {"openat + close", [&] { ::close(::openat(AT_FDCWD, "/dev/null", O_RDONLY)); }},
        {"tcsetattr", [&] { termios t{}; (void)::tcsetattr(null_fd, TCSANOW, &t); }},
        {"std::ifstream", [&] { std::ifstream in("/dev/null"); }},
    };
    for (const auto& [name, f] : port_calls) {
        const test::RtCounts c = test::measure_rt(f);
        EXPECT_GE(c.port_calls, 1) << name;
    }

    ::close(null_fd);
    std::fclose(null_file);
    pthread_spin_destroy(&spin);
}

// The SPIDAR UART driver's reconnect: the tick thread hands the lost port over and takes the
// reopened one back; the reopener thread closes, opens, configures and negotiates. Fails when
// exchange() reopens the port itself.
TEST(RealtimeCalls, AUartReconnectOpensAndClosesNothingOnTheTickThread) {
    if (!test::counts_locks_and_writes()) GTEST_SKIP() << kSkipReason;
    haptics::SpidarBoardEmulator::Options eo;
    eo.link_path = "/tmp/oph_rt_reconnect_" + std::to_string(::getpid());  // a udev-like symlink
    haptics::SpidarBoardEmulator emu(eo);
    haptics::SpidarUartOptions o;
    o.port = eo.link_path;
    o.reply_timeout_us = 50000;  // a loaded machine: the replies of the connected ticks must come
    o.reconnect_interval_ms = 2;
    haptics::SpidarUart d(o);
    std::array<double, 8> volts{};
    std::array<std::int32_t, 8> counts{};
    ASSERT_TRUE(d.exchange(volts, counts));

    emu.unplug();  // the emulator's own calls, outside the measured region
    int unplugged_ok = 0;
    const test::RtCounts lost = test::measure_rt([&] {
        for (int k = 0; k < 50; ++k) {
            unplugged_ok += d.exchange(volts, counts) ? 1 : 0;
            std::this_thread::sleep_for(std::chrono::microseconds(500));
        }
    });
    EXPECT_EQ(unplugged_ok, 0) << "no device while the port is gone";
    EXPECT_FALSE(d.connected());
    EXPECT_GE(d.reopen_attempts(), 1u) << "the reopener tried while the tick ran";
    EXPECT_EQ(lost.port_calls, 0) << "the tick closed or opened the lost port itself";
    EXPECT_EQ(lost.locks, 0);

    emu.replug();
    int ticks = 0;
    const test::RtCounts back = test::measure_rt([&] {
        const auto t0 = std::chrono::steady_clock::now();
        while (d.stats().reconnects == 0 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(5)) {
            (void)d.exchange(volts, counts);
            ++ticks;
            std::this_thread::sleep_for(std::chrono::microseconds(500));
        }
        for (int k = 0; k < 20; ++k) (void)d.exchange(volts, counts);
    });
    ASSERT_EQ(d.stats().reconnects, 1u) << "after " << ticks << " ticks";
    EXPECT_TRUE(d.connected());
    EXPECT_EQ(back.port_calls, 0) << "the tick opened or configured the new port itself";
    EXPECT_EQ(back.locks, 0);
    EXPECT_TRUE(d.exchange(volts, counts)) << "the reopened port talks to the board";
}

}  // namespace
}  // namespace oph
