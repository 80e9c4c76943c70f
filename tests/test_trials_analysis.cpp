// `trials analyze` (app/trials/psychometric.hpp, app/trials/run/analysis.hpp): the maximum-
// likelihood fit against synthetic data with a known answer, the staircase threshold from a
// hand-made sequence, and the whole chain: sessions of a simulated observer with Weber
// fraction 0.15 give back a Weber fraction near 0.954 x 0.15 (the JND at 75 % of a
// two-interval comparison of two noisy estimates: Phi^-1(0.75) sqrt(2) W).
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "app/trials/psychometric.hpp"
#include "app/trials/run/analysis.hpp"
#include "app/trials/run/session_files.hpp"
#include "app/trials/run/session_runner.hpp"
#include "tests/support/temp_dir.hpp"
#include "app/trials/seeded_rng.hpp"

namespace oph::trials {
namespace {

namespace fs = std::filesystem;

std::vector<LevelCount> synthetic(double mu, double sigma, int n, std::uint64_t seed, bool exact) {
    SeededRng rng(seed);
    std::vector<LevelCount> levels;
    for (double x = 150.0; x <= 350.0; x += 25.0) {
        LevelCount l{x, n, 0};
        const double p = normal_cdf((x - mu) / sigma);
        if (exact) {
            l.k = static_cast<int>(std::lround(p * n));
        } else {
            for (int t = 0; t < n; ++t) l.k += rng.unit() < p;
        }
        levels.push_back(l);
    }
    return levels;
}

TEST(PsychometricFit, RecoversAKnownCumulativeNormal) {
    // counts at their expected values: the fit is the truth, to rounding
    const PsychometricFit exact = fit_psychometric(synthetic(250.0, 40.0, 1000, 1, true), PsychometricFunction::CumulativeNormal, 0);
    EXPECT_TRUE(exact.converged);
    EXPECT_NEAR(exact.pse, 250.0, 0.5);
    EXPECT_NEAR(exact.sigma, 40.0, 0.5);
    EXPECT_NEAR(exact.jnd, 0.6744897501960817 * exact.sigma, 1e-12);
    // binomial draws, 200 per level: within a few standard errors, and the 95 % intervals
    // hold the truth
    for (std::uint64_t seed : {2u, 3u, 4u}) {
        const PsychometricFit f = fit_psychometric(synthetic(250.0, 40.0, 200, seed, false), PsychometricFunction::CumulativeNormal, 200, seed);
        SCOPED_TRACE(seed);
        EXPECT_NEAR(f.pse, 250.0, 6.0);
        EXPECT_NEAR(f.sigma, 40.0, 8.0);
        EXPECT_LT(f.pse_lo, 250.0);
        EXPECT_GT(f.pse_hi, 250.0);
        EXPECT_LT(f.jnd_lo, 0.6745 * 40.0);
        EXPECT_GT(f.jnd_hi, 0.6745 * 40.0);
        EXPECT_LT(f.jnd_hi - f.jnd_lo, 0.6745 * 40.0);  // informative: narrower than the JND
    }
    EXPECT_THROW(fit_psychometric({{100.0, 10, 5}}), std::invalid_argument);
}

/// A fresh folder for one test.
struct Dir : test::TempDir {
    explicit Dir(const std::string& name) : test::TempDir("trials_analysis_" + name) {}
};

// A staircase's rows written by hand: levels 0.70 0.68 0.66 0.68 0.66 0.64 0.66 0.64 0.66:
// reversals (where the direction flips) at 0.66, 0.68, 0.64, 0.66, 0.64; after the first
// two, the threshold is (0.64 + 0.66 + 0.64) / 3.
TEST(StudyAnalysis, StaircaseThresholdIsTheMeanOfTheLateReversals) {
    Dir d("stairs");
    const fs::path ses = d.path / "s" / "sub-P01" / "ses-1";
    fs::create_directories(ses);
    std::ofstream csv(ses / "trials.csv");
    for (std::size_t k = 0; k < trial_columns().size(); ++k) csv << (k ? "," : "") << trial_columns()[k];
    csv << "\n";
    const double levels[] = {0.70, 0.68, 0.66, 0.68, 0.66, 0.64, 0.66, 0.64, 0.66};
    for (int i = 0; i < 9; ++i)
        csv << i << ",stairs," << i << ",0,staircase,stiffness=" << levels[i] << ",stiffness=0.5,1," << levels[i]
            << ",1,1,1,2.8,1,0.003,0.9,0.0035,,0,0,done,2026-12-17T00:00:00Z\n";
    csv.close();
    const StudyAnalysis a = analyze_study(d.path.string());
    ASSERT_EQ(a.staircases.size(), 1u);
    const StaircaseResult& s = a.staircases.front();
    EXPECT_EQ(s.trials, 9);
    ASSERT_EQ(s.reversal_levels.size(), 5u);
    EXPECT_DOUBLE_EQ(s.reversal_levels[0], 0.66);
    EXPECT_DOUBLE_EQ(s.reversal_levels[1], 0.68);
    EXPECT_NEAR(s.threshold, (0.64 + 0.66 + 0.64) / 3.0, 1e-12);
    EXPECT_TRUE(a.conditions.empty());
    EXPECT_TRUE(fs::exists(d.path / "analysis" / "trials.tsv.gz"));
    EXPECT_TRUE(fs::exists(d.path / "analysis" / "trials.json"));
    // a trials.csv from before the estimate column reads the same, by its header's names
    {
        std::ifstream in(ses / "trials.csv");
        std::string all, line;
        while (std::getline(in, line)) {
            std::vector<std::string> f = split_csv(line);
            f.erase(f.begin() + 17);  // the estimate column
            for (std::size_t k = 0; k < f.size(); ++k) all += (k ? "," : "") + f[k];
            all += "\n";
        }
        std::ofstream(ses / "trials.csv") << all;
    }
    const StudyAnalysis old = analyze_study(d.path.string());
    ASSERT_EQ(old.staircases.size(), 1u);
    EXPECT_NEAR(old.staircases.front().threshold, (0.64 + 0.66 + 0.64) / 3.0, 1e-12);
    // a folder with no session is an error naming it
    Dir empty("empty");
    try {
        analyze_study(empty.path.string());
        ADD_FAILURE() << "no error";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("no trials.csv"), std::string::npos) << e.what();
    }
}

// The chain end to end: two sessions of 200 two-interval trials each on the paper box, felt
// by an observer of Weber fraction 0.15; the analysis pools them.
TEST(StudyAnalysis, RecoversTheSimulatedObserversWeberFraction) {
    Dir d("weber");
    const fs::path file = d.path / "jnd.toml";
    std::ofstream(file) << R"(
[study]
id = "jnd-box"
version = 1
scene = "paper-box"
coupling = "constraint"

[[block]]
name = "main"
repeats = 40
intervals = 2
reference = { stiffness = 0.5 }
  [block.factors]
  stiffness = [0.42, 0.46, 0.5, 0.54, 0.58]
)";
    const Protocol p = load_protocol(file.string());
    RunSettings rs;
    rs.out_dir = (d.path / "out").string();
    rs.observer = {0.15, 3};
    rs.log_rate_hz = 10.0;
    for (const char* id : {"P01", "P02"}) ASSERT_TRUE(run_session(p, plan_session(p, id, 0, 1), rs).complete);
    const StudyAnalysis a = analyze_study(rs.out_dir);
    EXPECT_EQ(a.sessions, 2);
    EXPECT_EQ(a.trials, 400);
    ASSERT_EQ(a.conditions.size(), 1u);
    const ConditionResult& c = a.conditions.front();
    EXPECT_EQ(c.fit.trials, 400);
    EXPECT_EQ(c.levels.size(), 5u);
    // the levels are felt in order of stiffness, the reference in the middle
    for (std::size_t k = 1; k < c.levels.size(); ++k) EXPECT_GT(c.levels[k].x, c.levels[k - 1].x);
    EXPECT_NEAR(c.levels[2].x, c.reference_N_per_m, 1e-6 * c.reference_N_per_m);
    // no bias: the PSE is the reference, within its interval
    EXPECT_LT(c.fit.pse_lo, c.reference_N_per_m);
    EXPECT_GT(c.fit.pse_hi, c.reference_N_per_m);
    // the Weber fraction: 0.954 x 0.15 = 0.143 expected; within 30 % of 0.15, and the
    // interval holds the expectation
    EXPECT_NEAR(c.weber, 0.15, 0.3 * 0.15);
    EXPECT_LT(c.weber_lo, kJndPerSigma * std::sqrt(2.0) * 0.15);
    EXPECT_GT(c.weber_hi, kJndPerSigma * std::sqrt(2.0) * 0.15);
    EXPECT_TRUE(fs::exists(c.png));
}

}  // namespace
}  // namespace oph::trials
