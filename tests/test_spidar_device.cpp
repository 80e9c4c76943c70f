// The SPIDAR-G6 device end to end: simulated hardware (motors, encoders, strings, grip), the
// device (counts -> pose -> tensions -> volts), the factory, the scene keys, the closed loop on
// paper-box and the CLI.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "engine/scenes.hpp"
#include "haptics/scene/haptic_scene.hpp"
#include "engine/world.hpp"
#include "haptics/devices/registry/device_registry.hpp"
#include "haptics/session/metrics.hpp"
#include "haptics/session/session.hpp"
#include "haptics/devices/spidar/spidar_device.hpp"
#include "haptics/devices/spidar/spidar_sim.hpp"
#include "haptics/devices/trajectory_device.hpp"
#include "tests/support/cli_runner.hpp"

namespace oph::haptics {
namespace {

namespace fs = std::filesystem;

SpidarSimParams still_hand() {
    SpidarSimParams p;
    p.hand.stiffness_N_per_m = 300.0;
    return p;
}

// ---- simulated hardware ---------------------------------------------------------------------

// After a 1 s stall one exchange integrates only the last kMaxCatchUpPeriods periods (the
// hand target is sampled twice per sub-step), not 10,000 sub-steps, and still arrives at the
// exchange's time; the skip is counted.
TEST(SpidarSim, AStalledLoopIsCaughtUpInABoundedNumberOfSubsteps) {
    const SpidarFrame f = find_spidar_frame("X5");
    const SpidarSimParams p = still_hand();
    long samples = 0;
    SimulatedSpidarHardware hw(f, p, [&samples](double) {
        ++samples;
        return Vec3::Zero();
    });
    std::array<double, 8> volts{};
    SpidarCounts counts{};
    hw.exchange(volts, counts);
    samples = 0;
    hw.set_exchange_time(hw.state().time_s + 1.0);
    const double due = hw.state().time_s + 1.0;
    hw.exchange(volts, counts);
    EXPECT_LE(samples, 2L * kMaxCatchUpPeriods * p.substeps + 2);
    EXPECT_NEAR(hw.state().time_s, due, 1e-9);
    EXPECT_EQ(hw.stats().gaps_skipped, 1u);
    // an ordinary period is integrated whole, and not counted as a skip
    samples = 0;
    hw.exchange(volts, counts);
    EXPECT_EQ(samples, 2L * p.substeps);
    EXPECT_EQ(hw.stats().gaps_skipped, 1u);
}

TEST(SpidarSim, MotorsHonourTheFrameVoltsPerNewtonAndStringsCannotPush) {
    const SpidarFrame f = find_spidar_frame("X5");
    SimulatedSpidarHardware hw(f, still_hand(), [](double) { return Vec3::Zero(); });
    std::array<double, 8> volts{};
    SpidarCounts counts{};
    for (int i = 0; i < 8; ++i) volts[static_cast<std::size_t>(i)] = 1.5 * f.motors[static_cast<std::size_t>(i)].volts_per_newton;
    hw.exchange(volts, counts);
    for (double t : hw.tensions_N()) EXPECT_NEAR(t, 1.5, 1e-12);
    EXPECT_EQ(hw.slack_events(), 0u);
    // the X5R's odd motors need negative volts: a positive one asks the string to push
    volts[1] = 0.2;
    volts[2] = -0.2;
    hw.exchange(volts, counts);
    EXPECT_EQ(hw.tensions_N()[1], 0.0);
    EXPECT_EQ(hw.tensions_N()[2], 0.0);
    EXPECT_EQ(hw.slack_events(), 2u);
    EXPECT_EQ(hw.stats().exchanges, 2u);
}

TEST(SpidarSim, EncodersCountQuantisedWithTheX5rSigns) {
    const SpidarFrame f = find_spidar_frame("X5");
    const SpidarSimParams p;
    SimulatedSpidarHardware hw(f, p, [](double) { return Vec3::Zero(); });
    EXPECT_EQ(hw.counts_at(SpidarPose{}), p.start_counts);
    // grip 1 mm towards +x: the strings to the -x motors (0, 1, 4, 5) pay out
    SpidarPose moved;
    moved.position_m = Vec3(0.001, 0.0, 0.0);
    const SpidarCounts c = hw.counts_at(moved);
    const SpidarLengths l0 = string_lengths(f, SpidarPose{}), l1 = string_lengths(f, moved);
    for (int i = 0; i < 8; ++i) {
        const std::size_t k = static_cast<std::size_t>(i);
        const double counts_moved = static_cast<double>(c[k] - p.start_counts[k]);
        // quantised: within half a count of the exact length change
        EXPECT_NEAR(counts_moved * f.motors[k].metres_per_count, l1[k] - l0[k], 0.5 * 2.25e-5 + 1e-15) << i;
        const bool pays_out = l1[k] > l0[k];
        if (i == 0 || i == 1 || i == 4 || i == 5) {
            EXPECT_TRUE(pays_out) << i;
        }
        // paying out lowers the count on even motors and raises it on odd ones
        if (std::abs(counts_moved) > 0) {
            EXPECT_EQ(counts_moved > 0, pays_out == (i % 2 == 1)) << i;
        }
    }
}

TEST(SpidarSim, StringForcesMoveTheHeldGripAsHookeSays) {
    // equal tensions at the centre give a zero wrench only by symmetry; instead command the
    // tensions of a 1 N +x force and watch the hand (300 N/m) yield 1/300 m
    const SpidarFrame f = find_spidar_frame("X5");
    auto io = std::make_unique<SimulatedSpidarHardware>(f, still_hand(), [](double) { return Vec3::Zero(); });
    SimulatedSpidarHardware* hw = io.get();
    SpidarDevice dev(f, std::move(io));
    for (int k = 0; k <= 3000; ++k) {
        const double t = 1e-3 * k;
        dev.read(t);
        dev.set_force(Vec3(1.0, 0.0, 0.0));
    }
    EXPECT_NEAR(hw->state().pose.position_m.x(), 1.0 / 300.0, 2e-5);
    EXPECT_NEAR(hw->state().pose.position_m.y(), 0.0, 2e-5);
    EXPECT_NEAR(hw->state().pose.position_m.z(), 0.0, 2e-5);
    EXPECT_LT(hw->state().pose.orientation.angularDistance(Quat::Identity()), 1e-3);
    EXPECT_NEAR(dev.pose().position_m.x(), 1.0 / 300.0, 3e-5) << "the device sees it too";
    // the realised wrench at the sim's tensions is the command
    const Mat3 r = hw->state().pose.orientation.toRotationMatrix();
    Vec3 fsum = Vec3::Zero();
    for (int i = 0; i < 8; ++i) {
        const SpidarMotor& m = f.motors[static_cast<std::size_t>(i)];
        const Vec3 d = m.position_m - hw->snapshot().pose.position_m - r * m.grip_point_m;
        fsum += hw->tensions_N()[static_cast<std::size_t>(i)] * d.normalized();
    }
    EXPECT_NEAR((fsum - Vec3(1.0, 0.0, 0.0)).norm(), 0.0, 0.01);
    EXPECT_EQ(hw->slack_events(), 0u);
    // X5R: tension needs positive volts on even motors, negative on odd
    for (int i = 0; i < 8; ++i) EXPECT_EQ(dev.diagnostics().volts[static_cast<std::size_t>(i)] > 0.0, i % 2 == 0) << i;
}

// ---- the device ---------------------------------------------------------------------------------

TEST(SpidarDeviceTest, SolvedPoseFollowsTheSimulatedGripWithinTheResolution) {
    const SpidarFrame f = find_spidar_frame("X5");
    const Vec3 centre(0.1, 0.2, -0.3);
    auto circle = [](double t) { return Vec3(0.02 * std::sin(3.0 * t), 0.015 * std::sin(2.0 * t), 0.01 * (1.0 - std::cos(t))); };
    auto io = std::make_unique<SimulatedSpidarHardware>(f, SpidarSimParams{}, circle);
    SpidarDeviceSettings ds;
    ds.centre_m = centre;
    SpidarDevice dev(f, std::move(io), ds);
    double worst = 0.0;
    for (int k = 0; k <= 3000; ++k) {
        const double t = 1e-3 * k;
        const DeviceSample s = dev.read(t);
        ASSERT_TRUE(s.valid);
        dev.set_force(Vec3::Zero());
        worst = std::max(worst, (s.position_m - centre - dev.simulated()->snapshot().pose.position_m).norm());
    }
    const SpidarDiagnostics& d = dev.diagnostics();
    EXPECT_TRUE(d.has_truth);
    EXPECT_NEAR(d.max_pose_error_m, worst, 1e-15);
    EXPECT_LT(d.max_pose_error_m, 1e-4);
    EXPECT_LT(d.max_pose_error_rad, 0.2 * M_PI / 180.0);
    EXPECT_EQ(d.pose_not_converged, 0u);
    EXPECT_EQ(d.infeasible, 0u);
    EXPECT_LT(d.max_force_error_N, 1e-6);
    EXPECT_EQ(d.ticks, 3001u);
    EXPECT_EQ(dev.latest_diagnostics().ticks, 3001u) << "published for an observer thread";
    EXPECT_EQ(dev.latest_diagnostics().max_pose_error_m, d.max_pose_error_m);
    EXPECT_EQ(dev.tick_times().count(), 3001u);
    EXPECT_GT(dev.tick_times().quantile(0.99), 0.0);
    // the grip really moved: 2 cm amplitude
    EXPECT_GT(dev.simulated()->state().pose.position_m.norm(), 0.005);
    EXPECT_TRUE(dev.capabilities().has_orientation);
}

TEST(SpidarDeviceTest, CapabilitiesComeFromTheFrame) {
    const SpidarFrame f = find_spidar_frame("X5");
    const double cap = SpidarDevice::centre_force_capacity_N(f, TensionSettings{});
    EXPECT_GT(cap, 3.0);
    EXPECT_LT(cap, 8 * 6.0);
    // the capacity is feasible and a little more is not, along the weakest axis
    StructureMatrix w;
    structure_matrix(f, SpidarPose{}, w);
    bool all = true, some_fails = false;
    for (int axis = 0; axis < 6; ++axis) {
        Vec3 dir = Vec3::Zero();
        dir[axis / 2] = axis % 2 ? -1.0 : 1.0;
        auto ok = [&](double m) {
            return solve_tensions(w, m * dir, Vec3::Zero(), 0.3, 6.0, Tensions::Constant(0.3), {}, 0.015).feasible;
        };
        all = all && ok(cap);
        some_fails = some_fails || !ok(1.01 * cap);
    }
    EXPECT_TRUE(all);
    EXPECT_TRUE(some_fails);
    SpidarDevice dev(f, std::make_unique<SimulatedSpidarHardware>(f, SpidarSimParams{}, [](double) { return Vec3::Zero(); }));
    EXPECT_NEAR(dev.capabilities().max_force_N, std::min(cap, SafetySettings{}.max_force_N), 1e-12);
    EXPECT_EQ(dev.capabilities().name, "simulated SPIDAR-G6 X5 (no hardware)");
}

// hardware that loses replies and then answers garbage
class FlakyIo final : public SpidarIo {
public:
    explicit FlakyIo(SpidarCounts c) : counts_(c) {}
    int motor_count() const override { return motors; }
    bool exchange(std::span<const double>, std::span<std::int32_t> counts) override {
        ++stats_.exchanges;
        const bool ok = stats_.exchanges == 1 || stats_.exchanges % 2 == 0;
        if (!ok) ++stats_.dropped_replies;
        for (std::size_t i = 0; i < counts_.size(); ++i) counts[i] = counts_[i];
        return ok;
    }
    const SpidarIoStats& stats() const override { return stats_; }
    std::string describe() const override { return "flaky test board"; }
    int motors = 8;
    SpidarCounts counts_;
    SpidarIoStats stats_;
};

TEST(SpidarDeviceTest, LostRepliesAreCountedAndMarkedInvalid) {
    const SpidarFrame f = find_spidar_frame("X5");
    SpidarDevice dev(f, std::make_unique<FlakyIo>(SpidarCounts{}));
    EXPECT_TRUE(dev.read(0.001).valid);   // exchange 2
    EXPECT_FALSE(dev.read(0.002).valid);  // exchange 3: lost
    EXPECT_EQ(dev.diagnostics().dropped_reads, 1u);
    EXPECT_TRUE(dev.read(0.003).position_m.allFinite());
    dev.set_force(Vec3::Zero());
    // the hardware's own count reaches the diagnostics (and so the CLI and the app)
    EXPECT_EQ(dev.diagnostics().dropped_replies, dev.io().stats().dropped_replies);
    EXPECT_EQ(dev.diagnostics().dropped_replies, 1u);
    EXPECT_TRUE(any_safety_event(dev.diagnostics()));
    auto wrong = std::make_unique<FlakyIo>(SpidarCounts{});
    wrong->motors = 4;
    try {
        SpidarDevice bad(f, std::move(wrong));
        ADD_FAILURE() << "a 4-motor board is not a SPIDAR-G6";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("'flaky test board' drives 4 motors"), std::string::npos) << e.what();
    }
}

// a board that takes 2 ms to answer (a slow USB adapter)
class SlowIo final : public SpidarIo {
public:
    int motor_count() const override { return kSpidarMotors; }
    bool exchange(std::span<const double>, std::span<std::int32_t> counts) override {
        ++stats_.exchanges;
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
        for (std::int32_t& c : counts) c = 0;
        return true;
    }
    const SpidarIoStats& stats() const override { return stats_; }
    std::string describe() const override { return "slow test board"; }
    SpidarIoStats stats_;
};

// The tick time is pose + tensions (the 20 us target); the exchange is timed on its own.
TEST(SpidarDeviceTest, TickTimesExcludeTheHardwareExchange) {
    const SpidarFrame f = find_spidar_frame("X5");
    SpidarDevice dev(f, std::make_unique<SlowIo>());
    for (int k = 1; k <= 21; ++k) {
        dev.read(1e-3 * k);
        dev.set_force(Vec3(0.5, 0.0, 0.0));
    }
    EXPECT_EQ(dev.tick_times().count(), 21u);
    EXPECT_EQ(dev.exchange_times().count(), 21u);
    EXPECT_GE(dev.diagnostics().exchange_us, 2000.0);
    EXPECT_GT(dev.exchange_times().quantile(0.5), 1000.0) << "2 ms exchanges (beyond the 1 ms histogram)";
    EXPECT_LT(dev.tick_times().quantile(0.5), 1000.0) << "pose + tensions alone";
    EXPECT_LT(dev.diagnostics().tick_compute_us, 2000.0);
}

TEST(SpidarDeviceTest, VoltsCarryTheFrameSignsAndAreClamped) {
    SpidarFrame f = find_spidar_frame("X5");
    SpidarDevice dev(f, std::make_unique<SimulatedSpidarHardware>(f, SpidarSimParams{}, [](double) { return Vec3::Zero(); }));
    std::array<double, 8> v{};
    Tensions t;
    t << 0.3, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 100.0;
    dev.volts_of(t, v);
    for (int i = 0; i < 7; ++i) EXPECT_NEAR(v[static_cast<std::size_t>(i)], t[i] * (i % 2 ? -0.091 : 0.091), 1e-12) << i;
    EXPECT_NEAR(v[7], -0.546, 1e-12) << "100 N is clamped to the 6 N string limit's volts";
    // a tighter volt limit wins over t_max |V/N|
    f.volt_limit_V = 0.2;
    SpidarDevice tight(f, std::make_unique<SimulatedSpidarHardware>(f, SpidarSimParams{}, [](double) { return Vec3::Zero(); }));
    tight.volts_of(t, v);
    EXPECT_NEAR(v[0], 0.0273, 1e-12);
    EXPECT_NEAR(v[3], -0.2, 1e-12);
    EXPECT_NEAR(v[6], 0.2, 1e-12);
    // and a bad frame is refused, naming the field
    f.motors[4].metres_per_count = 0.0;
    try {
        SpidarDevice bad(f, std::make_unique<FlakyIo>(SpidarCounts{}));
        ADD_FAILURE() << "a zero metres_per_count must be refused";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("motor[4].metres_per_count = 0"), std::string::npos) << e.what();
    }
}

TEST(SpidarDeviceTest, NonFiniteForceHoldsTheLastSafeOutput) {
    const SpidarFrame f = find_spidar_frame("X5");
    SpidarDeviceSettings ds;
    ds.safety.soft_start_s = 0.0;
    SpidarDevice dev(f, std::make_unique<SimulatedSpidarHardware>(f, SpidarSimParams{}, [](double) { return Vec3::Zero(); }), ds);
    dev.read(0.0);
    dev.set_force(Vec3(0.0, 1.0, 0.0));
    const auto volts = dev.diagnostics().volts;
    dev.read(0.001);
    dev.set_force(Vec3(std::nan(""), 0.0, 0.0));
    EXPECT_EQ(dev.safety_status().non_finite, 1u);
    EXPECT_EQ(dev.diagnostics().nan_guard_events, 1u);  // reported, not only held
    EXPECT_TRUE(any_safety_event(dev.diagnostics()));
    EXPECT_NEAR((dev.diagnostics().requested_force_N - Vec3(0.0, 1.0, 0.0)).norm(), 0.0, 1e-12);
    for (int i = 0; i < 8; ++i) {
        EXPECT_TRUE(std::isfinite(dev.diagnostics().volts[static_cast<std::size_t>(i)]));
        EXPECT_NEAR(dev.diagnostics().volts[static_cast<std::size_t>(i)], volts[static_cast<std::size_t>(i)], 0.01);
    }
    // and a force beyond the device is clamped, not zeroed (after the rate limit's 2 N/ms)
    for (int k = 2; k < 12; ++k) {
        dev.read(1e-3 * k);
        dev.set_force(Vec3(0.0, 0.0, -100.0));
    }
    EXPECT_NEAR(dev.diagnostics().requested_force_N.z(), -dev.capabilities().max_force_N, 1e-9);
    EXPECT_TRUE(dev.diagnostics().tension.feasible);
    EXPECT_EQ(dev.diagnostics().force_clamped_ticks, 10u);
    EXPECT_GT(dev.diagnostics().rate_limited_ticks, 0u);
}

// ---- the factory ------------------------------------------------------------------------------

std::string factory_error(const DeviceRequest& q) {
    try {
        make_device(q);
    } catch (const DeviceError& e) {
        return e.what();
    }
    return "";
}

TEST(SpidarFactory, BuildsEachKindAndNamesBadRequests) {
    DeviceRequest q;
    q.trajectory = make_press_trajectory(Vec3(0.0, 0.02, 0.0));
    for (const char* kind : {"trajectory", "hand", "spidar-sim"}) {
        q.kind = kind;
        const auto d = make_device(q);
        ASSERT_TRUE(d) << kind;
        EXPECT_NEAR((d->read(0.0).position_m - Vec3(0.0, 0.03, 0.0)).norm(), 0.0, 1e-4) << kind;
    }
    q.kind = "spidar-sim";
    q.frame = "X9";
    std::string e = factory_error(q);
    EXPECT_NE(e.find("frame = 'X9'"), std::string::npos) << e;
    EXPECT_NE(e.find("X3 X4 X5"), std::string::npos) << e;
    q.kind = "spidar";
    q.frame = "X5";
    q.port = "/dev/ttyUSB7-absent";
    e = factory_error(q);
    EXPECT_NE(e.find("/dev/ttyUSB7-absent"), std::string::npos) << e;  // a port that is not there is named
    q.kind = "joystick";
    e = factory_error(q);
    EXPECT_NE(e.find("kind = 'joystick'"), std::string::npos) << e;
    EXPECT_NE(e.find("'spidar-sim'"), std::string::npos) << e;
    q.kind = "hand";
    q.trajectory = {};
    e = factory_error(q);
    EXPECT_NE(e.find("device 'hand': trajectory"), std::string::npos) << e;
    // the real SPIDAR with nothing to take its centre from: refused before any port is opened,
    // not calibrated at the scene origin
    q.kind = "spidar";
    e = factory_error(q);
    EXPECT_NE(e.find("device 'spidar': centre_at_start is set but there is neither a trajectory nor a target"),
              std::string::npos)
        << e;
    EXPECT_NE(e.find("frame_centre_m"), std::string::npos) << e;
    EXPECT_EQ(e.find("/dev/ttyUSB7-absent"), std::string::npos) << e;
}

TEST(SpidarFactory, ARequestFromASceneCarriesItsFrameAndPort) {
    DeviceDesc d;
    d.kind = "spidar-sim";
    d.frame = "X4";
    const DeviceRequest q = device_request(d, make_press_trajectory(Vec3::Zero()));
    EXPECT_EQ(q.kind, "spidar-sim");
    EXPECT_EQ(q.frame, "X4");
    EXPECT_EQ(dynamic_cast<SpidarDevice&>(*make_device(q)).frame().name, "X4");
    // a scene's kind is the device table's key: the request names the same row
    for (const std::string kind : {"spidar", "hand", "trajectory"}) {
        DeviceDesc k;
        k.kind = kind;
        EXPECT_EQ(device_request(k, Trajectory{}).kind, kind);
    }
    EXPECT_EQ(device_request(DeviceDesc{}, Trajectory{}).kind, "");  // "none"
}

TEST(SpidarFactory, SpidarSimFollowsALiveTarget) {
    DeviceRequest q;
    q.kind = "spidar-sim";
    q.frame = "X3";
    q.target = [](double t) { return Vec3(0.5 + 0.01 * t, 1.0, 0.0); };  // 1 cm/s along x
    auto d = make_device(q);
    DeviceSample s;
    double v_sum = 0.0;
    int v_n = 0;
    for (int k = 0; k <= 2000; ++k) {
        s = d->read(1e-3 * k);
        d->set_force(Vec3::Zero());
        if (k > 1000) {
            v_sum += s.velocity_mps.x();
            ++v_n;
        }
    }
    // over the last second the mean velocity is the target's 1 cm/s (quantisation averages out)
    EXPECT_NEAR(v_sum / v_n, 0.01, 0.002);
    EXPECT_NEAR(s.position_m.x(), 0.52, 2e-4);
    EXPECT_NEAR(s.position_m.y(), 1.0, 1e-4);
    EXPECT_NEAR(s.velocity_mps.x(), 0.01, 0.05) << "finite-difference velocity, quantised";
    EXPECT_EQ(dynamic_cast<SpidarDevice*>(d.get())->frame().name, "X3");
}

// ---- scene keys ----------------------------------------------------------------------------

std::string scene_error(const std::string& device_table) {
    const fs::path p = fs::temp_directory_path() / ("oph_spidar_scene_" + std::to_string(::getpid()) + ".toml");
    std::ofstream(p) << "[[object]]\nmesh = \"" << asset_dir() << "/meshes/box.obj\"\n[device]\n" << device_table;
    try {
        const HapticScene s = load_haptic_scene(p.string());
        fs::remove(p);
        std::string ok = "ok frame=" + s.device.frame + " port=" + s.device.port + " kind=" + s.device.kind;
        if (s.device.reply_timeout_us != 0) ok += " reply=" + std::to_string(s.device.reply_timeout_us);
        return ok;
    } catch (const SceneError& e) {
        fs::remove(p);
        return e.what();
    }
}

TEST(SpidarScene, DeviceFrameAndPortKeys) {
    EXPECT_EQ(scene_error("kind = \"spidar-sim\"\ntrajectory = \"press\"\n"), "ok frame=X5 port= kind=spidar-sim");
    EXPECT_EQ(scene_error("kind = \"spidar-sim\"\nframe = \"X3\"\n"), "ok frame=X3 port= kind=spidar-sim");
    EXPECT_EQ(scene_error("kind = \"spidar\"\nport = \"/dev/ttyACM0\"\nframe = \"X4\"\n"),
              "ok frame=X4 port=/dev/ttyACM0 kind=spidar");
    std::string e = scene_error("kind = \"spidar-sim\"\nframe = \"X55\"\n");
    EXPECT_NE(e.find("device.frame = 'X55'"), std::string::npos) << e;
    EXPECT_NE(e.find("did you mean 'X5'"), std::string::npos) << e;
    e = scene_error("kind = \"trajectory\"\ntrajectory = \"press\"\nframe = \"X3\"\n");
    EXPECT_NE(e.find("conflicts with device.kind = 'trajectory'"), std::string::npos) << e;
    e = scene_error("kind = \"spidar-sim\"\nport = \"/dev/ttyUSB0\"\n");
    EXPECT_NE(e.find("device.port"), std::string::npos) << e;
    // the real device's reply budget: in range, and only for the real device
    EXPECT_EQ(scene_error("kind = \"spidar\"\nport = \"/dev/ttyUSB0\"\nreply_timeout_us = 2500\n"),
              "ok frame=X5 port=/dev/ttyUSB0 kind=spidar reply=2500");
    e = scene_error("kind = \"spidar\"\nreply_timeout_us = 200000\n");
    EXPECT_NE(e.find("device.reply_timeout_us"), std::string::npos) << e;
    EXPECT_NE(e.find("[0, 100000]"), std::string::npos) << e;
    e = scene_error("kind = \"spidar-sim\"\nreply_timeout_us = 2500\n");
    EXPECT_NE(e.find("conflicts with device.kind = 'spidar-sim'"), std::string::npos) << e;
    e = scene_error("kind = \"spidar-sim\"\nframe = \"no/such.toml\"\n");
    EXPECT_NE(e.find("no such frame file"), std::string::npos) << e;
}

// ---- the closed loop --------------------------------------------------------------------------

TEST(SpidarClosedLoop, SimulatedSpidarAndHandPressingPaperBoxStayStable) {
    World world = make_world(find_scene("paper-box"), true);
    const Vec3 top = top_of(world.objects.at(0).model);
    PressTiming timing;
    DeviceRequest q;
    q.kind = "spidar-sim";
    q.trajectory = make_press_trajectory(top, 0.005, timing);
    auto device = make_device(q);
    const auto* spidar = dynamic_cast<const SpidarDevice*>(device.get());
    ASSERT_NE(spidar, nullptr);
    SessionSettings ss;
    ss.coupling.kind = CouplingDesc::Kind::HapticConstraint;
    HapticSession session(world, *device, ss);
    std::vector<TickRecord> ticks;
    const double hold_start = timing.approach_s + timing.press_s, hold_end = hold_start + timing.hold_s;
    session.run_lockstep(hold_end + timing.release_s + 0.2, &ticks);
    const RunMetrics m = measure_run(ticks, Vec3::UnitY(), ss.coupling.proxy_radius_m, hold_start, hold_end);
    // the paper experiment's figures for the haptic constraint (tests/test_paper_experiment.cpp)
    EXPECT_GT(m.max_force_N, 0.05) << "the hand must really press";
    EXPECT_LT(m.max_force_N, 6.0);
    EXPECT_LT(m.p2p_force_N, 0.05);
    EXPECT_LT(m.passivity_J, 1e-4);
    EXPECT_EQ(m.pop_through, 0);
    EXPECT_LT(m.max_penetration_m, 1e-4);
    for (const TickRecord& r : ticks) ASSERT_TRUE(r.force_N.allFinite());
    std::printf("spidar-sim closed loop on paper-box: max force %.3f N, p2p %.2e N, passivity %.2e J, "
                "penetration %.2e m, pop-through %d\n",
                m.max_force_N, m.p2p_force_N, m.passivity_J, m.max_penetration_m, m.pop_through);
    // the chain itself: pose against the simulated grip, wrench realised, nothing infeasible
    const SpidarDiagnostics& d = spidar->diagnostics();
    EXPECT_EQ(d.ticks, ticks.size() + 0u);
    EXPECT_LT(d.max_pose_error_m, 1e-4);
    EXPECT_LT(d.max_force_error_N, 1e-6);
    EXPECT_EQ(d.infeasible, 0u);
    EXPECT_EQ(d.pose_not_converged, 0u);
    // and the simulated grip ended back near its start after the release
    EXPECT_LT((ticks.back().device_m - q.trajectory.position_m.front()).norm(), 1e-3);
}

// ---- the command line -------------------------------------------------------------------------

std::string run_cli(const std::string& args, int& status) {
    test::CliResult r = test::run_cli(args);
    status = r.status;
    return r.out;
}

TEST(SpidarCli, SimulateRunsTheWholeChainAndReportsIt) {
    int status = -1;
    const std::string out = run_cli("simulate --scene paper-box --device spidar-sim --trajectory press --json", status);
    ASSERT_EQ(status, 0) << out;
    const nlohmann::json j = test::json_line(out);
    EXPECT_EQ(j.value("spidar_frame", ""), "X5") << out;
    const double pose = j.value("spidar_pose_error_m", -1.0), wrench = j.value("spidar_wrench_error_N", -1.0);
    const double p99 = j.value("spidar_tick_p99_us", -1.0);
    EXPECT_GT(pose, 0.0) << out;  // quantisation shows
    EXPECT_LT(pose, 1e-4) << out;
    EXPECT_GE(wrench, 0.0) << out;
    EXPECT_LT(wrench, 1e-6) << out;
    EXPECT_GT(p99, 0.0) << out;
    EXPECT_EQ(j.value("spidar_infeasible_ticks", -1), 0) << out;
    EXPECT_EQ(j.value("pop_through", -1), 0) << out;
    // the exchange (the simulated frame's step) on its own, and the safety counters
    EXPECT_GT(j.value("spidar_exchange_p99_us", -1.0), 0.0) << out;
    // (a 0.65 N press changes slower than 2000 N/s and stays below the clamp: no event)
    for (const char* key : {"spidar_pose_non_finite", "spidar_nan_guard_events", "spidar_force_clamped_ticks",
                            "spidar_rate_limited_ticks", "spidar_slack_events", "spidar_dropped_replies",
                            "spidar_resyncs", "spidar_reconnects"})
        EXPECT_EQ(j.value(key, -1), 0) << key << ": " << out;
    EXPECT_EQ(j.value("spidar_needs_calibration", true), false) << out;
    const std::string bad = run_cli("simulate --scene paper-box --device spidar --trajectory press", status);
    EXPECT_EQ(status, 1);  // no board on this machine: a clear error, not a crash
    EXPECT_NE(bad.find("device 'spidar'"), std::string::npos) << bad;
}

}  // namespace
}  // namespace oph::haptics
