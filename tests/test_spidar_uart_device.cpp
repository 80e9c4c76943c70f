// The real SPIDAR-G6 through the device factory: the model (spidar_device) on the UART
// driver, against the board emulator. The whole chain at the hardware's level: counts in,
// pose out, tensions to signed SDEC digits on the wire.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <string>
#include <thread>
#include <unistd.h>

#include "haptics/devices/registry/device_registry.hpp"
#include "tests/support/spidar_board_emulator.hpp"
#include "haptics/devices/spidar/spidar_device.hpp"
#include "haptics/devices/spidar/uart/spidar_uart.hpp"

namespace oph::haptics {
namespace {

DeviceRequest spidar_request(const std::string& port) {
    DeviceRequest q;
    q.kind = "spidar";
    q.port = port;
    q.frame = "X5";
    q.centre_at_start = false;
    q.frame_centre_m = Vec3(0.0, 0.1, 0.0);
    // The emulator is a thread on a pty, not a board: under a loaded ctest -j2 its wake-up
    // missed the default 600 us in all 10 calibration exchanges once (a clean-clone run on 23
    // December). These tests are about the protocol and the calibration, not that budget.
    q.reply_timeout_us = 2500;
    return q;
}

TEST(SpidarUartDevice, TheFactoryDrivesTheBoardsWithTheX5rSigns) {
    SpidarBoardEmulator emu(SpidarBoardEmulator::Options{});
    // calibration retries a reply lost to a loaded machine (SpidarDevice's constructor)
    const std::unique_ptr<Device> device = make_device(spidar_request(emu.port()));
    auto* spidar = dynamic_cast<SpidarDevice*>(device.get());
    ASSERT_NE(spidar, nullptr);
    EXPECT_NE(spidar->io().describe().find("B5M"), std::string::npos);

    // A read whose reply misses the 600 us budget (a busy CI machine) is reported invalid and
    // keeps the last counts; read until one is valid.
    double t = 0.0;  // s, one tick per read
    auto read_valid = [&] {
        DeviceSample r;
        for (int k = 0; k < 100; ++k, t += 1e-3)
            if ((r = device->read(t)).valid) break;
        t += 1e-3;
        return r;
    };
    // counts 0 = the calibration: the grip at the frame centre
    DeviceSample s = read_valid();
    ASSERT_TRUE(s.valid);
    EXPECT_LT((s.position_m - Vec3(0.0, 0.1, 0.0)).norm(), 1e-6);

    // a push along +x: every string stays taut, so on the wire the X5R wants positive digits
    // on the even motors and negative on the odd ones (voltPerNewton +0.091 / -0.091)
    device->set_force(Vec3(1.0, 0.0, 0.0));
    const std::uint64_t before = emu.current_commands(1);
    device->read(t);  // sends the commands stored by set_force
    t += 1e-3;
    const auto t0 = std::chrono::steady_clock::now();
    while (emu.current_commands(1) <= before && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(1)) {
    }
    const auto digits = emu.currents(1);
    for (int m = 0; m < 8; ++m) {
        const double v = spidar->diagnostics().volts[static_cast<std::size_t>(m)];
        EXPECT_EQ(digits[static_cast<std::size_t>(m)], SpidarUart::volts_to_digits(v)) << "motor " << m;
        if (m % 2 == 0)
            EXPECT_GT(digits[static_cast<std::size_t>(m)], 0) << "motor " << m;
        else
            EXPECT_LT(digits[static_cast<std::size_t>(m)], 0) << "motor " << m;
    }

    // strings paid out on motor 0 (X5R: its count goes down) move the solved grip
    std::array<std::int32_t, 8> counts{};
    counts[0] = -200;  // 4.5 mm of string
    emu.set_positions(1, counts);
    // a reply predates its packet's currents and a late one is taken a tick later, so the
    // new counts show within a few valid reads, not necessarily the first
    double moved = 0.0;
    for (int k = 0; k < 20 && moved <= 1e-4; ++k) {
        s = read_valid();
        ASSERT_TRUE(s.valid);
        moved = (s.position_m - Vec3(0.0, 0.1, 0.0)).norm();
    }
    EXPECT_GT(moved, 1e-4);
    EXPECT_LT(moved, 0.05);
}

// Unplug, power-cycle (counters restart at 0) and replug: the device must not go on with the
// old calibration. It flags needs_calibration, ramps the output to zero within the ramp and
// keeps the strings at minimum tension until recalibrate() at the centre.
TEST(SpidarUartDevice, AReconnectVoidsTheCalibrationUntilRecalibrated) {
    SpidarBoardEmulator::Options eo;
    eo.link_path = "/tmp/oph_spidar_reconnect_" + std::to_string(::getpid());
    SpidarBoardEmulator emu(eo);
    std::array<std::int32_t, 8> pos{};
    pos.fill(-300);  // the grip at the centre with these counts
    emu.set_positions(1, pos);
    const std::unique_ptr<Device> device = make_device(spidar_request(eo.link_path));
    auto* spidar = dynamic_cast<SpidarDevice*>(device.get());
    ASSERT_NE(spidar, nullptr);
    double t = 0.0;  // s
    const Vec3 push(1.0, 0.0, 0.0);  // N
    auto tick = [&] {
        const DeviceSample s = device->read(t);
        device->set_force(push);
        t += 1e-3;
        return s;
    };
    // past the 0.5 s soft start: the push is rendered
    for (int k = 0; k < 600; ++k) tick();
    ASSERT_FALSE(spidar->diagnostics().needs_calibration);
    EXPECT_NEAR((spidar->diagnostics().requested_force_N - push).norm(), 0.0, 1e-9);

    emu.unplug();
    pos.fill(0);  // power-cycled: the counters restart
    emu.set_positions(1, pos);
    tick();
    emu.replug();
    const auto t0 = std::chrono::steady_clock::now();
    while (spidar->io().stats().reconnects == 0 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(3)) {
        tick();
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    ASSERT_EQ(spidar->io().stats().reconnects, 1u);
    EXPECT_TRUE(spidar->diagnostics().needs_calibration);
    const double since = t;
    // the output falls to zero within the ramp and stays there; samples are invalid
    bool any_valid = false;
    double last_force = 1e9;
    for (int k = 0; k < 100; ++k) {
        any_valid = tick().valid || any_valid;
        const double f = spidar->diagnostics().requested_force_N.norm();
        EXPECT_LE(f, last_force + 1e-12) << "the ramp only goes down";
        last_force = f;
        if (t - since > SpidarDevice::kRecalibrationRamp_s + 2e-3) {
            EXPECT_EQ(f, 0.0) << "at " << t - since << " s after the reconnect";
            for (int m = 0; m < 8; ++m)  // minimum tension 0.3 N x |0.091| V/N
                EXPECT_NEAR(std::abs(spidar->diagnostics().volts[static_cast<std::size_t>(m)]), 0.3 * 0.091, 1e-12) << m;
        }
    }
    EXPECT_FALSE(any_valid);
    EXPECT_TRUE(spidar->diagnostics().needs_calibration);

    // recalibrate at the centre: the counts 0 are the centre now, and the soft start restarts
    bool recalibrated = false;
    double t_recal = 0.0;
    for (int k = 0; k < 100 && !recalibrated; ++k) {
        device->read(t);
        if ((recalibrated = spidar->recalibrate(t))) t_recal = t;
        device->set_force(push);
        t += 1e-3;
    }
    ASSERT_TRUE(recalibrated);
    DeviceSample s = tick();
    for (int k = 0; k < 100 && !s.valid; ++k) s = tick();
    ASSERT_TRUE(s.valid);
    EXPECT_FALSE(spidar->diagnostics().needs_calibration);
    EXPECT_EQ(spidar->diagnostics().recalibrations, 1u);
    EXPECT_LT((s.position_m - Vec3(0.0, 0.1, 0.0)).norm(), 1e-6);
    // the soft start: gain (t - t_recal) / 0.5 s
    EXPECT_LE(spidar->diagnostics().requested_force_N.norm(), (s.time_s - t_recal) / 0.5 + 1e-9);
    for (int k = 0; k < 600; ++k) tick();
    EXPECT_NEAR((spidar->diagnostics().requested_force_N - push).norm(), 0.0, 1e-9);
}

TEST(SpidarUartDevice, AMissingPortIsADeviceErrorNamingIt) {
    try {
        make_device(spidar_request("/dev/ttyUSB_oph_missing"));
        ADD_FAILURE() << "no error";
    } catch (const DeviceError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("device 'spidar': port = '/dev/ttyUSB_oph_missing': cannot open serial port "
                         "'/dev/ttyUSB_oph_missing': No such file or directory"),
                  std::string::npos)
            << m;
    }
}

TEST(SpidarUartDevice, TheReplyBudgetReachesTheDriver) {
    SpidarBoardEmulator emu(SpidarBoardEmulator::Options{});
    DeviceRequest q = spidar_request(emu.port());
    q.reply_timeout_us = 2500;  // a slow USB adapter
    const std::unique_ptr<Device> device = make_device(q);
    auto* spidar = dynamic_cast<SpidarDevice*>(device.get());
    ASSERT_NE(spidar, nullptr);
    EXPECT_NE(spidar->io().describe().find("reply timeout 2500"), std::string::npos) << spidar->io().describe();
}

TEST(SpidarUartDevice, TwoBoardsAreNotASpidarG6) {
    SpidarBoardEmulator::Options o;
    o.boards = {{1, uart::kB5mModel}, {2, uart::kB5mModel}};
    SpidarBoardEmulator emu(o);
    DeviceRequest q = spidar_request(emu.port());
    // a board whose BOARD_INFO reply is starved past the probe budget on a loaded machine
    // would leave one board of 8 motors, a valid device: give the probe time to see both
    q.probe_timeout_us = 400000;
    try {
        make_device(q);
        ADD_FAILURE() << "no error";
    } catch (const DeviceError& e) {
        EXPECT_NE(std::string(e.what()).find("device 'spidar'"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("16"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace oph::haptics
