// The adaptive and scaling procedures of `trials` (issue 14): QUEST's update rule against a
// posterior integrated here by hand, its convergence on a simulated Weibull observer, the
// logistic fit against a known logistic, Stevens' power law against known exponents, and
// magnitude estimation end to end through the haptic loop.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "app/trials/psychometric.hpp"
#include "app/trials/quest.hpp"
#include "app/trials/run/analysis.hpp"
#include "app/trials/run/session_runner.hpp"
#include "app/trials/seeded_rng.hpp"
#include "tests/support/temp_dir.hpp"

namespace oph::trials {
namespace {

namespace fs = std::filesystem;

// QUEST's Weibull written out again (Watson & Pelli 1983), with eps worked by hand for
// p_threshold 0.82, beta 3.5, delta 0.01, gamma 0.5:
//   q = (1 - (0.82 - 0.005) / 0.99) / 0.5 = 0.353535..., eps = log10(-ln q) / 3.5 = 0.0048394
constexpr double kEps = 0.004839437105186521;
double weibull(double x, double t) {
    return 0.01 * 0.5 + 0.99 * (1.0 - 0.5 * std::exp(-std::pow(10.0, 3.5 * (x - t + kEps))));
}

QuestSettings discrimination() {
    QuestSettings s;
    s.offset = 0.5;  // the reference's stiffness
    s.start = 0.7;   // a guess of 0.2 above it
    s.start_sd = 0.5;
    s.min = 0.501;
    s.max = 1.0;
    s.n_trials = 60;
    return s;
}

TEST(Quest, ItsWeibullPutsPThresholdAtTheThreshold) {
    const Quest q(discrimination());
    EXPECT_NEAR(q.epsilon(), kEps, 1e-12);
    for (double t : {-2.0, -1.0, 0.3}) {
        EXPECT_NEAR(q.p_correct(t, t), 0.82, 1e-12);
        // far below: delta gamma + (1 - delta) gamma = 0.5, the guess rate; far above:
        // delta gamma + 1 - delta = 0.995, the lapse ceiling
        EXPECT_NEAR(q.p_correct(t - 3.0, t), 0.5, 1e-9);
        EXPECT_NEAR(q.p_correct(t + 3.0, t), 0.995, 1e-9);
    }
    // the first trial is at the guess (the prior is symmetric about it)
    EXPECT_NEAR(q.level(), 0.7, 1e-9);
}

// The posterior after a hand-chosen sequence of answers, each at the level QUEST asked for,
// integrated here on a 10x finer grid: prior N(log10 0.2, 0.5) times each answer's
// likelihood.
TEST(Quest, PosteriorMeanFollowsBayesRuleAnswerByAnswer) {
    Quest q(discrimination());
    const bool answers[] = {true, true, false, true, false, false, true, true};
    std::vector<std::pair<double, bool>> asked;
    const double guess = std::log10(0.2);
    for (bool correct : answers) {
        const double level = q.level();
        asked.emplace_back(std::log10(level - 0.5), correct);
        q.respond(level, correct);
        double sum = 0.0, wsum = 0.0;
        for (double t = guess - 2.5; t <= guess + 2.5 + 1e-9; t += 0.001) {
            double w = std::exp(-0.5 * std::pow((t - guess) / 0.5, 2));
            for (const auto& [x, c] : asked) w *= c ? weibull(x, t) : 1.0 - weibull(x, t);
            sum += w * t;
            wsum += w;
        }
        EXPECT_NEAR(q.mean_log(), sum / wsum, 2e-4) << "after " << asked.size() << " answers";
    }
    // right answers move the threshold down (harder), wrong ones up
    Quest up(discrimination()), down(discrimination());
    up.respond(false);
    down.respond(true);
    EXPECT_GT(up.mean_log(), guess);
    EXPECT_LT(down.mean_log(), guess);
}

// A simulated observer whose threshold is 0.08 above the reference: 40 runs of 60 trials.
TEST(Quest, ConvergesOnASimulatedWeibullObserversThreshold) {
    const double truth = std::log10(0.08);
    double bias = 0.0, sq = 0.0;
    const int runs = 40;
    for (int run = 0; run < runs; ++run) {
        SeededRng rng(1000 + run);
        Quest q(discrimination());
        while (!q.finished()) {
            const double level = q.level();
            ASSERT_GE(level, 0.501);
            ASSERT_LE(level, 1.0);
            q.respond(level, rng.unit() < weibull(std::log10(level - 0.5), truth));
        }
        EXPECT_EQ(q.trials(), 60);
        const double e = q.mean_log() - truth;
        bias += e / runs;
        sq += e * e / runs;
    }
    EXPECT_LT(std::abs(bias), 0.05) << "log10 units";
    EXPECT_LT(std::sqrt(sq), 0.15) << "log10 units";
}

// Any number of answers: the posterior is kept in logs, renormalised, and stays finite.
TEST(Quest, StaysFiniteOverManyAnswersAndRefusesBadSettings) {
    QuestSettings s = discrimination();
    s.n_trials = 100000;
    Quest q(s);
    for (int i = 0; i < 20000; ++i) q.respond(1.0, true);  // always right at the top
    EXPECT_TRUE(std::isfinite(q.mean_log()));
    EXPECT_GE(q.level(), 0.501);
    s.min = 0.5;  // not above the reference
    EXPECT_NE(quest_problem(s).find("min"), std::string::npos);
    s = discrimination();
    s.beta = 0.0;
    EXPECT_NE(quest_problem(s).find("beta = 0"), std::string::npos);
    EXPECT_THROW(Quest{s}, std::invalid_argument);
}

// ---- the logistic fit, and Stevens' power law --------------------------------------------

TEST(PsychometricFit, RecoversAKnownLogistic) {
    // expected counts from P = 1 / (1 + exp(-(x - 250) / 25)): recovered to the rounding of k
    std::vector<LevelCount> levels;
    for (double x = 150.0; x <= 350.0; x += 25.0) {
        const double p = 1.0 / (1.0 + std::exp(-(x - 250.0) / 25.0));
        levels.push_back({x, 1000, static_cast<int>(std::lround(1000 * p))});
    }
    const PsychometricFit f = fit_psychometric(levels, PsychometricFunction::Logistic, 0);
    EXPECT_TRUE(f.converged);
    EXPECT_NEAR(f.pse, 250.0, 0.5);
    EXPECT_NEAR(f.sigma, 25.0, 0.3);
    EXPECT_NEAR(f.jnd, std::log(3.0) * f.sigma, 1e-12);  // the 75 % point: 1 / (1 + e^-z) = 0.75 at z = ln 3
    EXPECT_NEAR(f.p(f.pse + f.jnd), 0.75, 1e-12);
    // the same data under a cumulative normal: the same PSE, a different scale
    const PsychometricFit n = fit_psychometric(levels, PsychometricFunction::CumulativeNormal, 0);
    EXPECT_NEAR(n.pse, 250.0, 0.5);
    EXPECT_LT(n.log_likelihood, f.log_likelihood);  // the right family fits better
    EXPECT_EQ(parse_psychometric_function("logistic"), PsychometricFunction::Logistic);
    EXPECT_THROW(parse_psychometric_function("weibull"), std::invalid_argument);
}

TEST(PowerLaw, RecoversAKnownExponentExactlyAndWithinItsIntervalUnderNoise) {
    std::vector<double> k, m;
    for (double x : {60.0, 120.0, 240.0, 480.0}) {
        k.push_back(x);
        m.push_back(3.0 * std::pow(x, 0.7));
    }
    const MagnitudeResult exact = fit_power_law(k, m, 0);
    EXPECT_NEAR(exact.exponent, 0.7, 1e-12);
    EXPECT_NEAR(exact.scale, 3.0, 1e-9);
    EXPECT_NEAR(exact.r2, 1.0, 1e-12);
    // multiplicative noise (log-normal, sd 0.1 in log10): the 95 % interval holds 0.7
    SeededRng rng(7);
    k.clear();
    m.clear();
    for (int rep = 0; rep < 50; ++rep)
        for (double x : {60.0, 120.0, 240.0, 480.0}) {
            const double z = std::sqrt(-2.0 * std::log(1.0 - rng.unit())) * std::cos(2.0 * M_PI * rng.unit());
            k.push_back(x);
            m.push_back(3.0 * std::pow(x, 0.7) * std::pow(10.0, 0.1 * z));
        }
    const MagnitudeResult noisy = fit_power_law(k, m, 200, 3);
    EXPECT_LT(noisy.exponent_lo, 0.7);
    EXPECT_GT(noisy.exponent_hi, 0.7);
    EXPECT_LT(noisy.exponent_hi - noisy.exponent_lo, 0.2);
    EXPECT_THROW(fit_power_law({100.0, 100.0}, {1.0, 2.0}, 0), std::invalid_argument);  // one stimulus
    EXPECT_THROW(fit_power_law({100.0, 200.0}, {1.0, -2.0}, 0), std::invalid_argument); // a negative answer
}

// Magnitude estimation through the haptic loop: an observer answering (perceived N/m)^0.7
// gives back an exponent of 0.7 over the felt stiffness.
TEST(StudyAnalysis, MagnitudeEstimationRecoversTheObserversExponent) {
    test::TempDir d("trials_magnitudes");
    const fs::path file = d.path / "me.toml";
    std::ofstream(file) << R"(
[study]
id = "me-box"
scene = "paper-box"

[[block]]
name = "estimates"
procedure = "magnitude-estimation"
repeats = 8
  [block.factors]
  stiffness = [0.3, 0.45, 0.6, 0.75, 0.9]
)";
    const Protocol p = load_protocol(file.string());
    RunSettings rs;
    rs.out_dir = (d.path / "out").string();
    rs.observer.weber = 0.1;
    rs.observer.exponent = 0.7;
    rs.log_rate_hz = 10.0;
    ASSERT_TRUE(run_session(p, plan_session(p, "P01", 0, 1), rs).complete);
    const StudyAnalysis a = analyze_study(rs.out_dir);
    ASSERT_EQ(a.magnitudes.size(), 1u);
    const MagnitudeResult& m = a.magnitudes.front();
    EXPECT_EQ(m.trials, 40);
    ASSERT_EQ(m.levels.size(), 5u);
    for (std::size_t k = 1; k < m.levels.size(); ++k) EXPECT_GT(m.levels[k].x_N_per_m, m.levels[k - 1].x_N_per_m);
    EXPECT_NEAR(m.exponent, 0.7, 0.1);
    EXPECT_LT(m.exponent_lo, 0.7);
    EXPECT_GT(m.exponent_hi, 0.7);
    EXPECT_TRUE(fs::exists(m.png));
    EXPECT_TRUE(a.conditions.empty());  // no two-interval block
}

}  // namespace
}  // namespace oph::trials
