// The accuracy study (app/study): error falls as n_s and substeps rise, the reference is
// converged in its step, and the CSV holds every configuration the study claims.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <sys/wait.h>
#include <tuple>

#include "app/report/png.hpp"
#include "app/study/report.hpp"
#include "app/study/sweep.hpp"
#include "tests/support/cli_runner.hpp"

namespace oph::study {
namespace {

// The reference scenario of the trend test: the paper-box press with the haptic
// constraint, its reference built as the study builds one (n_s extrapolated from 32 and 64,
// at 16, 32 and 64 substeps, extrapolated in the step) at half the full study's cost.
constexpr int kRefIterations = 32;
constexpr int kRefSubsteps = 64;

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

// The issue's rule, "halving the reference's step changes it by less than 1 % of the
// smallest reported error", at settings cheaper than the study's (the same construction:
// n_s extrapolated from n and 2n at S/4, S/2, S substeps, then in the step, here n = 8),
// against the smallest errors a sweep up to 8 iterations and 4 substeps reports with that
// reference, on the box with every coupling and on the bar. Not on the bunny: its proxy
// keeps a 0.01 mm skin and hands the contact between faces, and its answer moves by about
// 0.005 mm at every halving of the step from 64 substeps on (measured: 0.0064, 0.0066 mm),
// so no substep count converges it to 1 % of its smallest errors (0.02-0.03 mm); study.md
// lists each reference's last level change and whether it converged in the step.
struct RefCase {
    const char* scenario;
    CouplingDesc::Kind coupling;
    int substeps;  ///< S
};
constexpr int kCheapRefIterations = 8;
constexpr int kCheapMaxIterations = 8;
constexpr int kCheapMaxSubsteps = 4;

TEST(StudyReference, HalvingItsStepChangesItByUnderOnePercentOfTheSmallestError) {
    const std::vector<RefCase> cases{{"paper-box-press", CouplingDesc::Kind::ForceBased, 128},
                                     {"paper-box-press", CouplingDesc::Kind::HapticConstraint, 128},
                                     {"paper-box-press", CouplingDesc::Kind::Xpbd, 128},
                                     {"bar-sag", CouplingDesc::Kind::None, 64}};
    for (const RefCase& rc : cases) {
        SCOPED_TRACE(std::string(rc.scenario) + " " + to_string(rc.coupling));
        const Scenario& sc = find_scenario(rc.scenario);
        const Config c{rc.scenario, rc.coupling, kCheapRefIterations, rc.substeps, sc.particles.front()};
        ReferenceStats st;
        const Trace ref = reference_trace(c, kCheapRefIterations, rc.substeps, nullptr, &st);
        const Trace half = reference_trace(c, kCheapRefIterations, 2 * rc.substeps);
        const Row change = compare(c, half, ref);
        double smallest_rms = 1e300, smallest_max = 1e300, smallest_force = 1e300;
        for (const auto& [n, s] : std::vector<std::pair<int, int>>{
                 {kCheapMaxIterations, kCheapMaxSubsteps}, {kCheapMaxIterations / 2, kCheapMaxSubsteps},
                 {kCheapMaxIterations, kCheapMaxSubsteps / 2}}) {
            Config k = c;
            k.iterations = n;
            k.substeps = s;
            const Row r = compare(k, run_config(sc, k), ref);
            smallest_rms = std::min(smallest_rms, r.vertex_rms_mm);
            smallest_max = std::min(smallest_max, r.vertex_max_mm);
            smallest_force = std::min(smallest_force, r.force_err_N);
        }
        std::printf("%s %s: order %.2f, halving changes rms %.3g max %.3g force %.3g; smallest %.3g %.3g %.3g\n",
                    rc.scenario, to_string(rc.coupling), st.order_h, change.vertex_rms_mm, change.vertex_max_mm,
                    change.force_err_N, smallest_rms, smallest_max, smallest_force);
        // halving does change the reference (one that ignored its substeps would not) ...
        EXPECT_GT(change.vertex_rms_mm, 1e-9);
        if (sc.coupled()) {
            EXPECT_GT(change.force_err_N, 1e-12);
        }
        EXPECT_TRUE(st.converged_in_step) << "order " << st.order_h;
        EXPECT_GT(st.step_correction_mm, 0.0);
        // ... by under 1 % of the smallest reported error
        EXPECT_LT(change.vertex_rms_mm, 0.01 * smallest_rms);
        EXPECT_LT(change.vertex_max_mm, 0.01 * smallest_max);
        if (sc.coupled()) {
            EXPECT_LT(change.force_err_N, 0.01 * smallest_force);
        }
    }
}

TEST(StudyReference, RefusesSubstepsThatAreNotAMultipleOfFour) {
    EXPECT_THROW(reference_trace(box(4, 6), 4, 6), std::invalid_argument);
    EXPECT_THROW(reference_trace(box(4, 2), 4, 2), std::invalid_argument);
}

TEST(StudyCompare, FlagsARunFurtherFromTheReferenceThanTheObjectIsLarge) {
    // reference: the corners of a 0.1 m cube (diagonal 173.2 mm), two window steps
    Trace ref;
    std::vector<Vec3> cube;
    for (int i = 0; i < 8; ++i) cube.push_back(0.1 * Vec3(i & 1, (i >> 1) & 1, (i >> 2) & 1));
    ref.surfaces = {cube, cube};
    ref.forces_N = {Vec3(0, 1, 0), Vec3(0, 1, 0)};
    ref.particles = 8;
    Trace near = ref, far = ref;
    for (auto& s : near.surfaces)
        for (Vec3& p : s) p.y() -= 0.150;  // 150 mm: under the diagonal
    far.surfaces[1][3].y() -= 0.180;       // one vertex 180 mm off: over it
    const Config c{"paper-box-press", CouplingDesc::Kind::ForceBased, 1, 1, 8};
    const Row rn = compare(c, near, ref), rf = compare(c, far, ref);
    EXPECT_NEAR(rn.vertex_rms_mm, 150.0, 1e-9);
    EXPECT_FALSE(rn.diverged);
    EXPECT_NEAR(rf.vertex_max_mm, 180.0, 1e-9);
    EXPECT_NEAR(rf.vertex_rms_mm, 180.0 / 4.0, 1e-9);  // one of 16 vertex-steps: sqrt(180² / 16)
    EXPECT_TRUE(rf.diverged);
    far.surfaces[0][0].x() = std::nan("");
    EXPECT_TRUE(compare(c, far, ref).diverged);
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

// The tiny study, run once for the tests that read its outputs; `what` of every progress
// call, in order.
struct TinyRun {
    StudyResult result;
    std::vector<std::string> progress;
    int last_total = 0;
};
const TinyRun& tiny_run() {
    static const TinyRun run = [] {
        TinyRun t;
        t.result = run_study(tiny_spec(), [&](int done, int total, const std::string& what) {
            EXPECT_EQ(done, static_cast<int>(t.progress.size()) + 1);
            t.progress.push_back(what);
            t.last_total = total;
        });
        return t;
    }();
    return run;
}

// The tool scenario (issue 17): the paper box pressed by the built-in capsule records the
// torque the user feels at every window step; the sphere's press feels none. A run compared
// with itself has no torque error; a coarser one has some, and its errors fall with substeps
// (the converged reference is the finest run here).
TEST(StudyScenario, TheCapsulePressRecordsTheTorqueAndItsErrorFallsWithSubsteps) {
    EXPECT_EQ(find_scenario("paper-box-capsule").tool, "capsule");
    EXPECT_EQ(find_scenario("paper-box-press").tool, "sphere");
    const auto run = [](const char* scenario, int substeps) {
        const Config c{scenario, CouplingDesc::Kind::HapticConstraint, 4, substeps, 0};
        return run_config(find_scenario(scenario), c);
    };
    const Trace fine = run("paper-box-capsule", 16), coarse = run("paper-box-capsule", 1), mid = run("paper-box-capsule", 4);
    ASSERT_FALSE(fine.torques_Nm.empty());
    EXPECT_EQ(fine.torques_Nm.size(), fine.forces_N.size());
    double largest = 0.0;
    for (const Vec3& t : fine.torques_Nm) largest = std::max(largest, t.norm());
    EXPECT_GT(largest, 1e-5) << "the unsymmetric box tips the capsule: a torque is felt (N m)";
    EXPECT_LT(largest, 0.2) << "inside the clamp";
    for (const Vec3& t : run("paper-box-press", 1).torques_Nm) EXPECT_EQ(t, Vec3::Zero()) << "the 3-DOF sphere";
    const Config c{"paper-box-capsule", CouplingDesc::Kind::HapticConstraint, 4, 1, 0};
    EXPECT_EQ(compare(c, fine, fine).torque_err_Nm, 0.0);
    const double coarse_err = compare(c, coarse, fine).torque_err_Nm, mid_err = compare(c, mid, fine).torque_err_Nm;
    EXPECT_GT(coarse_err, 1e-6);
    EXPECT_LT(mid_err, coarse_err);
}

// The issue's columns, by name (not the code's own csv_header()).
TEST(StudyCsv, HeaderHasTheIssuesColumns) {
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("oph_test_study_header_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    write_csv(tiny_run().result, (dir / "study.csv").string());
    std::ifstream f(dir / "study.csv");
    std::string header;
    ASSERT_TRUE(std::getline(f, header));
    std::vector<std::string> cols;
    std::stringstream in(header);
    for (std::string c; std::getline(in, c, ',');) cols.push_back(c);
    for (const char* want : {"scenario", "coupling", "iterations", "substeps", "particles", "time_us", "vertex_rms_mm",
                             "vertex_max_mm", "force_err_N", "residual", "energy_drift", "diverged", "common_rms_mm",
                             "torque_err_Nm"})
        EXPECT_EQ(std::count(cols.begin(), cols.end(), std::string(want)), 1) << want << " in " << header;
    // the first row names the first configuration, in the issue's order of columns
    std::string row;
    ASSERT_TRUE(std::getline(f, row));
    EXPECT_EQ(row.rfind("paper-box-press,xpbd,1,1,25,", 0), 0u) << row;
    std::filesystem::remove_all(dir);
}

// Rounds are interleaved: every round runs every configuration once, in an order shuffled
// per round (so neither the configuration order nor the same order twice).
TEST(StudySweep, RoundsRunEveryConfigurationOnceInShuffledOrders) {
    const TinyRun& t = tiny_run();
    const std::size_t nrefs = t.result.references.size(), nrows = t.result.rows.size();
    ASSERT_EQ(t.progress.size(), nrefs + 2 * nrows);
    for (std::size_t k = 0; k < nrefs; ++k) EXPECT_EQ(t.progress[k].rfind("reference ", 0), 0u) << t.progress[k];
    std::vector<std::string> round0(t.progress.begin() + static_cast<std::ptrdiff_t>(nrefs),
                                    t.progress.begin() + static_cast<std::ptrdiff_t>(nrefs + nrows));
    std::vector<std::string> round1(t.progress.begin() + static_cast<std::ptrdiff_t>(nrefs + nrows), t.progress.end());
    const std::set<std::string> s0(round0.begin(), round0.end()), s1(round1.begin(), round1.end());
    EXPECT_EQ(s0.size(), nrows);  // each configuration once per round
    EXPECT_EQ(s0, s1);
    EXPECT_NE(round0, round1);
    // not in configuration order: the first configurations are not run first
    std::vector<std::string> in_order;
    for (const std::string& w : round0) in_order.push_back(w);
    std::sort(in_order.begin(), in_order.end());
    EXPECT_NE(round0, in_order);
    std::size_t box_first = 0;  // the box's 8 configurations come first in configuration order
    for (std::size_t k = 0; k < 8; ++k) box_first += round0[k].rfind("paper-box-press", 0) == 0;
    EXPECT_LT(box_first, 8u);
}

// The particle series is measured against one common fine reference (the highest count
// swept, 80 here): the 80-count rows' common errors are their own errors, the 40-count
// rows' are against the 80-count reference, other couplings have none.
TEST(StudySweep, ParticleCountsShareTheHighestCountsReference) {
    const StudyResult& r = tiny_run().result;
    int commons = 0;
    for (const ReferenceInfo& ref : r.references)
        if (ref.common) {
            ++commons;
            EXPECT_EQ(ref.config.scenario, "bunny-poke");
            EXPECT_EQ(ref.config.particles, 80);
            EXPECT_EQ(ref.config.coupling, CouplingDesc::Kind::HapticConstraint);
        }
    EXPECT_EQ(commons, 1);
    const Config fine_ref_config{"bunny-poke", CouplingDesc::Kind::HapticConstraint, 0, 0, 80};
    const Trace fine = reference_trace(fine_ref_config, r.spec.reference_iterations, 4);
    int forty = 0;
    for (const Row& row : r.rows) {
        const Config& c = row.config;
        const bool series = c.scenario == "bunny-poke" && c.coupling == CouplingDesc::Kind::HapticConstraint;
        EXPECT_EQ(std::isfinite(row.common_rms_mm), series) << c.scenario << " " << to_string(c.coupling);
        if (!series) continue;
        if (c.particles == 80) {
            EXPECT_DOUBLE_EQ(row.common_rms_mm, row.vertex_rms_mm);
            EXPECT_DOUBLE_EQ(row.common_force_err_N, row.force_err_N);
        } else if (c.iterations == 3 && c.substeps == 2) {
            ++forty;
            Row direct = compare(c, run_config(find_scenario(c.scenario), c), fine);
            EXPECT_NEAR(row.common_rms_mm, direct.vertex_rms_mm, 1e-9);
            EXPECT_NEAR(row.common_max_mm, direct.vertex_max_mm, 1e-9);
            EXPECT_NEAR(row.common_force_err_N, direct.force_err_N, 1e-9);
            EXPECT_NE(row.common_rms_mm, row.vertex_rms_mm);  // a different reference
        }
    }
    EXPECT_EQ(forty, 1);
}

// study.png: read back, one row of panels per scenario, coupling and own particle count
// (box and bunny, xpbd and constraint: 4), each row vertex error and force error side by
// side (620 x 440 each), both panels drawn.
TEST(StudyPlot, WritesAVertexAndAForcePanelPerCoupling) {
    const std::filesystem::path p = std::filesystem::temp_directory_path() / ("oph_test_study_plot_" + std::to_string(::getpid()) + ".png");
    write_plot(tiny_run().result, p.string());
    const report::Image img = report::read_png(p.string());
    EXPECT_EQ(img.width, 2 * 620);
    EXPECT_EQ(img.height, 4 * 440);
    // each half of the first row has dark (axis, text, series) pixels
    for (int half = 0; half < 2; ++half) {
        int dark = 0;
        for (int y = 0; y < 440; ++y)
            for (int x = half * 620; x < (half + 1) * 620; ++x) {
                const std::size_t i = 3u * (static_cast<std::size_t>(y) * static_cast<std::size_t>(img.width) +
                                            static_cast<std::size_t>(x));
                dark += img.rgb[i] < 100 && img.rgb[i + 1] < 100 && img.rgb[i + 2] < 100;
            }
        EXPECT_GT(dark, 500) << "panel " << half;
    }
    std::filesystem::remove(p);
}

TEST(StudyCsv, HoldsEveryConfigurationItClaims) {
    const SweepSpec spec = tiny_spec();
    const TinyRun& t = tiny_run();
    const StudyResult& r = t.result;
    const int calls = static_cast<int>(t.progress.size()), last_total = t.last_total;
    // configurations: box 2 couplings x 4 settings, bunny 80: 2 x 4, bunny 40: 1 x 4
    ASSERT_EQ(r.rows.size(), 20u);
    ASSERT_EQ(r.references.size(), 5u);
    EXPECT_EQ(calls, last_total);
    EXPECT_EQ(last_total, 5 + 20 * 2);

    const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("oph_test_study_csv_" + std::to_string(::getpid()));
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
    const std::filesystem::path p = std::filesystem::temp_directory_path() / ("oph_test_study_bad_" + std::to_string(::getpid()) + ".csv");
    {
        std::ofstream f(p);
        f << csv_header() << "\n";
        f << "paper-box-press,constraint,4,2,25,8,10,9,0.1,0.2,0.01,1e-5,1e-6,0,0,nan,nan,nan,0\n";
        f << "paper-box-press,constraint,4,2,25,8,10,9,abc,0.2,0.01,1e-5,1e-6,0,0,nan,nan,nan,0\n";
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
        f << "paper-box-press,constraint,4,2,25,9,10,9,0.1,0.2,0.01,1e-5,1e-6,0,0,nan,nan,nan,0\n";  // 4 x 2 != 9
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

// A bad --out is a usage error naming --out, before any run of the sweep.
TEST(StudyCli, BadOutIsAUsageErrorBeforeTheSweep) {
    const std::filesystem::path file = std::filesystem::temp_directory_path() / ("oph_test_study_out_file_" + std::to_string(::getpid()));
    { std::ofstream(file) << "x\n"; }
    for (const std::string& out : {file.string(), std::string("/proc/nope"), std::string("''")}) {
        std::string text;
        EXPECT_EQ(cli("study --quick --scene bar-sag --out " + out, text), 2) << out << ": " << text;
        EXPECT_NE(text.find("--out"), std::string::npos) << text;
        EXPECT_EQ(text.find("reference "), std::string::npos) << "the sweep started: " << text;
    }
    std::filesystem::remove(file);
}

// `study --quick` end to end on one scenario (named twice: it runs once), one round: the
// files exist, the CSV holds the quick grid (n_s 1, 4, 16 x substeps 1, 4, 16), the plot
// reads back, study.md counts the same.
TEST(StudyCli, QuickRunsEndToEnd) {
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("oph_test_study_quick_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir);
    std::string out;
    ASSERT_EQ(cli("study --quick --scene bar-sag --scene bar-sag --rounds 1 --out " + dir.string(), out), 0) << out;
    const std::vector<Row> rows = read_csv((dir / "study.csv").string());
    ASSERT_EQ(rows.size(), 9u);
    std::set<std::pair<int, int>> grid;
    for (const Row& r : rows) {
        EXPECT_EQ(r.config.scenario, "bar-sag");
        EXPECT_EQ(r.config.coupling, CouplingDesc::Kind::None);
        grid.insert({r.config.iterations, r.config.substeps});
        EXPECT_GT(r.vertex_rms_mm, 0.0);
    }
    EXPECT_EQ(grid, (std::set<std::pair<int, int>>{{1, 1}, {1, 4}, {1, 16}, {4, 1}, {4, 4}, {4, 16},
                                                    {16, 1}, {16, 4}, {16, 16}}));
    const report::Image img = report::read_png((dir / "study.png").string());
    EXPECT_EQ(img.width, 620);  // bar-sag: no device, no force panel
    EXPECT_EQ(img.height, 440);
    std::ifstream md(dir / "study.md");
    const std::string text((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("(9 configurations, 1 references"), std::string::npos) << text.substr(0, 300);
    EXPECT_NE(out.find("[########################################]"), std::string::npos) << out;  // progress bar
    std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace oph::study
