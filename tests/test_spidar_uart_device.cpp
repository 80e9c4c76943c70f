// The real SPIDAR-G6 through the device factory: the model (spidar_device) on the UART
// driver, against the board emulator. The whole chain at the hardware's level: counts in,
// pose out, tensions to signed SDEC digits on the wire.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <string>

#include "haptics/device_factory.hpp"
#include "haptics/spidar_board_emulator.hpp"
#include "haptics/spidar_device.hpp"
#include "haptics/spidar_uart.hpp"

namespace oph::haptics {
namespace {

DeviceRequest spidar_request(const std::string& port) {
    DeviceRequest q;
    q.kind = "spidar";
    q.port = port;
    q.frame = "X5";
    q.centre_at_start = false;
    q.frame_centre_m = Vec3(0.0, 0.1, 0.0);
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

TEST(SpidarUartDevice, TwoBoardsAreNotASpidarG6) {
    SpidarBoardEmulator::Options o;
    o.boards = {{1, uart::kB5mModel}, {2, uart::kB5mModel}};
    SpidarBoardEmulator emu(o);
    try {
        make_device(spidar_request(emu.port()));
        ADD_FAILURE() << "no error";
    } catch (const DeviceError& e) {
        EXPECT_NE(std::string(e.what()).find("device 'spidar'"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("16"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace oph::haptics
