// Nothing allocates inside a physics step or a blend, a haptic tick or a device exchange.
// The counter (tests/rt_probe.hpp) sees every form of operator new and of malloc, on every
// thread: by interposition in a normal build, through the sanitizer's allocator hooks under
// ASan/TSan. NoAllocation.TheCounterSeesEveryFormOfAllocation proves that it does.
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <chrono>
#include <thread>
#include <unistd.h>
#include <functional>
#include <cstdlib>
#include <malloc.h>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include "haptics/devices/registry/device_registry.hpp"
#include "haptics/session/session.hpp"
#include "haptics/devices/spidar/spidar_device.hpp"
#include "tests/support/spidar_board_emulator.hpp"
#include "haptics/devices/spidar/uart/spidar_uart.hpp"
#include "haptics/devices/trajectory_device.hpp"
#include "haptics/session/threaded_session.hpp"
#include "app/core/mouse_target.hpp"
#include "tests/rt_probe.hpp"
#include "tests/sanitizers.hpp"
#include "tests/support/test_support.hpp"

namespace oph {
namespace {

using test::count_allocations;

// The pointer escapes to the optimiser: an allocation and its free cannot be elided.
void escape(void* p) { asm volatile("" : : "g"(p) : "memory"); }

struct alignas(64) Wide {  // over __STDCPP_DEFAULT_NEW_ALIGNMENT__: the aligned operator new
    double d[8];
};

// Forms this build's counter cannot see. ThreadSanitizer (clang 14) runs the malloc hooks in
// its malloc, calloc, realloc and operator new interceptors but not in aligned_alloc,
// posix_memalign or memalign, and the test program may not define those itself there (the
// sanitizer owns them). The normal build and ASan see every form; NoAllocation.* runs in
// both, so a hidden aligned_alloc in a tick is still caught there.
bool blind_to(const std::string& form) {
#if defined(OPH_TSAN)
    return form == "aligned_alloc" || form == "memalign" || form == "posix_memalign";
#else
    (void)form;
    return false;
#endif
}

// Each form, alone inside the counted region, must raise the count: a counter blind to one
// of them fails here, not silently in the tests below.
TEST(NoAllocation, TheCounterSeesEveryFormOfAllocation) {
    SCOPED_TRACE(std::string("counted by ") + test::allocation_counting_method());
    static_assert(alignof(Wide) > __STDCPP_DEFAULT_NEW_ALIGNMENT__);
    const std::vector<std::pair<std::string, std::function<void()>>> forms = {
        {"new", [] { int* p = new int(1); escape(p); delete p; }},
        {"new[]", [] { int* p = new int[7]; escape(p); delete[] p; }},
        {"nothrow new", [] { int* p = new (std::nothrow) int(1); escape(p); delete p; }},
        {"nothrow new[]", [] { int* p = new (std::nothrow) int[7]; escape(p); delete[] p; }},
        {"aligned new", [] { Wide* p = new Wide; escape(p); delete p; }},
        {"aligned new[]", [] { Wide* p = new Wide[3]; escape(p); delete[] p; }},
        {"aligned nothrow new", [] { Wide* p = new (std::nothrow) Wide; escape(p); delete p; }},
        {"aligned nothrow new[]", [] { Wide* p = new (std::nothrow) Wide[3]; escape(p); delete[] p; }},
        {"operator new(size, align_val_t)",
         [] {
             void* p = ::operator new(40, std::align_val_t{128});
             escape(p);
             ::operator delete(p, std::align_val_t{128});
         }},
        {"malloc", [] { void* p = std::malloc(40); escape(p); std::free(p); }},
        {"calloc", [] { void* p = std::calloc(5, 8); escape(p); std::free(p); }},
        {"aligned_alloc", [] { void* p = std::aligned_alloc(64, 128); escape(p); std::free(p); }},
        {"memalign", [] { void* p = memalign(64, 40); escape(p); std::free(p); }},
        {"posix_memalign",
         [] {
             void* p = nullptr;
             if (posix_memalign(&p, 64, 40) == 0) escape(p);
             std::free(p);
         }},
        {"std::vector growth", [] { std::vector<int> v(100); v.push_back(1); escape(v.data()); }},
    };
    for (const auto& [name, f] : forms) {
        if (blind_to(name)) {
            // a known blind spot, checked to still be one: when the sanitizer starts calling
            // its hooks here, this fails and the exception above should go
            EXPECT_EQ(count_allocations(f), 0) << name << ": now seen; drop it from blind_to()";
        } else {
            EXPECT_GE(count_allocations(f), 1) << name;
        }
    }
    // realloc: the first block is made outside the region, only the growth is inside
    void* p = std::malloc(8);
    escape(p);
    const long grown = count_allocations([&] {
        p = std::realloc(p, 1 << 16);
        escape(p);
    });
    std::free(p);
    EXPECT_GE(grown, 1) << "realloc";
    // and a region that allocates nothing counts nothing (frees are not allocations)
    int* q = new int(3);
    escape(q);
    EXPECT_EQ(count_allocations([&] { delete q; }), 0);
}

TEST(NoAllocation, StepAndBlendAllocateNothing) {
    ObjectDesc d = builtin_scene("paper-box").objects.at(0);
    d.effects.planes.push_back({Vec3::UnitY(), -0.01, 0.5});
    d.effects.dampings.push_back({1.0});
    test::Sim sim(d);
    std::vector<Vec3> force(sim.model.num_particles(), Vec3(0, -0.01, 0));
    StepInput in;
    in.external_force_N = force;
    const long n = count_allocations([&] {
        for (int s = 0; s < 50; ++s) {
            step(sim.model, sim.state, sim.workspace, in);
            blend(sim.model, sim.state, sim.surface);
        }
    });
    EXPECT_EQ(n, 0);
    // the counter works: a vector that grows is seen (its data escapes: clang elides a
    // new/delete pair it sees whole, as it did under TSan at -O2)
    EXPECT_GT(count_allocations([] {
                  std::vector<int> v(100);
                  v.push_back(1);
                  escape(v.data());
              }),
              0);
}

TEST(NoAllocation, HapticTicksAndCoupledPhysicsStepsAllocateNothing) {
    for (auto kind : {CouplingDesc::Kind::HapticConstraint, CouplingDesc::Kind::ForceBased, CouplingDesc::Kind::Xpbd}) {
        World world = make_world(find_scene("paper-box"), true);
        const Vec3 top = haptics::top_of(world.objects.at(0).model);
        haptics::DeviceCapabilities caps;
        haptics::TrajectoryDevice device(haptics::make_press_trajectory(top, 0.004), caps);
        haptics::SessionSettings ss;
        ss.coupling.kind = kind;
        ss.coupling.force_shading = true;
        haptics::HapticSession session(world, device, ss);
        session.run_lockstep(0.6);  // reach contact first
        int in_contact = 0;
        long n = count_allocations([&] {
            for (int k = 1; k <= 1000; ++k) {
                in_contact += session.tick(0.6 + 1e-3 * k).contact ? 1 : 0;
                if (k % 10 == 0) session.physics_step();
            }
        });
        EXPECT_EQ(n, 0) << to_string(kind);
        EXPECT_GT(in_contact, 100) << "the ticks must have been in contact";
    }
}

// A 6-DOF tool's ticks (the tool proxy's gather, active-set solves and shares, the wrench)
// and the physics steps coupled to its contacts, each coupling kind; and on the simulated
// SPIDAR-G6, whose wrench goes through its safety to the tensions.
TEST(NoAllocation, ToolTicksAndTheirCoupledStepsAllocateNothing) {
    for (auto kind : {CouplingDesc::Kind::HapticConstraint, CouplingDesc::Kind::ForceBased, CouplingDesc::Kind::Xpbd}) {
        for (const bool spidar : {false, true}) {
            World world = make_world(find_scene("paper-box"), true);
            haptics::DeviceRequest q;
            q.kind = spidar ? "spidar-sim" : "trajectory";
            q.trajectory = haptics::make_press_trajectory(haptics::top_of(world.objects.at(0).model) + Vec3(0, 0.002, 0), 0.004);
            auto device = haptics::make_device(q);
            haptics::SessionSettings ss;
            ss.coupling.kind = kind;
            ss.tool = haptics::builtin_capsule();
            haptics::HapticSession session(world, *device, ss);
            session.run_lockstep(0.6);
            int in_contact = 0;
            const long n = count_allocations([&] {
                for (int k = 1; k <= 1000; ++k) {
                    in_contact += session.tick(0.6 + 1e-3 * k).contact ? 1 : 0;
                    if (k % 10 == 0) session.physics_step();
                }
            });
            EXPECT_EQ(n, 0) << to_string(kind) << (spidar ? " spidar" : "");
            EXPECT_GT(in_contact, 100) << "the ticks must have been in contact";
        }
    }
}

// The SPIDAR-G6 tick (exchange, pose, safety, tensions, volts) inside a coupled session.
TEST(NoAllocation, SpidarTicksAllocateNothing) {
    World world = make_world(find_scene("paper-box"), true);
    haptics::DeviceRequest q;
    q.kind = "spidar-sim";
    q.trajectory = haptics::make_press_trajectory(haptics::top_of(world.objects.at(0).model), 0.004);
    auto device = haptics::make_device(q);
    const auto* spidar = dynamic_cast<const haptics::SpidarDevice*>(device.get());
    ASSERT_NE(spidar, nullptr);
    haptics::SessionSettings ss;
    ss.coupling.kind = CouplingDesc::Kind::HapticConstraint;
    haptics::HapticSession session(world, *device, ss);
    session.run_lockstep(0.6);
    int in_contact = 0;
    const long n = count_allocations([&] {
        for (int k = 1; k <= 1000; ++k) {
            in_contact += session.tick(0.6 + 1e-3 * k).contact ? 1 : 0;
            if (k % 10 == 0) session.physics_step();
        }
    });
    EXPECT_EQ(n, 0);
    EXPECT_GT(in_contact, 100) << "the ticks must have been in contact";
    EXPECT_GT(spidar->diagnostics().ticks, 1000u);
}

// The window's runtime: the 1 kHz thread reading the mouse target through the simulated
// SPIDAR-G6, the physics thread, and live coupling changes (kind, k_f, k_c) taken by both
// while the grip is in contact. The counter sees every thread, this one's set() calls too.
TEST(NoAllocation, ThreadedMouseTicksWithLiveCouplingChangesAllocateNothing) {
    World world = make_world(find_scene("paper-box"), true);  // a flat top: contact for sure
    const Vec3 top = haptics::top_of(world.objects.at(0).model);
    app::MouseTarget mouse;
    mouse.set(top + Vec3(0.0, 0.01, 0.0));
    haptics::DeviceRequest q;
    q.kind = "spidar-sim";
    app::MouseTarget* m = &mouse;
    q.target = [m](double) { return m->get_for_loop(); };
    auto device = haptics::make_device(q);
    haptics::SessionSettings ss;
    ss.coupling.kind = CouplingDesc::Kind::HapticConstraint;
    haptics::ThreadedSession session(world, *device, ss);
    session.start();
    mouse.set(top - Vec3(0.0, 0.005, 0.0));
    std::this_thread::sleep_for(std::chrono::milliseconds(600));  // into contact, buffers warm
    const long ticks_before = session.haptic_ticks();
    CouplingDesc c = ss.coupling;
    const long n = count_allocations([&] {
        for (int k = 0; k < 6; ++k) {
            c.kind = k % 2 == 0 ? CouplingDesc::Kind::Xpbd : CouplingDesc::Kind::HapticConstraint;
            c.k_f_N_per_m = 200.0 + 50.0 * k;
            c.k_c = 0.5 + 0.05 * k;
            session.set_coupling(c);
            mouse.set(top - Vec3(0.0, 0.004 + 0.0005 * k, 0.0));
            std::this_thread::sleep_for(std::chrono::milliseconds(60));
        }
    });
    const long ticks = session.haptic_ticks() - ticks_before;
    const bool contact = session.latest_tick().contact;
    session.stop();
    EXPECT_EQ(n, 0);
    EXPECT_GT(ticks, 250);  // 360 ms at 1 kHz: the loop ran through the changes
    EXPECT_TRUE(contact) << "the grip must be in the box";
}

TEST(NoAllocation, SpidarUartExchangesAllocateNothingEvenWithFaults) {
    // The driver's 1 kHz exchange against the board emulator (its thread allocates nothing
    // in steady state either): good ticks, garbage, short replies, a silent board, and the
    // reconnect path after an unplug.
    const std::string link = "/tmp/oph_noalloc_spidar_" + std::to_string(::getpid());
    haptics::SpidarBoardEmulator::Options eo;
    eo.link_path = link;
    haptics::SpidarBoardEmulator emu(eo);
    haptics::SpidarUartOptions o;
    o.port = link;
    o.reply_timeout_us = 5000;
    o.reconnect_interval_ms = 1;
    haptics::SpidarUart d(o);
    std::array<double, 8> volts{};
    std::array<std::int32_t, 8> counts{};
    int ok = 0;
    auto ticks = [&](int n) {
        for (int k = 0; k < n; ++k) {
            volts[static_cast<std::size_t>(k % 8)] = 0.01 * (k % 50);
            ok += d.exchange(volts, counts) ? 1 : 0;
        }
    };
    long n = count_allocations([&] {
        ticks(100);
        emu.inject_garbage(10, 30);
        ticks(20);
        emu.drop_reply_bytes(5, 3);
        ticks(20);
        emu.set_silent(1, true);
        ticks(10);
        emu.set_silent(1, false);
        ticks(10);
        emu.unplug();
        ticks(5);
    });
    EXPECT_EQ(n, 0);
    emu.replug();  // makes a new pty (allocates, outside the loop)
    n = count_allocations([&] {
        for (int k = 0; k < 2000 && d.stats().reconnects == 0; ++k) {
            ticks(1);
            std::this_thread::sleep_for(std::chrono::microseconds(200));
        }
        ticks(20);
    });
    EXPECT_EQ(n, 0);
    EXPECT_EQ(d.stats().reconnects, 1u);
    EXPECT_GT(ok, 140);  // the counted ticks did talk to the board
}

}  // namespace
}  // namespace oph
