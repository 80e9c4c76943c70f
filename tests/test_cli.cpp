// The op-haptics-cli executable, run as a user runs it.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include "tests/support/cli_runner.hpp"

namespace {

using Result = oph::test::CliResult;

Result run(const std::string& args) { return oph::test::run_cli(args); }

std::string last_line(const std::string& s) {
    std::size_t end = s.find_last_not_of('\n');
    std::size_t begin = s.rfind('\n', end);
    return s.substr(begin == std::string::npos ? 0 : begin + 1, end - (begin == std::string::npos ? 0 : begin + 1) + 1);
}

double json_number(const std::string& json, const std::string& key) {
    const std::size_t k = json.find("\"" + key + "\":");
    EXPECT_NE(k, std::string::npos) << key << " missing in " << json;
    if (k == std::string::npos) return std::nan("");
    return std::stod(json.substr(k + key.size() + 3));
}

TEST(Cli, SimulatePaperBoxPrintsJson) {
    const Result r = run("simulate --scene paper-box --steps 200 --json");
    ASSERT_EQ(r.status, 0) << r.out;
    const std::string j = last_line(r.out);
    EXPECT_EQ(json_number(j, "particles"), 25);
    EXPECT_EQ(json_number(j, "vertices"), 98);
    EXPECT_EQ(json_number(j, "steps"), 200);
    EXPECT_GT(json_number(j, "deform_us"), 0.0);
    EXPECT_GT(json_number(j, "blend_us"), 0.0);
    // no gravity and no device: the held box stays at rest
    EXPECT_LT(json_number(j, "max_displacement_m"), 1e-9);
    EXPECT_NE(j.find("\"finite\":true"), std::string::npos);
    EXPECT_NE(r.out.find("Deform"), std::string::npos);
}

TEST(Cli, DefaultSceneIsTheBunny) {
    const Result r = run("simulate --steps 20 --json");
    ASSERT_EQ(r.status, 0) << r.out;
    EXPECT_NE(last_line(r.out).find("\"scene\":\"bunny\""), std::string::npos);
    EXPECT_EQ(json_number(last_line(r.out), "particles"), 80);
}

TEST(Cli, BadInputIsNamed) {
    Result r = run("simulate --scene teapot");
    EXPECT_EQ(r.status, 1);
    EXPECT_NE(r.out.find("unknown scene 'teapot'"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("paper-box"), std::string::npos);
    r = run("simulate --steps 0");
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.out.find("--steps = '0'"), std::string::npos) << r.out;
    r = run("simulate --stepz 3");
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.out.find("unknown option '--stepz'"), std::string::npos) << r.out;
    r = run("simulate --help");
    EXPECT_EQ(r.status, 0);
    EXPECT_NE(r.out.find("max_displacement_m"), std::string::npos);
}

TEST(Cli, SimulateWithAPressRunsTheHapticLoop) {
    const Result r = run("simulate --scene paper-box --trajectory press --coupling constraint --json");
    ASSERT_EQ(r.status, 0) << r.out;
    const std::string j = last_line(r.out);
    for (const char* key : {"haptic_tick_p50_us", "haptic_tick_p99_us", "max_force_N", "max_penetration_m", "pop_through"})
        EXPECT_NE(j.find(std::string("\"") + key + "\":"), std::string::npos) << key << " in " << j;
    EXPECT_EQ(json_number(j, "pop_through"), 0);
    // 5 mm into a 2 cm box with k_f = 300 N/m: a real, bounded force
    EXPECT_GT(json_number(j, "max_force_N"), 0.1);
    EXPECT_LT(json_number(j, "max_force_N"), 1.5);
    EXPECT_NE(j.find("\"coupling\":\"constraint\""), std::string::npos);
    const Result bad = run("simulate --scene paper-box --trajectory press --coupling springy");
    EXPECT_EQ(bad.status, 2);
    EXPECT_NE(bad.out.find("--coupling = 'springy'"), std::string::npos) << bad.out;
}

TEST(Cli, ValidateNamesTheProblem) {
    Result r = run("validate --scene paper-box");
    EXPECT_EQ(r.status, 0) << r.out;
    EXPECT_NE(r.out.find("25 particles, 98 vertices"), std::string::npos) << r.out;
    r = run("validate --scene /nonexistent/x.toml");
    EXPECT_EQ(r.status, 1);
    EXPECT_NE(r.out.find("/nonexistent/x.toml: scene file not found"), std::string::npos) << r.out;
}

TEST(Cli, MissingAssetDirectoryIsReported) {
    const Result r = run("simulate --scene paper-box --steps 1 2>&1 </dev/null; OPH_ASSET_DIR=/nonexistent " +
                         std::string(OPH_CLI_PATH) + " simulate --scene paper-box --steps 1");
    EXPECT_NE(r.out.find("no scenes in /nonexistent/scenes"), std::string::npos) << r.out;
}

}  // namespace
