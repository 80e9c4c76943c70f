// op-haptics-cli: everything that runs without a window. The command line is CLI11's
// (app/cli/options.hpp): one subcommand per command, typed and checked options, --help for
// the program and for each command.
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "app/cli/commands.hpp"
#include "app/cli/options.hpp"
#include "engine/simd_path.hpp"

namespace {

const char* kAbout =
    "op-haptics-cli: headless oriented-particle haptics (Ding, Mitake & Hasegawa 2015).\n"
    "'op-haptics-cli demo' shows the point: the bunny pressed through both couplings.\n"
    "With no command it simulates the default scene (bunny). 'op-haptics-cli COMMAND --help'\n"
    "gives a command's options.";

void add_help(CLI::App& app) {
    CLI::App* help = app.add_subcommand("help", "this text; 'op-haptics-cli COMMAND --help' for a command's options");
    // the program's own help (App::help() would describe the selected command: this one)
    help->callback([&app] { std::cout << app.get_formatter()->make_help(&app, app.get_name(), CLI::AppFormatMode::Normal); });
}

// "op-haptics-cli simulate: " before a message about that command
std::string prefix(const CLI::App& app) {
    const std::string cmd = oph::cli::selected_command(app);
    return "op-haptics-cli" + (cmd.empty() ? std::string() : " " + cmd) + ": ";
}

}  // namespace

int main(int argc, char** argv) {
    // OPH_SIMD forces the step's SIMD path (engine/simd_path.hpp): a value this CPU cannot
    // run stops here rather than measuring another path under its name
    if (const std::string problem = oph::simd_env_problem(); !problem.empty()) {
        std::fprintf(stderr, "op-haptics-cli: error: %s\n", problem.c_str());
        return 2;
    }
    CLI::App app(kAbout, "op-haptics-cli");
    app.get_formatter()->column_width(28);
    app.require_subcommand(0, 1);
    int status = 0;
    oph::cli::add_demo(app, status);
    oph::cli::add_simulate(app, status);
    oph::cli::add_validate(app, status);
    oph::cli::add_experiment(app, status);
    oph::cli::add_snapshot(app, status);
    oph::cli::add_study(app, status);
    oph::cli::add_hardcases(app, status);
    oph::cli::add_replay(app, status);
    oph::cli::add_trials(app, status);
    oph::cli::add_device(app, status);
    oph::cli::add_bench(app, status);
    add_help(app);
    try {
        if (argc > 1) {
            app.parse(argc, argv);
        } else {
            std::vector<std::string> simulate_the_default{"simulate"};
            app.parse(simulate_the_default);
        }
        return status;
    } catch (const CLI::CallForHelp&) {
        std::cout << oph::cli::help_text(app);
        return 0;
    } catch (const CLI::ParseError& e) {
        if (e.get_exit_code() == 0) return app.exit(e);
        std::fprintf(stderr, "%s%s\n", prefix(app).c_str(), oph::cli::usage_message(app, e).c_str());
        return 2;
    } catch (const oph::cli::UsageError& e) {
        std::fprintf(stderr, "%s%s\n", prefix(app).c_str(), e.what());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%serror: %s\n", prefix(app).c_str(), e.what());
        return 1;
    }
}
