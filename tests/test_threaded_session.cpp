// The multi-rate runtime: the haptic side and the physics side on their own threads.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "haptics/session/threaded_session.hpp"
#include "haptics/devices/trajectory_device.hpp"

namespace oph::haptics {
namespace {

TEST(ThreadedSession, PressesThePaperBoxInRealTime) {
    World world = make_world(find_scene("paper-box"), true);
    const Vec3 top = top_of(world.objects.at(0).model);
    PressTiming fast;
    fast.approach_s = 0.1;
    fast.press_s = 0.3;
    fast.hold_s = 0.4;
    fast.release_s = 0.2;
    DeviceCapabilities caps;
    caps.max_force_N = 20.0;
    TrajectoryDevice device(make_press_trajectory(top, 0.004, fast), caps);
    SessionSettings ss;
    ss.coupling.kind = CouplingDesc::Kind::HapticConstraint;
    ThreadedSession session(world, device, ss);
    session.record_ticks(200);  // fewer slots than ticks: the rest are counted, not kept
    session.start();
    EXPECT_FALSE(session.realtime().message.empty()) << "it must say whether SCHED_FIFO was granted";
    std::this_thread::sleep_for(std::chrono::milliseconds(650));  // inside the hold
    const TickRecord held = session.latest_tick();
    EXPECT_THROW(session.record_ticks(10), ModelError) << "not while running";
    // a live change of the coupling: bad values are refused by name, good ones taken
    CouplingDesc bad = ss.coupling;
    bad.k_c = 1.5;
    EXPECT_THROW(session.set_coupling(bad), ModelError);
    CouplingDesc stiffer = ss.coupling;
    stiffer.k_f_N_per_m = 600.0;
    session.set_coupling(stiffer);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const TickRecord after = session.latest_tick();
    std::this_thread::sleep_for(std::chrono::milliseconds(400));
    session.stop();
    EXPECT_GT(after.force_N.y(), 1.5 * held.force_N.y()) << "the doubled spring is felt";
    // about 1.15 s at 1 kHz and 100 Hz: loose bounds, the machine is shared
    EXPECT_GT(session.haptic_ticks(), 500);
    EXPECT_LT(session.haptic_ticks(), 1300);
    EXPECT_GT(session.physics_steps(), 50);
    EXPECT_LT(session.physics_steps(), 130);
    EXPECT_TRUE(held.contact);
    EXPECT_GT(held.force_N.y(), 0.1);   // pushing up on the user
    EXPECT_LT(held.force_N.norm(), 20.0);
    EXPECT_TRUE(all_finite(world.objects[0].state));
    EXPECT_GT(max_displacement(world.objects[0].model, world.objects[0].state), 0.0);
    const TimingStats hs = session.haptic_stats();
    EXPECT_LE(hs.period_p50_s, hs.period_p99_s);
    EXPECT_NEAR(hs.period_p50_s, 1e-3, 3e-4);
    // the recorder kept the first 200 ticks, in order, at the haptic period
    const std::vector<TickRecord> kept = session.recorded_ticks();
    ASSERT_EQ(kept.size(), 200u);
    for (std::size_t i = 1; i < kept.size(); ++i) EXPECT_GT(kept[i].time_s, kept[i - 1].time_s);
    EXPECT_NEAR(kept.back().time_s - kept.front().time_s, 199e-3, 50e-3);
}

}  // namespace
}  // namespace oph::haptics
