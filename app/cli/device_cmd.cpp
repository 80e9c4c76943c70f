// `device list`: probes serial ports for SPIDAR-G6 motor boards (shared/docs/spidar-uart.md
// section 3) and lists what answers.
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/cli/args.hpp"
#include "app/cli/commands.hpp"
#include "haptics/devices/spidar/uart/serial_port.hpp"
#include "haptics/devices/spidar/uart/spidar_uart.hpp"

namespace oph::cli {

void print_device_help() {
    std::printf(
        "usage: op-haptics-cli device list [--port PATH] [--dev-dir DIR] [--timeout-ms N]\n"
        "\n"
        "Probes serial ports for SPIDAR-G6 motor boards (the StuffedV3 UART protocol at\n"
        "2000000 baud 8N1): each board id 0-7 gets a BOARD_INFO request, and every board that\n"
        "answers is listed with its model and channels.\n"
        "  --port PATH      probe this port only (a device, or a board emulator's pty)\n"
        "  --dev-dir DIR    where to look for ttyUSB*, ttyACM*, ttyS* (default /dev)\n"
        "  --timeout-ms N   wait per board id, 1-1000 ms (default 50; only absent ids wait)\n"
        "Exit status: 0 at least one board found, 1 none found, 2 usage error.\n");
}

int run_device(int argc, char** argv, int first) {
    if (wants_help(argc, argv, first)) {
        print_device_help();
        return 0;
    }
    if (first >= argc || std::string(argv[first]) != "list")
        throw UsageError("expected 'device list' (see 'op-haptics-cli device --help')");
    const Args args(argc, argv, first + 1, {"port", "dev-dir", "timeout-ms"}, {});
    const long timeout_us = static_cast<long>(args.integer("timeout-ms", 50, 1, 1000)) * 1000;
    const std::string dev_dir = args.str("dev-dir", "/dev");
    std::vector<std::string> ports;
    if (args.has("port")) {
        ports.push_back(args.str("port", ""));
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

}  // namespace oph::cli
