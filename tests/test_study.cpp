// The accuracy study (app/study): error falls as n_s and substeps rise, the reference is
// converged in its step, and the CSV holds every configuration the study claims.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sys/wait.h>
#include <tuple>

#include "app/study/report.hpp"
#include "app/study/sweep.hpp"
#include "tests/cli_runner.hpp"

namespace oph::study {
namespace {

// The reference scenario of these tests: the paper-box press with the haptic constraint,
// its reference as the full study makes it: 128 substeps, Richardson-extrapolated from n_s
// 64 and 128.
constexpr int kRefIterations = 64;
constexpr int kRefSubsteps = 128;

Config box(int iterations, int substeps) {
    return Config{"paper-box-press", CouplingDesc::Kind::HapticConstraint, iterations, substeps, 25};
}

const Trace& box_reference() {
    static const Trace t = reference_trace(box(kRefIterations, kRefSubsteps), kRefIterations, kRefSubsteps);
    return t;
}

Row box_row(int iterations, int substeps) {
    const Config c = box(iterations, substeps);
    return compare(c, run_config(find_scenario(c.scenario), c), box_reference());
}

TEST(StudyTrend, ErrorFallsAsIterationsAndSubstepsRise) {
    // n_s 1 -> 64 at one substep: each step no worse than the last (5 % tolerance for the
    // plateau where substeps limit), and 64 iterations at least 3x better than one
    std::vector<Row> its;
    for (int n : {1, 4, 16, 64}) its.push_back(box_row(n, 1));
    for (std::size_t k = 1; k < its.size(); ++k) {
        EXPECT_LT(its[k].vertex_rms_mm, 1.05 * its[k - 1].vertex_rms_mm) << "n_s " << its[k].config.iterations;
        EXPECT_LT(its[k].force_err_N, 1.05 * its[k - 1].force_err_N) << "n_s " << its[k].config.iterations;
    }
    EXPECT_LT(its.back().vertex_rms_mm, its.front().vertex_rms_mm / 3.0);
    EXPECT_LT(its.back().force_err_N, its.front().force_err_N / 3.0);
    // substeps 1 -> 16 at n_s 16: the same, at least 2x better over the range
    std::vector<Row> subs;
    for (int s : {1, 4, 16}) subs.push_back(box_row(16, s));
    for (std::size_t k = 1; k < subs.size(); ++k) {
        EXPECT_LT(subs[k].vertex_rms_mm, 1.05 * subs[k - 1].vertex_rms_mm) << "substeps " << subs[k].config.substeps;
        EXPECT_LT(subs[k].force_err_N, 1.05 * subs[k - 1].force_err_N) << "substeps " << subs[k].config.substeps;
    }
    EXPECT_LT(subs.back().vertex_rms_mm, subs.front().vertex_rms_mm / 2.0);
    // every error is a real difference (no configuration equals the reference)
    for (const Row& r : its) EXPECT_GT(r.vertex_rms_mm, 0.0);
}

TEST(StudyReference, HalvingItsStepChangesItByUnderOnePercentOfTheSmallestError) {
    const Trace half = reference_trace(box(kRefIterations, 2 * kRefSubsteps), kRefIterations, 2 * kRefSubsteps);
    const Row change = compare(box(kRefIterations, 2 * kRefSubsteps), half, box_reference());
    // the smallest errors the study reports on this scenario: the finest settings swept
    double smallest_rms = 1e300, smallest_max = 1e300, smallest_force = 1e300;
    for (const auto& [n, s] : std::vector<std::pair<int, int>>{{64, 16}, {16, 16}, {64, 4}}) {
        const Row r = box_row(n, s);
        smallest_rms = std::min(smallest_rms, r.vertex_rms_mm);
        smallest_max = std::min(smallest_max, r.vertex_max_mm);
        smallest_force = std::min(smallest_force, r.force_err_N);
    }
    EXPECT_GT(smallest_rms, 0.0);
    EXPECT_LT(change.vertex_rms_mm, 0.01 * smallest_rms);
    EXPECT_LT(change.vertex_max_mm, 0.01 * smallest_max);
    EXPECT_LT(change.force_err_N, 0.01 * smallest_force);
}

SweepSpec tiny_spec() {
    SweepSpec s;
    s.scenarios = {"paper-box-press", "bunny-poke"};
    s.iterations = {1, 3};
    s.substeps = {1, 2};
    s.couplings = {CouplingDesc::Kind::Xpbd, CouplingDesc::Kind::HapticConstraint};
    s.particle_counts = 2;          // bunny 80 (both couplings) and 40 (constraint only)
    s.reference_iterations = 4;
    s.reference_substeps_divisor = 64;  // 2 substeps: the test is about the file, not accuracy
    s.timing_rounds = 2;
    return s;
}

TEST(StudyCsv, HoldsEveryConfigurationItClaims) {
    const SweepSpec spec = tiny_spec();
    int calls = 0, last_total = 0;
    const StudyResult r = run_study(spec, [&](int done, int total, const std::string&) {
        ++calls;
        EXPECT_EQ(done, calls);
        last_total = total;
    });
    // configurations: box 2 couplings x 4 settings, bunny 80: 2 x 4, bunny 40: 1 x 4
    ASSERT_EQ(r.rows.size(), 20u);
    ASSERT_EQ(r.references.size(), 5u);
    EXPECT_EQ(calls, last_total);
    EXPECT_EQ(last_total, 5 + 20 * 2);

    const std::filesystem::path dir = std::filesystem::temp_directory_path() / "oph_test_study_csv";
    std::filesystem::create_directories(dir);
    write_csv(r, (dir / "study.csv").string());
    write_markdown(r, "test", (dir / "study.md").string());
    const std::vector<Row> back = read_csv((dir / "study.csv").string());
    ASSERT_EQ(back.size(), r.rows.size());
    using Key = std::tuple<std::string, int, int, int, int>;
    std::set<Key> want, got;
    for (const Config& c : configurations(spec))
        want.insert({c.scenario, static_cast<int>(c.coupling), c.iterations, c.substeps, c.particles});
    for (const Row& row : back) {
        const Config& c = row.config;
        got.insert({c.scenario, static_cast<int>(c.coupling), c.iterations, c.substeps, c.particles});
        EXPECT_GT(row.time_us, 0.0);
        EXPECT_LE(row.time_min_us, row.time_us);
        EXPECT_TRUE(std::isfinite(row.vertex_rms_mm) && row.vertex_rms_mm >= 0.0);
        EXPECT_GE(row.vertex_max_mm, row.vertex_rms_mm);
        EXPECT_TRUE(std::isfinite(row.force_err_N));
        EXPECT_GT(row.residual_m, 0.0);  // pressed: the shape is deformed
    }
    EXPECT_EQ(got, want);
    EXPECT_EQ(got.size(), back.size());  // no duplicates
    // the placed counts are the asked ones, and study.md claims the same number of rows
    EXPECT_EQ(got.count({"bunny-poke", static_cast<int>(CouplingDesc::Kind::HapticConstraint), 3, 2, 40}), 1u);
    std::ifstream md(dir / "study.md");
    const std::string text((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
    std::smatch m;
    ASSERT_TRUE(std::regex_search(text, m, std::regex("\\((\\d+) configurations, (\\d+) references")));
    EXPECT_EQ(std::stoul(m[1]), back.size());
    EXPECT_EQ(std::stoul(m[2]), r.references.size());
    std::filesystem::remove_all(dir);
}

TEST(StudyCsv, MalformedFilesAreNamed) {
    const std::filesystem::path p = std::filesystem::temp_directory_path() / "oph_test_study_bad.csv";
    {
        std::ofstream f(p);
        f << csv_header() << "\n";
        f << "paper-box-press,constraint,4,2,25,8,10,9,0.1,0.2,0.01,1e-5,1e-6,0\n";
        f << "paper-box-press,constraint,4,2,25,8,10,9,abc,0.2,0.01,1e-5,1e-6,0\n";
    }
    try {
        read_csv(p.string());
        FAIL() << "no throw";
    } catch (const std::runtime_error& e) {
        const std::string w = e.what();
        EXPECT_NE(w.find(":3:"), std::string::npos) << w;
        EXPECT_NE(w.find("vertex_rms_mm = 'abc'"), std::string::npos) << w;
    }
    {
        std::ofstream f(p);
        f << csv_header() << "\n";
        f << "paper-box-press,constraint,4,2,25,9,10,9,0.1,0.2,0.01,1e-5,1e-6,0\n";  // 4 x 2 != 9
    }
    EXPECT_THROW(read_csv(p.string()), std::runtime_error);
    std::filesystem::remove(p);
}

TEST(StudySpec, BadSpecsAreNamed) {
    SweepSpec s = tiny_spec();
    s.iterations = {1, 0};
    EXPECT_NE(spec_problem(s).find("iterations = 0"), std::string::npos) << spec_problem(s);
    s = tiny_spec();
    s.scenarios = {"bunny-pokes"};
    EXPECT_NE(spec_problem(s).find("bunny-pokes"), std::string::npos) << spec_problem(s);
    EXPECT_THROW(run_study(s), std::invalid_argument);
    EXPECT_EQ(spec_problem(full_spec()), "");
    EXPECT_EQ(spec_problem(quick_spec()), "");
}

int cli(const std::string& args, std::string& out) {
    test::CliResult r = test::run_cli(args);
    out += r.out;
    return r.status;
}

TEST(StudyCli, UsageErrorsNameTheOption) {
    std::string out;
    EXPECT_EQ(cli("study --scene bunny", out), 2);
    EXPECT_NE(out.find("--out DIR is required"), std::string::npos) << out;
    out.clear();
    EXPECT_EQ(cli("study --out /tmp/oph_never --scene teapot", out), 2);
    EXPECT_NE(out.find("teapot"), std::string::npos) << out;
    EXPECT_NE(out.find("bunny-poke"), std::string::npos) << out;
    out.clear();
    EXPECT_EQ(cli("study --out /tmp/oph_never --rounds 0", out), 2);
    EXPECT_NE(out.find("--rounds"), std::string::npos) << out;
    EXPECT_FALSE(std::filesystem::exists("/tmp/oph_never"));
}

}  // namespace
}  // namespace oph::study
