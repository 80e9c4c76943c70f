// op-haptics-cli: everything that runs without a window.
#include <cstdio>
#include <exception>
#include <string>

#include "app/cli/args.hpp"
#include "app/cli/commands.hpp"

namespace {

void print_help() {
    std::printf(
        "op-haptics-cli: headless oriented-particle haptics (Ding, Mitake & Hasegawa 2015)\n"
        "\n"
        "usage: op-haptics-cli <command> [options]\n"
        "\n"
        "commands:\n"
        "  simulate   step a scene with no device and report timing and state\n"
        "  validate   check a scene file without running it\n"
        "  experiment the paper's evaluation: 'experiment paper --out DIR'\n"
        "  snapshot   render a scene offscreen to PNG (OSMesa), optionally compare with a golden\n"
        "  study      what accuracy costs in time: 'study --out DIR [--scene S ...] [--quick]'\n"
        "  device     SPIDAR-G6 motor boards on serial ports: 'device list'\n"
        "  help       this text; 'op-haptics-cli <command> --help' for a command's options\n");
}

}  // namespace

int main(int argc, char** argv) {
    const std::string cmd = argc > 1 ? argv[1] : "simulate";
    try {
        if (cmd == "help" || cmd == "--help" || cmd == "-h") {
            print_help();
            return 0;
        }
        if (cmd == "simulate") return oph::cli::run_simulate(argc, argv, argc > 1 ? 2 : 1);
        if (cmd == "validate") return oph::cli::run_validate(argc, argv, 2);
        if (cmd == "experiment") return oph::cli::run_experiment(argc, argv, 2);
        if (cmd == "snapshot") return oph::cli::run_snapshot(argc, argv, 2);
        if (cmd == "study") return oph::cli::run_study(argc, argv, 2);
        if (cmd == "device") return oph::cli::run_device(argc, argv, 2);
        std::fprintf(stderr, "op-haptics-cli: unknown command '%s'\n\n", cmd.c_str());
        print_help();
        return 2;
    } catch (const oph::cli::UsageError& e) {
        std::fprintf(stderr, "op-haptics-cli %s: %s\n", cmd.c_str(), e.what());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "op-haptics-cli %s: error: %s\n", cmd.c_str(), e.what());
        return 1;
    }
}
