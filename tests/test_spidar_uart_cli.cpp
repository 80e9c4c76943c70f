// `op-haptics-cli device list`, run as a user runs it, against the board emulator's pty.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "tests/support/spidar_board_emulator.hpp"
#include "tests/support/cli_runner.hpp"

namespace oph::haptics {
namespace {

using Result = test::CliResult;
using test::run_cli;

struct TempDir {
    std::string path;
    TempDir() {
        char tmpl[] = "/tmp/oph_devlist_XXXXXX";
        path = ::mkdtemp(tmpl);
    }
    ~TempDir() { std::filesystem::remove_all(path); }
};

TEST(SpidarDeviceList, ListsTheEmulatedBoardsOnAPort) {
    SpidarBoardEmulator::Options o;
    o.boards = {{1, uart::kB5mModel}, {3, uart::kB5mModel}};
    SpidarBoardEmulator emu(o);
    const Result r = run_cli("device list --timeout-ms 100 --port " + emu.port());
    EXPECT_EQ(r.status, 0) << r.out;
    EXPECT_NE(r.out.find(emu.port() + ": 2 boards"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("id 1: B5M (model 7), 8 motors, 8 currents (board reports 0), 4 forces"), std::string::npos)
        << r.out;
    EXPECT_NE(r.out.find("id 3: B5M (model 7)"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("id 2:"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("found 2 boards on 1 port"), std::string::npos) << r.out;
    EXPECT_EQ(emu.headers_seen(1, uart::kBoardInfo), 1u);
}

TEST(SpidarDeviceList, ScansTheDeviceDirectory) {
    TempDir dir;
    SpidarBoardEmulator::Options o;
    o.link_path = dir.path + "/ttyACM0";
    o.boards = {{6, uart::kB5mModel}};
    SpidarBoardEmulator emu(o);
    // a port where nothing answers, and names that are not serial ports
    const int m = ::posix_openpt(O_RDWR | O_NOCTTY);
    ASSERT_GE(m, 0);
    ASSERT_EQ(::grantpt(m), 0);
    ASSERT_EQ(::unlockpt(m), 0);
    std::filesystem::create_symlink(::ptsname(m), dir.path + "/ttyUSB0");
    std::filesystem::create_symlink(::ptsname(m), dir.path + "/ttyUSBx");
    std::filesystem::create_symlink(::ptsname(m), dir.path + "/tty0");
    const Result r = run_cli("device list --timeout-ms 100 --dev-dir " + dir.path);
    ::close(m);
    EXPECT_EQ(r.status, 0) << r.out;
    EXPECT_NE(r.out.find(dir.path + "/ttyACM0: 1 board"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("id 6: B5M (model 7)"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("found 1 board on 1 port"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(dir.path + "/ttyUSB0: no answer to BOARD_INFO on board ids 0-7"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("ttyUSBx"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("tty0"), std::string::npos) << r.out;
}

TEST(SpidarDeviceList, NoDeviceIsAClearMessageAndExitCode1) {
    TempDir empty;
    Result r = run_cli("device list --dev-dir " + empty.path);
    EXPECT_EQ(r.status, 1) << r.out;
    EXPECT_NE(r.out.find("no SPIDAR board found: no serial ports in " + empty.path +
                         " (looked for ttyUSB*, ttyACM*, ttyS*)"),
              std::string::npos)
        << r.out;

    // a port that answers nothing
    const int m = ::posix_openpt(O_RDWR | O_NOCTTY);
    ASSERT_GE(m, 0);
    ASSERT_EQ(::grantpt(m), 0);
    ASSERT_EQ(::unlockpt(m), 0);
    const std::string slave = ::ptsname(m);
    r = run_cli("device list --timeout-ms 3 --port " + slave);
    ::close(m);
    EXPECT_EQ(r.status, 1) << r.out;
    EXPECT_NE(r.out.find("no SPIDAR board found; tried 1 port at 2000000 baud 8N1, 3 ms per board id"),
              std::string::npos)
        << r.out;
    EXPECT_NE(r.out.find(slave + ": no answer to BOARD_INFO on board ids 0-7"), std::string::npos) << r.out;
}

TEST(SpidarDeviceList, AMissingPortIsNamedWithTheError) {
    const Result r = run_cli("device list --port /dev/ttyUSB_oph_missing");
    EXPECT_EQ(r.status, 1) << r.out;
    EXPECT_NE(r.out.find("/dev/ttyUSB_oph_missing: cannot open serial port '/dev/ttyUSB_oph_missing': No such "
                         "file or directory"),
              std::string::npos)
        << r.out;
}

TEST(SpidarUartSimulate, ASceneRunsTheRealSpidarPathOnTheEmulator) {
    // paper-box with [device] kind = "spidar" on the emulator's pty: the whole chain of the
    // real device (exchange, counts, pose, tensions, digits on the wire) from the command line
    SpidarBoardEmulator emu(SpidarBoardEmulator::Options{});
    TempDir dir;
    std::ifstream in(std::string(OPH_ASSET_DIR) + "/scenes/paper-box.toml");
    std::stringstream text;
    text << in.rdbuf();
    std::string scene = text.str();
    const std::string rel = "\"../meshes/box.obj\"";
    ASSERT_NE(scene.find(rel), std::string::npos);
    scene.replace(scene.find(rel), rel.size(), "\"" + std::string(OPH_ASSET_DIR) + "/meshes/box.obj\"");
    scene += "\n[device]\nkind = \"spidar\"\nport = \"" + emu.port() + "\"\n";
    const std::string file = dir.path + "/spidar-box.toml";
    std::ofstream(file) << scene;
    const Result r = run_cli("simulate --scene " + file + " --trajectory press --steps 30 --json");
    EXPECT_EQ(r.status, 0) << r.out;
    const nlohmann::json j = test::json_line(r.out);
    EXPECT_EQ(j.value("spidar_frame", "").rfind("X5", 0), 0u) << r.out;
    EXPECT_EQ(j.value("finite", false), true) << r.out;
    EXPECT_EQ(j.value("steps", 0), 30) << r.out;
    EXPECT_EQ(j.value("spidar_needs_calibration", true), false) << r.out;
    EXPECT_GE(emu.current_commands(1), 300u) << r.out;  // 30 steps of 10 ms at 1 kHz
    EXPECT_NE(r.out.find("SPIDAR UART on '" + emu.port() + "'"), std::string::npos) << r.out;
}

TEST(SpidarDeviceList, UsageErrors) {
    Result r = run_cli("device");
    EXPECT_EQ(r.status, 2) << r.out;
    EXPECT_NE(r.out.find("expected 'device list'"), std::string::npos) << r.out;
    r = run_cli("device list --timeout-ms 0");
    EXPECT_EQ(r.status, 2) << r.out;
    r = run_cli("device --help");
    EXPECT_EQ(r.status, 0) << r.out;
    EXPECT_NE(r.out.find("--dev-dir"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace oph::haptics
