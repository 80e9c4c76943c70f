// `device list`: probes serial ports for SPIDAR-G6 motor boards (shared/docs/spidar-uart.md
// section 3) and lists what answers.
#include <cstdio>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/cli/commands.hpp"
#include "app/cli/options.hpp"
#include "haptics/devices/spidar/uart/serial_port.hpp"
#include "haptics/devices/spidar/uart/spidar_uart.hpp"

namespace oph::cli {

namespace {

struct DeviceListOptions {
    std::optional<std::string> port;  ///< default: every serial port in dev_dir
    std::string dev_dir = "/dev";
    long long timeout_ms = 50;
};

int run_device_list(const DeviceListOptions& o) {
    const long timeout_us = static_cast<long>(o.timeout_ms) * 1000;
    const std::string& dev_dir = o.dev_dir;
    std::vector<std::string> ports;
    if (o.port) {
        ports.push_back(*o.port);
    } else {
        ports = haptics::list_serial_ports(dev_dir);
        if (ports.empty()) {
            std::printf("no SPIDAR board found: no serial ports in %s (looked for ttyUSB*, ttyACM*, ttyS*)\n",
                        dev_dir.c_str());
            return 1;
        }
    }
    int boards = 0, ports_with_boards = 0;
    std::vector<std::string> tried;
    for (const std::string& port : ports) {
        try {
            haptics::SerialPort sp = haptics::SerialPort::open(port);
            const auto found = haptics::probe_spidar_boards(sp, timeout_us);
            if (found.empty()) {
                tried.push_back(port + ": no answer to BOARD_INFO on board ids 0-7");
                continue;
            }
            std::printf("%s: %zu board%s\n", port.c_str(), found.size(), found.size() == 1 ? "" : "s");
            for (const auto& b : found) std::printf("  %s\n", b.summary().c_str());
            boards += static_cast<int>(found.size());
            ++ports_with_boards;
        } catch (const std::exception& e) {
            tried.push_back(port + ": " + e.what());
        }
    }
    if (boards > 0) {
        std::printf("found %d board%s on %d port%s\n", boards, boards == 1 ? "" : "s", ports_with_boards,
                    ports_with_boards == 1 ? "" : "s");
        if (!tried.empty()) std::printf("no board on:\n");
        for (const std::string& t : tried) std::printf("  %s\n", t.c_str());
        return 0;
    }
    std::printf("no SPIDAR board found; tried %zu port%s at 2000000 baud 8N1, %ld ms per board id:\n", ports.size(),
                ports.size() == 1 ? "" : "s", timeout_us / 1000);
    for (const std::string& t : tried) std::printf("  %s\n", t.c_str());
    return 1;
}

}  // namespace

void add_device(CLI::App& app, int& status) {
    CLI::App* device = app.add_subcommand("device", "SPIDAR-G6 motor boards on serial ports: 'device list'");
    device->require_subcommand(0, 1);
    device->callback([device] {
        if (device->get_subcommands().empty())
            throw UsageError("expected 'device list' (see 'op-haptics-cli device --help')");
    });
    auto o = std::make_shared<DeviceListOptions>();
    CLI::App* list = device->add_subcommand("list", "probe serial ports for SPIDAR-G6 motor boards and list them");
    list->add_option("--port", o->port, "probe this port only (a device, or a board emulator's pty)")->type_name("PATH");
    list->add_option("--dev-dir", o->dev_dir, "where to look for ttyUSB*, ttyACM*, ttyS*")
        ->type_name("DIR")
        ->capture_default_str();
    list->add_option("--timeout-ms", o->timeout_ms, "wait per board id (ms; only absent ids wait)")
        ->type_name("N")
        ->check(integer_in(1, 1000))
        ->capture_default_str();
    list->footer(
        "Probes serial ports for SPIDAR-G6 motor boards (the StuffedV3 UART protocol at\n"
        "2000000 baud 8N1): each board id 0-7 gets a BOARD_INFO request, and every board that\n"
        "answers is listed with its model and channels.\n"
        "Exit status: 0 at least one board found, 1 none found, 2 usage error.");
    list->callback([o, &status] { status = run_device_list(*o); });
}

}  // namespace oph::cli
