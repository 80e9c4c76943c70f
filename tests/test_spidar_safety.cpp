// The device layer's safety (force_safety.hpp) and the physics watchdog (watchdog.hpp), alone
// and wired into the haptic side of a session.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/world.hpp"
#include "haptics/devices/force_safety.hpp"
#include "haptics/session/session.hpp"
#include "haptics/devices/spidar/spidar_device.hpp"
#include "haptics/devices/spidar/spidar_sim.hpp"
#include "haptics/devices/trajectory_device.hpp"
#include "haptics/session/watchdog.hpp"

namespace oph::haptics {
namespace {

constexpr double kTick = 1e-3;

// a filter with the soft start and rate limit out of the way unless a test wants them
SafetySettings open_settings() {
    SafetySettings s;
    s.max_force_N = 5.0;
    s.max_torque_Nm = 0.05;
    s.max_force_rate_N_per_s = 1e9;
    s.max_torque_rate_Nm_per_s = 1e9;
    s.soft_start_s = 0.0;
    return s;
}

struct Out {
    Vec3 f = Vec3::Zero(), tau = Vec3::Zero();
};

Out run(ForceSafety& s, double t, const Vec3& f, const Vec3& tau = Vec3::Zero(), double gain = 1.0) {
    Out o;
    s.filter(t, f, tau, gain, o.f, o.tau);
    return o;
}

TEST(SpidarSafety, ClampScalesDownKeepingDirectionAndNeverZeroes) {
    ForceSafety s(open_settings());
    s.enable(0.0);
    const Out a = run(s, 0.0, Vec3(30.0, -40.0, 0.0), Vec3(0.0, 0.3, -0.4));
    EXPECT_NEAR(a.f.norm(), 5.0, 1e-12);
    EXPECT_NEAR(a.f.normalized().dot(Vec3(0.6, -0.8, 0.0)), 1.0, 1e-12);
    EXPECT_NEAR(a.tau.norm(), 0.05, 1e-12);
    EXPECT_NEAR(a.tau.normalized().dot(Vec3(0.0, 0.6, -0.8)), 1.0, 1e-12);
    EXPECT_EQ(s.status().clamped, 1u);
    const Out b = run(s, kTick, Vec3(1.0, 2.0, 2.0));  // below the clamp: untouched
    EXPECT_NEAR((b.f - Vec3(1.0, 2.0, 2.0)).norm(), 0.0, 1e-12);
    EXPECT_EQ(s.status().clamped, 1u);
}

TEST(SpidarSafety, RateLimitBoundsTheChangePerTick) {
    SafetySettings cfg = open_settings();
    cfg.max_force_rate_N_per_s = 1000.0;  // 1 N per 1 ms tick
    ForceSafety s(cfg);
    s.enable(0.0);
    run(s, 0.0, Vec3::Zero());
    Vec3 last = Vec3::Zero();
    for (int k = 1; k <= 3; ++k) {
        const Out o = run(s, k * kTick, Vec3(0.0, 0.0, 4.0));
        EXPECT_NEAR((o.f - last).norm(), 1.0, 1e-9) << k;
        last = o.f;
    }
    EXPECT_NEAR(last.z(), 3.0, 1e-9);
    EXPECT_NEAR(run(s, 4 * kTick, Vec3(0.0, 0.0, 4.0)).f.z(), 4.0, 1e-9);  // reached
    EXPECT_NEAR(run(s, 5 * kTick, Vec3(0.0, 0.0, 4.0)).f.z(), 4.0, 1e-9);  // and held
    EXPECT_EQ(s.status().rate_limited, 3u);
    // a step down is limited too
    EXPECT_NEAR(run(s, 6 * kTick, Vec3::Zero()).f.z(), 3.0, 1e-9);
}

TEST(SpidarSafety, SoftStartRampsLinearlyFromEnable) {
    SafetySettings cfg = open_settings();
    cfg.soft_start_s = 0.5;
    ForceSafety s(cfg);
    const Vec3 f(0.0, 2.0, 0.0);
    EXPECT_EQ(run(s, 0.0, f).f, Vec3::Zero()) << "not enabled: nothing";
    s.enable(1.0);
    EXPECT_NEAR(run(s, 1.0, f).f.y(), 0.0, 1e-12);
    EXPECT_NEAR(run(s, 1.125, f).f.y(), 0.5, 1e-12);
    EXPECT_NEAR(run(s, 1.25, f).f.y(), 1.0, 1e-12);
    EXPECT_NEAR(run(s, 1.5, f).f.y(), 2.0, 1e-12);
    EXPECT_NEAR(run(s, 3.0, f).f.y(), 2.0, 1e-12);
    s.disable();
    EXPECT_EQ(run(s, 3.001, f).f, Vec3::Zero());
    s.enable(4.0);
    EXPECT_NEAR(run(s, 4.25, f).f.y(), 1.0, 1e-12) << "a new enable ramps again";
}

TEST(SpidarSafety, NanGuardHoldsTheLastSafeOutputAndReports) {
    ForceSafety s(open_settings());
    s.enable(0.0);
    run(s, 0.0, Vec3(1.0, 2.0, 3.0), Vec3(0.01, 0.0, 0.0));
    const Out held = run(s, kTick, Vec3(std::nan(""), 0.0, 0.0), Vec3::Zero());
    EXPECT_EQ(held.f, Vec3(1.0, 2.0, 3.0));
    EXPECT_EQ(held.tau, Vec3(0.01, 0.0, 0.0));
    EXPECT_TRUE(s.status().holding);
    const Out held2 = run(s, 2 * kTick, Vec3::Zero(), Vec3(INFINITY, 0.0, 0.0));
    EXPECT_EQ(held2.f, Vec3(1.0, 2.0, 3.0));
    EXPECT_EQ(s.status().non_finite, 2u);
    const Out back = run(s, 3 * kTick, Vec3(0.5, 0.0, 0.0));
    EXPECT_EQ(back.f, Vec3(0.5, 0.0, 0.0));
    EXPECT_FALSE(s.status().holding);
    // a bad external gain counts as zero, never as a NaN
    EXPECT_EQ(run(s, 4 * kTick, Vec3(0.5, 0.0, 0.0), Vec3::Zero(), std::nan("")).f, Vec3::Zero());
}

TEST(SpidarSafety, SettingsAreValidated) {
    SafetySettings s;
    s.max_force_N = 0.0;
    EXPECT_NE(validate(s).find("max_force_N = 0"), std::string::npos);
    EXPECT_THROW(ForceSafety{s}, std::invalid_argument);
    WatchdogSettings w;
    w.ramp_down_s = -1.0;
    EXPECT_NE(validate(w).find("ramp_down_s = -1"), std::string::npos);
}

// The rate limit's lag behind a request that drops to zero, max_force_N / rate, is part of
// the watchdog's 50 ms budget: at most 5 ms.
TEST(SpidarSafety, ARateLimitTooSlowForTheWatchdogIsRefused) {
    SafetySettings s;
    s.max_force_N = 6.0;
    s.max_force_rate_N_per_s = 1200.0;  // 6 N / 1200 N/s = 5 ms: the limit, accepted
    EXPECT_EQ(validate(s), "");
    s.max_force_rate_N_per_s = 1000.0;  // 6 ms
    EXPECT_NE(validate(s).find("max_force_rate_N_per_s = 1000: expected >= max_force_N / 0.005 s = 1200 N/s"),
              std::string::npos)
        << validate(s);
    s.max_force_rate_N_per_s = 2000.0;
    s.max_torque_rate_Nm_per_s = 10.0;  // 0.1 N m / 10 = 10 ms
    EXPECT_NE(validate(s).find("max_torque_rate_Nm_per_s = 10"), std::string::npos) << validate(s);
}

// A physics step longer than 20 ms would let the timeout alone (1.5 dt) eat the 50 ms.
TEST(SpidarWatchdog, HapticSessionsNeedPhysicsAtLeast50Hz) {
    Scene scene = find_scene("paper-box");
    SessionSettings ss;
    scene.objects.at(0).solver.dt_s = 0.025;
    World slow = make_world(scene, true);
    EXPECT_NE(session_problem(ss, slow).find("object 0 dt_s = 0.025: a haptic session needs dt_s <= 0.02 s"),
              std::string::npos)
        << session_problem(ss, slow);
    scene.objects.at(0).solver.dt_s = 0.02;
    World ok = make_world(scene, true);
    EXPECT_EQ(session_problem(ss, ok), "");
}

// The whole pipeline, watchdog -> device safety (rate limit) -> tensions, at the slowest
// physics a session allows (dt 20 ms, so a 30 ms timeout): once the physics stops publishing,
// the SPIDAR's requested force is exactly zero and the strings realise a zero force within
// 50 ms of the last publish; it comes back when the physics resumes.
TEST(SpidarWatchdog, SpidarForceFallsToZeroWithin50msAtTheSlowestPhysics) {
    Scene scene = find_scene("paper-box");
    scene.objects.at(0).solver.dt_s = 0.02;
    World world = make_world(scene, true);
    const Vec3 top = top_of(world.objects.at(0).model);
    const SpidarFrame frame = find_spidar_frame("X5");
    SpidarDeviceSettings ds;
    ds.centre_m = top - Vec3(0.0, 0.003, 0.0);  // the grip held 3 mm into the box
    ds.safety.soft_start_s = 0.0;
    SpidarSimParams sp;
    sp.hand.stiffness_N_per_m = 3000.0;
    SpidarDevice device(frame, std::make_unique<SimulatedSpidarHardware>(frame, sp, [](double) { return Vec3::Zero(); }),
                        ds);
    SessionSettings ss;
    ss.coupling.kind = CouplingDesc::Kind::HapticConstraint;
    ASSERT_EQ(session_problem(ss, world), "");
    PhysicsSide physics(world, ss);
    SurfaceSnapshot surf = physics.make_snapshot();
    HapticSide haptic(world.objects.at(0).model, device, ss, surf);
    ContactMessage msg;
    double t = kTick;
    for (int k = 0; k < 400; ++k, t += kTick) {  // physics steps every 20 ticks
        if (k % 20 == 0) physics.step(msg, surf);
        haptic.tick(t, surf, msg);
    }
    const double pressed = device.diagnostics().requested_force_N.norm();
    ASSERT_GT(pressed, 0.1) << "the device must press";
    const double stop = t - 20 * kTick;  // the last publish
    double zero_at = -1.0;
    for (int k = 0; k < 100; ++k, t += kTick) {
        haptic.tick(t, surf, msg);
        const SpidarDiagnostics& d = device.diagnostics();
        if (t - stop < 0.030 - 1e-9) {
            EXPECT_GT(d.requested_force_N.norm(), 0.5 * pressed) << "still within the 30 ms timeout at " << t - stop;
        }
        if (d.requested_force_N.norm() == 0.0 && zero_at < 0.0) zero_at = t;
        if (zero_at > 0.0) {
            EXPECT_EQ(d.requested_force_N.norm(), 0.0) << t;
            EXPECT_LT(d.tension.force_error_N, 1e-6) << "|D t| with the request 0, at " << t;
        }
    }
    ASSERT_GT(zero_at, 0.0) << "the force must reach zero";
    EXPECT_LE(zero_at - stop, 0.050 + 1e-9);
    for (int k = 0; k < 400; ++k, t += kTick) {
        if (k % 20 == 0) physics.step(msg, surf);
        haptic.tick(t, surf, msg);
    }
    EXPECT_FALSE(haptic.watchdog().tripped());
    EXPECT_GT(device.diagnostics().requested_force_N.norm(), 0.5 * pressed);
}

TEST(SpidarWatchdog, RampsToZeroWithin50msOfTheLastPublishAndRecovers) {
    Watchdog w({}, 0.0);
    double t = 0.0;
    for (int k = 0; k < 100; ++k, t += kTick) {  // publishing every 10 ms
        if (k % 10 == 0) w.feed(t);
        EXPECT_DOUBLE_EQ(w.update(t), 1.0) << k;
    }
    const double last = 0.09;  // the last publish
    double zero_at = -1.0;
    for (; t < 0.3; t += kTick) {
        const double g = w.update(t);
        if (t - last < 0.020 - 1e-9) {
            EXPECT_DOUBLE_EQ(g, 1.0) << "still within the timeout at " << t;
        }
        if (g == 0.0 && zero_at < 0.0) zero_at = t;
    }
    ASSERT_GT(zero_at, 0.0);
    EXPECT_LE(zero_at - last, 0.050);
    EXPECT_GE(zero_at - last, 0.034);  // 20 ms timeout + 15 ms ramp
    EXPECT_TRUE(w.tripped());
    EXPECT_EQ(w.trips(), 1u);
    // resumes, publishing every 10 ms again: ramps back to 1 over 100 ms, counted from the
    // last update (one tick before the first new publish)
    const double resume = t - kTick;
    for (int k = 0; k <= 120; ++k, t += kTick) {
        if (k % 10 == 0) w.feed(t);
        const double g = w.update(t);
        EXPECT_FALSE(w.tripped());
        EXPECT_NEAR(g, std::min(1.0, (t - resume) / 0.1), 1e-9) << k;
    }
}

TEST(SpidarWatchdog, ALateTickStillEndsTheRampOnTime) {
    Watchdog w({}, 0.0);
    EXPECT_DOUBLE_EQ(w.update(0.019), 1.0);
    // one tick 26 ms later (a stalled loop): 25 ms of ramp have passed since the timeout
    EXPECT_DOUBLE_EQ(w.update(0.045), 0.0);
}

// The wiring: a haptic side whose physics stops publishing (the snapshot's step is frozen).
TEST(SpidarWatchdog, HapticSideForceFadesWhenPhysicsStopsAndReturnsWhenItResumes) {
    World world = make_world(find_scene("paper-box"), true);
    const Vec3 top = top_of(world.objects.at(0).model);
    DeviceCapabilities caps;
    Trajectory still;
    still.time_s = {0.0, 10.0};
    still.position_m = {top - Vec3(0.0, 0.003, 0.0), top - Vec3(0.0, 0.003, 0.0)};  // 3 mm into the box
    TrajectoryDevice device(still, caps);
    SessionSettings ss;
    ss.coupling.kind = CouplingDesc::Kind::HapticConstraint;
    PhysicsSide physics(world, ss);
    SurfaceSnapshot surf = physics.make_snapshot();
    HapticSide haptic(world.objects.at(0).model, device, ss, surf);
    ContactMessage msg;
    double t = 0.0;
    // physics running: steps every 10 ticks
    for (int k = 0; k < 200; ++k, t += kTick) {
        if (k % 10 == 0) physics.step(msg, surf);
        haptic.tick(t, surf, msg);
    }
    const double pressed = haptic.force_N().norm();
    ASSERT_GT(pressed, 0.1) << "the device must press";
    const double stop = t - 10 * kTick;  // the last publish
    double zero_at = -1.0;
    for (int k = 0; k < 100; ++k, t += kTick) {
        const TickRecord r = haptic.tick(t, surf, msg);
        if (r.force_N.norm() == 0.0 && zero_at < 0.0) zero_at = t;
        if (t - stop < 0.019) {
            EXPECT_GT(r.force_N.norm(), 0.5 * pressed) << t;
        }
        EXPECT_NEAR(r.force_gain, haptic.watchdog().gain(), 1e-15);
    }
    ASSERT_GT(zero_at, 0.0) << "the force must reach zero";
    EXPECT_LE(zero_at - stop, 0.050);
    EXPECT_TRUE(haptic.watchdog().tripped());
    // physics resumes: the force comes back
    for (int k = 0; k < 200; ++k, t += kTick) {
        if (k % 10 == 0) physics.step(msg, surf);
        haptic.tick(t, surf, msg);
    }
    EXPECT_FALSE(haptic.watchdog().tripped());
    EXPECT_NEAR(haptic.force_N().norm(), pressed, 0.2 * pressed);
}

// A sleeping object is not stepped, but the physics side still publishes: no trip.
TEST(SpidarWatchdog, ASleepingObjectDoesNotTripIt) {
    Scene scene = find_scene("paper-box");
    scene.sleep.enabled = true;
    scene.sleep.time_s = 0.2;
    World world = make_world(scene, true);
    const Vec3 top = top_of(world.objects.at(0).model);
    Trajectory path;  // 1 cm above the box for 1.5 s, then 2 mm into it
    path.time_s = {0.0, 1.5, 2.0, 3.0};
    path.position_m = {top + Vec3(0, 0.01, 0), top + Vec3(0, 0.01, 0), top - Vec3(0, 0.002, 0), top - Vec3(0, 0.002, 0)};
    DeviceCapabilities caps;
    TrajectoryDevice device(path, caps);
    SessionSettings ss;
    ss.coupling.kind = CouplingDesc::Kind::HapticConstraint;
    HapticSession session(world, device, ss);
    std::vector<TickRecord> ticks;
    std::vector<PhysicsStepReport> steps;
    session.run_lockstep(3.0, &ticks, &steps);
    long asleep = 0;
    for (const PhysicsStepReport& r : steps) asleep += r.world.asleep;
    EXPECT_GT(asleep, 50) << "the box must have slept";
    for (const TickRecord& r : ticks) ASSERT_EQ(r.force_gain, 1.0) << "at t = " << r.time_s;
    EXPECT_GT(ticks.back().force_N.norm(), 0.05) << "and it pressed at the end";
}

}  // namespace
}  // namespace oph::haptics
