// The op-haptics-cli executable, run as a user runs it. JSON output is read with
// nlohmann-json: stdout alone must parse as exactly one object.
#include <gtest/gtest.h>

#include <algorithm>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "app/cli/json_output.hpp"
#include "engine/simd_path.hpp"
#include "tests/support/cli_runner.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Result = oph::test::CliResult;
using oph::default_simd_path;
using oph::kSimdPaths;
using oph::simd_env_problem_of;
using oph::simd_path_name;
using oph::simd_path_supported;
using oph::SimdPath;
using oph::widest_simd_path;

Result run(const std::string& args) { return oph::test::run_cli(args); }

// A run with stdout and stderr apart: `out` is stdout alone, `err` stderr.
struct Split {
    int status = -1;
    std::string out, err;
};

/// env: "NAME=value" set for the child only (empty: none).
Split run_split(const std::string& args, const std::string& env = "") {
    const fs::path err = fs::temp_directory_path() / ("oph_test_cli_err_" + std::to_string(::getpid()) + ".txt");
    Split r;
    const std::string prefix = env.empty() ? std::string() : "env " + env + " ";
    FILE* p = popen((prefix + std::string(OPH_CLI_PATH) + " " + args + " 2>" + err.string()).c_str(), "r");
    if (!p) return r;
    std::array<char, 4096> buf;
    while (std::fgets(buf.data(), buf.size(), p)) r.out += buf.data();
    const int s = pclose(p);
    r.status = WIFEXITED(s) ? WEXITSTATUS(s) : -1;
    std::ifstream in(err);
    std::stringstream ss;
    ss << in.rdbuf();
    r.err = ss.str();
    fs::remove(err);
    return r;
}

// stdout parsed by a strict parser: one JSON value and nothing else (json::parse refuses
// anything after it but whitespace), and that value an object
json stdout_object(const Split& r) {
    json j;
    try {
        j = json::parse(r.out);
    } catch (const json::parse_error& e) {
        ADD_FAILURE() << "stdout is not one JSON value (" << e.what() << "):\n" << r.out;
        return json::object();
    }
    EXPECT_TRUE(j.is_object()) << r.out;
    return j;
}

// A shipped scene's file at `path` with its mesh path made absolute (so the copy can live
// anywhere), `extra_lines` appended and, when given, `new_name` (TOML) as its name.
std::string scene_copy(const std::string& name, const std::string& path, const std::string& extra_lines = "",
                       const std::string& new_name = "") {
    std::ifstream in(std::string(OPH_ASSET_DIR) + "/scenes/" + name + ".toml");
    std::stringstream text;
    text << in.rdbuf();
    std::string scene = text.str();
    const std::string rel = "\"../meshes/box.obj\"";
    if (scene.find(rel) != std::string::npos)
        scene.replace(scene.find(rel), rel.size(), "\"" + std::string(OPH_ASSET_DIR) + "/meshes/box.obj\"");
    if (!new_name.empty()) {
        const std::string key = "name = \"" + name + "\"";
        EXPECT_NE(scene.find(key), std::string::npos) << scene;
        if (scene.find(key) != std::string::npos) scene.replace(scene.find(key), key.size(), "name = " + new_name);
    }
    std::ofstream(path) << scene << extra_lines;
    return path;
}

TEST(Cli, SimulatePaperBoxPrintsJson) {
    const Split r = run_split("simulate --scene paper-box --steps 200 --json");
    ASSERT_EQ(r.status, 0) << r.out << r.err;
    const json j = stdout_object(r);
    EXPECT_EQ(j.at("scene"), "paper-box");
    EXPECT_EQ(j.at("particles"), 25);
    EXPECT_EQ(j.at("vertices"), 98);
    EXPECT_EQ(j.at("steps"), 200);
    EXPECT_DOUBLE_EQ(j.at("dt_s").get<double>(), 0.01);
    EXPECT_GT(j.at("deform_us").get<double>(), 0.0);
    EXPECT_GT(j.at("blend_us").get<double>(), 0.0);
    // no gravity and no device: the held box stays at rest
    EXPECT_LT(j.at("max_displacement_m").get<double>(), 1e-9);
    EXPECT_EQ(j.at("finite"), true);
    EXPECT_TRUE(j.at("asleep_steps").is_number_integer());
    EXPECT_FALSE(j.contains("coupling")) << "no device: no haptic fields";
    // the text for people went to stderr
    EXPECT_NE(r.err.find("Deform"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("particles 25, vertices 98"), std::string::npos) << r.err;
}

TEST(Cli, WithoutJsonTheTextIsOnStdout) {
    const Split r = run_split("simulate --scene paper-box --steps 5");
    ASSERT_EQ(r.status, 0) << r.out << r.err;
    EXPECT_NE(r.out.find("median per step: Deform"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find('{'), std::string::npos) << r.out;
    EXPECT_EQ(r.err, "");
}

TEST(Cli, DefaultSceneIsTheBunny) {
    const Split r = run_split("simulate --steps 20 --json");
    ASSERT_EQ(r.status, 0) << r.out << r.err;
    const json j = stdout_object(r);
    EXPECT_EQ(j.at("scene"), "bunny");
    EXPECT_EQ(j.at("particles"), 80);
    EXPECT_EQ(j.at("steps"), 20);
}

TEST(Cli, BadInputIsNamed) {
    Result r = run("simulate --scene teapot");
    EXPECT_EQ(r.status, 1);
    EXPECT_NE(r.out.find("unknown scene 'teapot'"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("paper-box"), std::string::npos);
    r = run("simulate --steps 0");
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.out.find("--steps = '0'"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("expected an integer in [1, 10000000]"), std::string::npos) << r.out;
    r = run("simulate --steps 1.5");
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.out.find("--steps = '1.5'"), std::string::npos) << r.out;
    r = run("simulate --stepz 3");
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.out.find("unknown option '--stepz'"), std::string::npos) << r.out;
    r = run("simulate --k-c 2");
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.out.find("--k-c = '2': expected a number in [0, 1]"), std::string::npos) << r.out;
    r = run("simulate --k-c nan");
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.out.find("--k-c = 'nan'"), std::string::npos) << r.out;
    r = run("simulate --device joystick --trajectory press");
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.out.find("--device = 'joystick'"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("'spidar-sim'"), std::string::npos) << r.out;
    r = run("simulate --steps");
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.out.find("--steps"), std::string::npos) << r.out;
    r = run("teapot");
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.out.find("unknown command 'teapot'"), std::string::npos) << r.out;
    r = run("simulate --help");
    EXPECT_EQ(r.status, 0);
    EXPECT_NE(r.out.find("max_displacement_m"), std::string::npos);
}

TEST(Cli, EveryCommandHasGeneratedHelp) {
    for (const char* args : {"--help", "-h", "help"}) {
        const Result r = run(args);
        EXPECT_EQ(r.status, 0) << args << ": " << r.out;
        for (const char* cmd : {"demo", "simulate", "validate", "experiment", "snapshot", "study", "hardcases", "replay",
                                "trials", "device", "bench"})
            EXPECT_NE(r.out.find(cmd), std::string::npos) << cmd << " in " << args << ": " << r.out;
    }
    const std::pair<const char*, const char*> cases[] = {
        {"simulate --help", "--trajectory"},        {"validate --help", "--scene"},
        {"experiment --help", "--out"},             {"experiment paper --help", "summary.json"},
        {"snapshot --help", "--max-differing-share"}, {"study --help", "--rounds"},
        {"device list --help", "--timeout-ms"},     {"hardcases --help", "--filter"},
        {"demo --help", "forces.png"},             {"replay --help", "max_force_diff_N"},
        {"trials plan --help", "--participant-index"}, {"simulate --help", "--record"},
        {"bench --help", "target_ratio"}};
    for (const auto& [args, option] : cases) {
        const Result r = run(args);
        EXPECT_EQ(r.status, 0) << args << ": " << r.out;
        EXPECT_NE(r.out.find(option), std::string::npos) << args << ": " << r.out;
    }
}

// The benchmark report: one JSON object with every headline case, its path and its
// figures; every call timed (rounds x calls), the median never above the p99, the ratio the
// targeted figure over the target. (Its timings themselves are not asserted: noisy.)
TEST(Cli, BenchReportsEveryHeadlineCaseInOneJsonObject) {
    const Split r = run_split("bench --quick --rounds 2 --json");
    ASSERT_EQ(r.status, 0) << r.out << r.err;
    const json j = stdout_object(r);
    EXPECT_EQ(j.at("simd"), simd_path_name(default_simd_path()));
    EXPECT_EQ(j.at("widest_simd"), simd_path_name(widest_simd_path()));
    EXPECT_EQ(j.at("rounds"), 2);
    // the physics cases once per supported path, narrowest first; the haptic ones once
    std::vector<std::string> paths;
    for (SimdPath p : kSimdPaths)
        if (simd_path_supported(p)) paths.push_back(simd_path_name(p));
    ASSERT_GE(paths.size(), 1u);
    std::vector<std::string> want_names;
    std::vector<std::string> want_paths;
    for (const char* c : {"bunny_step", "particles_10000"})
        for (const std::string& p : paths) {
            want_names.push_back(c);
            want_paths.push_back(p);
        }
    for (const char* c : {"full_bunny_step", "big_scene", "tick_full_bunny", "tick_ear_full_bunny", "tool16_tick_full_bunny",
                          "fixed_work_7us", "proxy_full_bunny", "refit_full_bunny"}) {
        want_names.push_back(c);
        want_paths.push_back("default");
    }
    std::vector<std::string> names, got_paths;
    std::map<std::string, double> sse2_median;
    for (const json& e : j.at("results"))
        if (e.at("path") == "sse2") sse2_median[e.at("case")] = e.at("median_us");
    for (const json& e : j.at("results")) {
        names.push_back(e.at("case"));
        got_paths.push_back(e.at("path"));
        if (e.at("path") == "default") {
            EXPECT_FALSE(e.contains("speedup_vs_sse2"));
        } else if (sse2_median.count(e.at("case")) == 0) {  // no sse2 path (not x86-64)
            EXPECT_FALSE(e.contains("speedup_vs_sse2"));
        } else {  // the speed-up is the sse2 median over this one, of the same case
            EXPECT_NEAR(e.at("speedup_vs_sse2").get<double>(), sse2_median.at(e.at("case")) / e.at("median_us").get<double>(),
                        1e-9);
        }
        const double median = e.at("median_us"), p99 = e.at("p99_us");
        EXPECT_GT(median, 0.0);
        EXPECT_LE(median, p99);
        EXPECT_GE(e.at("samples").get<long>(), 2);
        EXPECT_EQ(e.at("samples").get<long>() % 2, 0) << "rounds x calls";
        if (e.at("case") == "proxy_full_bunny" || e.at("case") == "fixed_work_7us") {  // shown beside the tick, with no target of its own
            EXPECT_FALSE(e.contains("target_us") || e.contains("target_on") || e.contains("target_ratio"));
            continue;
        }
        const double target = e.at("target_us");
        EXPECT_GT(target, 0.0);
        const double on = e.at("target_on") == "p99" ? p99 : median;
        EXPECT_NEAR(e.at("target_ratio").get<double>(), on / target, 1e-9 * on / target);
    }
    EXPECT_EQ(names, want_names);
    EXPECT_EQ(got_paths, want_paths);
}

// OPH_SIMD: a name this CPU cannot run, or no path at all, stops the program with the
// variable and its value named, before anything is measured under the wrong name.
TEST(Cli, AnUnrunnableOrUnknownSimdPathIsRefusedAtStart) {
    const Split bad = run_split("hardcases --help", "OPH_SIMD=avx1024");
    EXPECT_EQ(bad.status, 2);
    EXPECT_NE(bad.err.find("OPH_SIMD = 'avx1024': not a path"), std::string::npos) << bad.err;
    const Split scalar = run_split("hardcases --help", "OPH_SIMD=scalar");
    EXPECT_EQ(scalar.status, 0) << scalar.err;
    if (!simd_path_supported(SimdPath::Avx512)) {
        const Split wide = run_split("hardcases --help", "OPH_SIMD=avx512");
        EXPECT_EQ(wide.status, 2);
        EXPECT_NE(wide.err.find("cannot run it (supported: scalar, sse2"), std::string::npos) << wide.err;
    }
    EXPECT_EQ(simd_env_problem_of("avx512").empty(), simd_path_supported(SimdPath::Avx512));
    EXPECT_NE(simd_env_problem_of("AVX2").find("not a path"), std::string::npos) << "names are lower case";
    EXPECT_TRUE(simd_env_problem_of(nullptr).empty());
    EXPECT_TRUE(simd_env_problem_of("").empty());
}

TEST(Cli, HardcasesPrintsItsRowsAsOneJsonObject) {
    const Split r = run_split("hardcases --json --filter NaN");
    ASSERT_EQ(r.status, 0) << r.out << r.err;
    const json j = stdout_object(r);
    ASSERT_TRUE(j.at("rows").is_array());
    EXPECT_GE(j.at("rows").size(), 4u);
    for (const json& row : j.at("rows")) {
        for (const char* key : {"case", "invariant", "worst", "unit", "limit", "sense", "limit_why", "worst_in", "pass"})
            EXPECT_TRUE(row.contains(key)) << key << " in " << row.dump();
        EXPECT_NE(row.at("case").get<std::string>().find("NaN"), std::string::npos);
        EXPECT_TRUE(row.at("pass").get<bool>());
    }
    EXPECT_TRUE(j.at("all_pass").get<bool>());
    const Result table = run("hardcases --filter \"invalid input\"");
    EXPECT_EQ(table.status, 0) << table.out;
    EXPECT_NE(table.out.find("| case | invariant | worst measured | limit | pass |"), std::string::npos) << table.out;
    EXPECT_NE(table.out.find("refused with a clear error"), std::string::npos) << table.out;
}

TEST(Cli, SimulateWithAPressRunsTheHapticLoop) {
    const Split r = run_split("simulate --scene paper-box --trajectory press --coupling constraint --json");
    ASSERT_EQ(r.status, 0) << r.out << r.err;
    const json j = stdout_object(r);
    for (const char* key : {"haptic_tick_p50_us", "haptic_tick_p99_us", "max_force_N", "max_penetration_m", "pop_through"})
        EXPECT_TRUE(j.contains(key)) << key << " in " << j.dump();
    EXPECT_EQ(j.at("pop_through"), 0);
    // 5 mm into a 2 cm box with k_f = 300 N/m: a real, bounded force
    EXPECT_GT(j.at("max_force_N").get<double>(), 0.1);
    EXPECT_LT(j.at("max_force_N").get<double>(), 1.5);
    EXPECT_EQ(j.at("coupling"), "constraint");
    EXPECT_LE(j.at("haptic_tick_p50_us").get<double>(), j.at("haptic_tick_p99_us").get<double>());
    EXPECT_EQ(j.at("finite"), true);
    const Result bad = run("simulate --scene paper-box --trajectory press --coupling springy");
    EXPECT_EQ(bad.status, 2);
    EXPECT_NE(bad.out.find("--coupling = 'springy'"), std::string::npos) << bad.out;
    EXPECT_NE(bad.out.find("expected force, constraint or xpbd"), std::string::npos) << bad.out;
}

// A trajectory file whose reading jumps 5 cm into the paper box for 10 ms mid-press: the
// tick refuses each jump until a hand at 10 m/s could have made it (about 6 ms each way), so
// exactly 10 readings are held, and the run stays finite.
TEST(Cli, ImpossibleDeviceJumpsAreRefusedAndCounted) {
    const std::string csv = testing::TempDir() + "oph_jump_" + std::to_string(::getpid()) + ".csv";
    {
        std::ofstream f(csv);
        f << "time_s,x_m,y_m,z_m\n";
        for (int k = 0; k <= 2000; ++k) {
            const double t = 1e-3 * k;
            double y = 0.03 - 0.008 * std::min(t, 1.0);  // from 1 cm above to 2 mm into the 2 cm top
            if (k >= 1500 && k < 1510) y = 0.02 - 0.05;
            f << t << ",0," << y << ",0\n";
        }
    }
    const Split r = run_split("simulate --scene paper-box --trajectory " + csv + " --coupling constraint --json");
    std::remove(csv.c_str());
    ASSERT_EQ(r.status, 0) << r.out << r.err;
    const json j = stdout_object(r);
    EXPECT_EQ(j.at("rejected_readings"), 10);
    EXPECT_EQ(j.at("finite"), true);
    const Split plain = run_split("simulate --scene paper-box --trajectory press --coupling constraint --json");
    EXPECT_EQ(stdout_object(plain).at("rejected_readings"), 0);
}

// The real-time run prints its loops' figures too: with --json they go to stderr, and stdout
// holds the one object.
TEST(Cli, SimulateRealtimeJsonIsOneObject) {
    const Split r = run_split("simulate --scene paper-box --trajectory press --realtime --json");
    ASSERT_EQ(r.status, 0) << r.out << r.err;
    const json j = stdout_object(r);
    EXPECT_EQ(j.at("scene"), "paper-box");
    EXPECT_GT(j.at("haptic_ticks").get<long>(), 1000);
    EXPECT_GT(j.at("physics_steps").get<long>(), 10);
    EXPECT_TRUE(j.at("realtime_granted").is_boolean());
    for (const char* key : {"haptic_period_mean_us", "haptic_period_p50_us", "haptic_period_p99_us",
                            "haptic_period_max_us", "haptic_tick_p50_us", "haptic_tick_p99_us", "max_force_N"})
        EXPECT_TRUE(j.at(key).is_number()) << key << " in " << j.dump();
    EXPECT_LE(j.at("haptic_period_p50_us").get<double>(), j.at("haptic_period_max_us").get<double>());
    EXPECT_TRUE(j.at("overruns").is_number_unsigned());
    EXPECT_EQ(j.at("coupling"), "constraint");
    EXPECT_NE(r.err.find("real time: "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("haptic loop: "), std::string::npos) << r.err;
}

// The simulated SPIDAR-G6 adds its line for people (stderr) and its fields (the object).
TEST(Cli, SimulateSpidarSimJsonIsOneObject) {
    const Split r = run_split("simulate --scene paper-box --device spidar-sim --trajectory press --steps 20 --json");
    ASSERT_EQ(r.status, 0) << r.out << r.err;
    const json j = stdout_object(r);
    EXPECT_EQ(j.at("spidar_frame"), "X5");
    EXPECT_EQ(j.at("spidar_needs_calibration"), false);
    EXPECT_TRUE(j.at("spidar_infeasible_ticks").is_number_unsigned());
    EXPECT_NE(r.err.find("SPIDAR-G6 X5"), std::string::npos) << r.err;
}

// A scene name with a quote and a backslash: the library escapes them, the output parses and
// gives the name back.
TEST(Cli, SceneNamesAreEscaped) {
    const std::string file =
        scene_copy("paper-box", (fs::temp_directory_path() / ("oph_test_quoted_" + std::to_string(::getpid()) + ".toml")).string(),
                   "", "\"a\\\"b\\\\c\"");
    const Split r = run_split("simulate --scene " + file + " --steps 3 --json");
    fs::remove(file);
    ASSERT_EQ(r.status, 0) << r.out << r.err;
    const json j = stdout_object(r);
    EXPECT_EQ(j.at("scene"), "a\"b\\c");
    EXPECT_NE(r.out.find(R"("scene":"a\"b\\c")"), std::string::npos) << r.out;
}

// A figure that is not finite is null, and the object still parses: gravity of 1e308 m/s^2
// moves the box so far in one step that its largest displacement from rest overflows.
TEST(Cli, ANonFiniteFigureIsNull) {
    const std::string file = scene_copy(
        "paper-box", (fs::temp_directory_path() / ("oph_test_overflow_" + std::to_string(::getpid()) + ".toml")).string(),
        "\n[effects.gravity]\nacceleration_mps2 = [0.0, -1e308, 0.0]\n");
    const Split r = run_split("simulate --scene " + file + " --steps 1 --json");
    fs::remove(file);
    const json j = stdout_object(r);
    ASSERT_TRUE(j.contains("max_displacement_m")) << r.out << r.err;
    EXPECT_TRUE(j.at("max_displacement_m").is_null()) << r.out;
    EXPECT_NE(r.out.find("\"max_displacement_m\":null"), std::string::npos) << r.out;
    EXPECT_TRUE(j.at("deform_us").is_number()) << r.out;
    EXPECT_EQ(r.status, j.at("finite").get<bool>() ? 0 : 1) << r.err;
    EXPECT_NE(r.err.find("max displacement from rest over the run inf m"), std::string::npos) << r.err;
}

TEST(CliJson, NonFiniteNumbersAreNull) {
    using oph::cli::json_number;
    EXPECT_TRUE(json_number(std::numeric_limits<double>::quiet_NaN()).is_null());
    EXPECT_TRUE(json_number(std::numeric_limits<double>::infinity()).is_null());
    EXPECT_TRUE(json_number(-std::numeric_limits<double>::infinity()).is_null());
    EXPECT_EQ(json_number(1.5), 1.5);
    EXPECT_EQ(json_number(-0.0).get<double>(), 0.0);
    EXPECT_EQ(json_number(1e-300).get<double>(), 1e-300);
    oph::cli::Json j;
    j["nan"] = json_number(std::nan(""));
    j["x"] = json_number(0.25);
    j["name"] = "a\"b\\c\n";
    const std::string text = oph::cli::json_text(j);
    EXPECT_EQ(text, R"({"nan":null,"x":0.25,"name":"a\"b\\c\n"})");
    EXPECT_EQ(json::parse(text).at("name"), "a\"b\\c\n");
    // bytes that are not UTF-8 do not make the output fail: they become U+FFFD
    oph::cli::Json bad;
    bad["scene"] = std::string("caf\xe9");
    EXPECT_NO_THROW({
        const json parsed = json::parse(oph::cli::json_text(bad));
        EXPECT_TRUE(parsed.contains("scene"));
    });
}

// The paper's evaluation writes summary.json as one object a strict parser reads: three
// identification rows for the published k_f, and both couplings of tests 1 and 2.
// A tool that cannot be read is a usage error naming --tool, before the sensitivity study runs.
TEST(Cli, ExperimentPaperRefusesABadToolFirst) {
    const fs::path dir = fs::temp_directory_path() / ("oph_test_experiment_tool_" + std::to_string(::getpid()));
    const Result r = run("experiment paper --tool /nonexistent/stylus.toml --out " + dir.string());
    EXPECT_EQ(r.status, 2) << r.out;
    EXPECT_NE(r.out.find("--tool"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("stylus.toml"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("sensitivity:"), std::string::npos) << "the sensitivity study ran first: " << r.out;
    EXPECT_EQ(r.out.find("identification on"), std::string::npos) << "nothing ran: " << r.out;
    fs::remove_all(dir);
}

TEST(Cli, ExperimentPaperWritesOneJsonObject) {
    const fs::path dir = fs::temp_directory_path() / ("oph_test_experiment_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    // the sensitivity study cut to one row (the full one takes a minute)
    const Result r = run("experiment paper --mass-scales 190 --steps 0.01 --out " + dir.string());
    ASSERT_EQ(r.status, 0) << r.out;
    std::ifstream in(dir / "summary.json");
    json j;
    ASSERT_NO_THROW(j = json::parse(in)) << "summary.json does not parse";
    fs::remove_all(dir);
    ASSERT_TRUE(j.is_object());
    ASSERT_EQ(j.at("identification").size(), 3u);
    const double kf[3] = {100.0, 200.0, 300.0}, kc[3] = {0.075, 0.15, 0.225};
    for (int k = 0; k < 3; ++k) {
        const json& id = j.at("identification")[static_cast<std::size_t>(k)];
        EXPECT_EQ(id.at("k_f"), kf[k]);
        EXPECT_EQ(id.at("paper_k_c"), kc[k]);
        EXPECT_TRUE(id.at("converged").is_boolean());
        EXPECT_TRUE(id.at("saturated").is_boolean());
        // the note says what the flags say, and nothing they do not
        const std::string note = id.at("note");
        EXPECT_EQ(note.rfind("matched", 0) == 0, id.at("matched").get<bool>()) << note;
        EXPECT_EQ(note.find("saturated") != std::string::npos, id.at("saturated").get<bool>()) << note;
        EXPECT_EQ(note.find("not converged") != std::string::npos, !id.at("converged").get<bool>()) << note;
        for (const char* key : {"k_c", "k_c_per_iteration", "h_f_m", "h_c_m", "force_static_N", "h_f_dynamic_m", "object_stiffness_N_per_m",
                                "paper_implied_stiffness_N_per_m"})
            EXPECT_TRUE(id.at(key).is_number() || id.at(key).is_null()) << key << ": " << id.dump();
    }
    const json& runs = j.at("runs");
    ASSERT_EQ(runs.size(), 12u);
    int test1 = 0, force = 0;
    for (const json& run : runs) {
        test1 += run.at("test") == "test1";
        force += run.at("coupling") == "force";
        EXPECT_TRUE(run.at("coupling") == "force" || run.at("coupling") == "constraint") << run.dump();
        EXPECT_TRUE(run.at("pop_through").is_number_integer()) << run.dump();
        for (const char* key : {"k_f", "k_c", "stiffness", "p2p_force_N", "zeta", "passivity_J", "max_penetration_m"})
            EXPECT_TRUE(run.at(key).is_number() || run.at(key).is_null()) << key << ": " << run.dump();
        EXPECT_EQ(run.at("max_torque_Nm"), 0.0) << "the sphere feels no torque";
    }
    EXPECT_EQ(test1, 6);
    EXPECT_EQ(force, 6);
    EXPECT_EQ(runs.back().at("test"), "test2");
    EXPECT_EQ(runs.back().at("k_f"), 300.0);
    // a diverged run quotes no p2p force; every other one does
    for (const json& run : runs) {
        const std::string state = run.at("state");
        EXPECT_TRUE(state == "stable" || state == "chatter" || state == "diverged") << run.dump();
        EXPECT_EQ(run.at("p2p_force_N").is_null(), state == "diverged") << run.dump();
    }
    EXPECT_EQ(j.at("scene"), "paper-box-calibrated");
    for (const char* key : {"identification", "test1_force_grows", "test1_constraint_steady", "test2_force_grows",
                            "test2_constraint_steady", "all"})
        EXPECT_TRUE(j.at("reproduced").at(key).is_boolean()) << key;
    // the sensitivity rows: s = 190 at 10 ms, three values per k_f
    ASSERT_EQ(j.at("sensitivity").size(), 1u);
    const json& row = j.at("sensitivity")[0];
    EXPECT_EQ(row.at("mass_scale"), 190.0);
    EXPECT_EQ(row.at("dt_s"), 0.01);
    EXPECT_GT(row.at("K_N_per_m").get<double>(), 100.0);
    EXPECT_LT(row.at("loop_gain").get<double>(), 1.0);
    for (const char* key : {"k_c", "k_c_predicted", "force_p2p_N", "force_state"}) EXPECT_EQ(row.at(key).size(), 3u) << key;
    for (const json& s : row.at("force_state")) EXPECT_EQ(s, "stable");
}

TEST(Cli, ValidateNamesTheProblem) {
    Result r = run("validate --scene paper-box");
    EXPECT_EQ(r.status, 0) << r.out;
    EXPECT_NE(r.out.find("25 particles, 98 vertices"), std::string::npos) << r.out;
    r = run("validate --scene /nonexistent/x.toml");
    EXPECT_EQ(r.status, 1);
    EXPECT_NE(r.out.find("/nonexistent/x.toml: scene file not found"), std::string::npos) << r.out;
    r = run("validate");
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.out.find("--scene is required"), std::string::npos) << r.out;
}

TEST(Cli, MissingAssetDirectoryIsReported) {
    const Result r = run("simulate --scene paper-box --steps 1 2>&1 </dev/null; OPH_ASSET_DIR=/nonexistent " +
                         std::string(OPH_CLI_PATH) + " simulate --scene paper-box --steps 1");
    EXPECT_NE(r.out.find("no scenes in /nonexistent/scenes"), std::string::npos) << r.out;
}

}  // namespace
