// Runs op-haptics-cli (OPH_CLI_PATH, set by CMake) as a child process, for the tests of the
// commands: its exit status and everything it printed (stdout and stderr together).
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace oph::test {

struct CliResult {
    int status = -1;  ///< exit status; -1 when it could not run or did not exit normally
    std::string out;  ///< stdout and stderr, interleaved as printed
};

inline CliResult run_cli(const std::string& args) {
    const std::string cmd = std::string(OPH_CLI_PATH) + " " + args + " 2>&1";
    CliResult r;
    FILE* p = popen(cmd.c_str(), "r");
    if (!p) return r;
    std::array<char, 4096> buf;
    while (std::fgets(buf.data(), buf.size(), p)) r.out += buf.data();
    const int s = pclose(p);
    r.status = WIFEXITED(s) ? WEXITSTATUS(s) : -1;
    return r;
}

/// The JSON object of a --json run, from its stdout and stderr together: the one line that
/// starts with '{' (stdout holds only that line; the text for people goes to stderr).
inline nlohmann::json json_line(const std::string& out) {
    std::istringstream lines(out);
    for (std::string line; std::getline(lines, line);)
        if (line.rfind('{', 0) == 0) return nlohmann::json::parse(line);
    ADD_FAILURE() << "no JSON line in " << out;
    return nlohmann::json::object();
}

}  // namespace oph::test
