// Study protocols and session plans (app/trials/): the orders and the Latin square against
// their definitions, the staircase's update rule against hand-computed sequences, protocol
// errors naming file, line and key, and plans that are the same for the same participant
// and session and differ otherwise.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/trials/protocol.hpp"
#include "app/trials/seeded_rng.hpp"
#include "app/trials/session_plan.hpp"
#include "app/trials/staircase.hpp"
#include "app/trials/trial_order.hpp"
#include "tests/support/cli_runner.hpp"

namespace oph::trials {
namespace {

// ---- randomness and orders -----------------------------------------------------------------

TEST(TrialOrder, SequentialRandomAndFullRandomKeepEveryConditionsCount) {
    SeededRng rng(1234);
    EXPECT_EQ(order_trials(3, 2, Order::Sequential, rng), (std::vector<int>{0, 1, 2, 0, 1, 2}));
    for (int round = 0; round < 20; ++round) {
        const std::vector<int> r = order_trials(5, 4, Order::Random, rng);
        ASSERT_EQ(r.size(), 20u);
        // random: each repeat is a permutation of the conditions
        for (int rep = 0; rep < 4; ++rep) {
            std::vector<int> one(r.begin() + 5 * rep, r.begin() + 5 * rep + 5);
            std::sort(one.begin(), one.end());
            EXPECT_EQ(one, (std::vector<int>{0, 1, 2, 3, 4})) << "repeat " << rep;
        }
        std::vector<int> f = order_trials(5, 4, Order::FullRandom, rng);
        std::map<int, int> count;
        for (int c : f) ++count[c];
        for (int c = 0; c < 5; ++c) EXPECT_EQ(count[c], 4);
    }
    // fullRandom does not keep repeats apart: some shuffle puts a condition twice in its first 5
    bool mixed = false;
    for (int round = 0; round < 50 && !mixed; ++round) {
        const std::vector<int> f = order_trials(5, 4, Order::FullRandom, rng);
        mixed = std::set<int>(f.begin(), f.begin() + 5).size() < 5;
    }
    EXPECT_TRUE(mixed);
    EXPECT_THROW(parse_order("shuffled"), std::invalid_argument);
}

TEST(TrialOrder, TheShuffleIsUniformOverPermutations) {
    // all 6 orders of 3 conditions, about 1/6 each over 60,000 shuffles (5 sigma: +-0.0076)
    SeededRng rng(99);
    std::map<std::vector<int>, int> seen;
    for (int k = 0; k < 60000; ++k) ++seen[order_trials(3, 1, Order::Random, rng)];
    ASSERT_EQ(seen.size(), 6u);
    for (const auto& [perm, n] : seen) EXPECT_NEAR(n / 60000.0, 1.0 / 6.0, 0.0076);
}

TEST(TrialOrder, TheSeedIsTheStudyParticipantAndSession) {
    EXPECT_EQ(session_seed("s", "P01", 1), session_seed("s", "P01", 1));
    EXPECT_NE(session_seed("s", "P01", 1), session_seed("s", "P01", 2));
    EXPECT_NE(session_seed("s", "P01", 1), session_seed("s", "P02", 1));
    EXPECT_NE(session_seed("s", "P01", 1), session_seed("t", "P01", 1));
    // FNV-1a 64 of "a/b/1", worked by hand from its definition
    std::uint64_t h = 14695981039346656037ull;
    for (const char c : std::string("a/b/1")) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
    EXPECT_EQ(session_seed("a", "b", 1), h);
}

TEST(LatinSquare, BalancedForEvenAndOddCounts) {
    EXPECT_EQ(balanced_latin_square(4),
              (std::vector<std::vector<int>>{{0, 1, 3, 2}, {1, 2, 0, 3}, {2, 3, 1, 0}, {3, 0, 2, 1}}));
    for (int n = 1; n <= 7; ++n) {
        const auto rows = balanced_latin_square(n);
        ASSERT_EQ(rows.size(), static_cast<std::size_t>(n % 2 == 0 ? n : 2 * n)) << n;
        // every treatment once per row, first equally often; every ordered pair (a, b),
        // a != b, adjacent equally often (once per n rows for even n, twice in 2n for odd)
        std::map<int, int> first;
        std::map<std::pair<int, int>, int> pairs;
        for (const auto& row : rows) {
            std::vector<int> sorted = row;
            std::sort(sorted.begin(), sorted.end());
            for (int k = 0; k < n; ++k) ASSERT_EQ(sorted[static_cast<std::size_t>(k)], k) << n;
            ++first[row[0]];
            for (std::size_t k = 0; k + 1 < row.size(); ++k) ++pairs[{row[k], row[k + 1]}];
        }
        for (int t = 0; t < n; ++t) EXPECT_EQ(first[t], n % 2 == 0 ? 1 : 2) << n;
        if (n > 1) {
            EXPECT_EQ(pairs.size(), static_cast<std::size_t>(n * (n - 1))) << n;
            for (const auto& [pair, count] : pairs) EXPECT_EQ(count, n % 2 == 0 ? 1 : 2) << n;
        }
    }
    EXPECT_EQ(latin_square_row(4, 5), balanced_latin_square(4)[1]);
}

// ---- the staircase -------------------------------------------------------------------------

TEST(Staircase, OneUpTwoDownStepsAndReversesAsWorkedByHand) {
    StaircaseSettings s;
    s.start = 10;
    s.n_up = 1;
    s.n_down = 2;
    s.step_sizes = {4, 2, 1};
    s.min = 0;
    s.max = 20;
    s.n_reversals = 3;
    s.n_trials = 1;
    s.discard_reversals = 1;
    Staircase st(s);
    // responses and the level each trial was at, worked from the rule:
    //   10 c, 10 c -> down 4 (6); 6 w -> up: a reversal at 6, size 2 (8); 8 c, 8 c -> down:
    //   a reversal at 8, size 1 (7); 7 w -> up: a reversal at 7, size 1 (8)
    const std::vector<std::pair<bool, double>> script = {
        {true, 10}, {true, 10}, {false, 6}, {true, 8}, {true, 8}, {false, 7}};
    for (const auto& [correct, level] : script) {
        EXPECT_EQ(st.level(), level);
        st.respond(correct);
    }
    EXPECT_EQ(st.level(), 8);
    EXPECT_EQ(st.reversal_levels(), (std::vector<double>{6, 8, 7}));
    EXPECT_TRUE(st.finished());
    EXPECT_DOUBLE_EQ(st.threshold(), 7.5);  // the mean of 8 and 7, the first discarded
}

TEST(Staircase, LogAndDecibelStepsAndTheClamp) {
    StaircaseSettings s;
    s.start = 1.0;
    s.n_up = 1;
    s.n_down = 1;
    s.step_sizes = {0.5};
    s.step_type = StepType::Log;
    s.min = 0.01;
    s.max = 2.0;
    Staircase lg(s);
    lg.respond(true);
    EXPECT_NEAR(lg.level(), std::pow(10.0, -0.5), 1e-15);
    s.step_type = StepType::Decibel;
    s.step_sizes = {6.0};
    Staircase db(s);
    db.respond(false);
    EXPECT_NEAR(db.level(), std::pow(10.0, 6.0 / 20.0), 1e-15);  // +6 dB is x 1.995
    db.respond(false);
    EXPECT_EQ(db.level(), 2.0) << "clamped at max";
    s.step_type = StepType::Linear;
    s.min = -1;
    EXPECT_NO_THROW(Staircase{s});
    s.step_type = StepType::Log;
    EXPECT_THROW(Staircase{s}, std::invalid_argument) << "log steps need levels above 0";
}

TEST(Staircase, TwoDownConvergesOnSeventyOnePercentCorrect) {
    // A simulated observer whose probability of a correct answer rises with the level
    // (a logistic around 5 with scale 1): 1-up-2-down settles where p^2 = 0.5, p = 0.707,
    // the level 5 + ln(0.707 / 0.293) = 5.881. Mean over 200 staircases of 60 reversals.
    SeededRng rng(7);
    double sum = 0;
    const int runs = 200;
    for (int r = 0; r < runs; ++r) {
        StaircaseSettings s;
        s.start = 9;
        s.n_up = 1;
        s.n_down = 2;
        s.step_sizes = {0.5, 0.25};
        s.min = 0;
        s.max = 10;
        s.n_reversals = 60;
        s.n_trials = 60;
        s.max_trials = 5000;
        s.discard_reversals = 10;
        Staircase st(s);
        while (!st.finished()) {
            const double p = 1.0 / (1.0 + std::exp(-(st.level() - 5.0)));
            st.respond(rng.unit() < p);
        }
        sum += st.threshold();
    }
    EXPECT_NEAR(sum / runs, 5.0 + std::log(0.7071 / 0.2929), 0.12);
}

TEST(Staircase, MaxTrialsBoundsARunThatNeverReverses) {
    StaircaseSettings s;
    s.start = 1;
    s.min = 0;
    s.max = 1;
    s.n_trials = 5;
    s.max_trials = 9;
    Staircase st(s);
    while (!st.finished()) st.respond(false);  // always wrong: pinned at max, no reversal
    EXPECT_EQ(st.trials(), 9);
    EXPECT_TRUE(st.reversal_levels().empty());
    EXPECT_TRUE(std::isnan(st.threshold()));
}

// ---- protocols -----------------------------------------------------------------------------

const char* kProtocol = R"(
[study]
id = "demo-study"
version = 3
scene = "paper-box"
counterbalance = "latin-square"

[[block]]
name = "warm-up"
practice = true
intervals = 2
reference = { stiffness = 0.5 }
  [block.factors]
  stiffness = [0.3, 0.7]

[[block]]
name = "a"
procedure = "magnitude-estimation"
order = "sequential"
repeats = 2
break_every = 3
  [block.factors]
  k_f = [100, 300]
  coupling = ["force", "constraint"]

[[block]]
name = "b"
procedure = "staircase"
parameter = "k_c"
reference = { k_c = 0.2 }
  [block.staircase]
  start = 0.5
  n_trials = 4
  max_trials = 6

[[block]]
name = "c"
reference = { iterations = 10 }
  [block.factors]
  iterations = [2, 20]
)";

// a QUEST block, appended to kProtocol where a test reads it
const char* kQuestBlock = R"(
[[block]]
name = "d"
procedure = "quest"
parameter = "stiffness"
reference = { stiffness = 0.5 }
  [block.quest]
  start = 0.6
  max = 0.9
  n_trials = 5
)";

std::string error_of(const std::string& text) {
    try {
        load_protocol_text(text, "p.toml");
    } catch (const std::exception& e) {
        return e.what();
    }
    return "no error";
}

TEST(Protocol, ReadsBlocksFactorsAndStaircases) {
    const Protocol p = load_protocol_text(std::string(kProtocol) + kQuestBlock, "/x/p.toml");
    EXPECT_EQ(p.id, "demo-study");
    EXPECT_EQ(p.version, 3);
    EXPECT_TRUE(p.latin_square);
    ASSERT_EQ(p.blocks.size(), 5u);
    EXPECT_EQ(p.blocks[1].procedure, Procedure::MagnitudeEstimation);
    EXPECT_EQ(p.blocks[1].intervals, 1);  // magnitude estimation's default
    EXPECT_EQ(p.blocks[3].intervals, 2);  // every other procedure's
    EXPECT_EQ(p.blocks[4].procedure, Procedure::Quest);
    EXPECT_EQ(p.blocks[4].quest.offset, 0.5);  // the reference's stiffness
    EXPECT_DOUBLE_EQ(p.blocks[4].quest.min, 0.5 + 0.01 * (0.9 - 0.5));
    EXPECT_EQ(p.blocks[4].quest.n_trials, 5);
    EXPECT_EQ(p.blocks[4].quest.beta, 3.5);
    const std::vector<Setting> a = p.blocks[1].conditions();
    ASSERT_EQ(a.size(), 4u);  // 2 x 2, the first factor slowest
    EXPECT_EQ(a[0][0].second.number, 100);
    EXPECT_EQ(a[0][1].second.text, "force");
    EXPECT_EQ(a[1][1].second.text, "constraint");
    EXPECT_EQ(a[2][0].second.number, 300);
    EXPECT_EQ(p.blocks[2].procedure, Procedure::Staircase);
    EXPECT_EQ(p.blocks[2].staircase.max_trials, 6);
    EXPECT_EQ(p.blocks[2].staircase.min, 0.0);  // k_c's range
    EXPECT_EQ(p.blocks[2].staircase.max, 1.0);
}

TEST(Protocol, ErrorsNameTheFileLineAndKey) {
    const std::string base = std::string(kProtocol) + kQuestBlock;
    auto with = [&](const std::string& from, const std::string& to) {
        std::string t = base;
        t.replace(t.find(from), from.size(), to);
        return t;
    };
    EXPECT_NE(error_of(with("k_f = [100, 300]", "k_f = [100, 3e6]")).find("p.toml:23: block[1].factors.k_f"),
              std::string::npos)
        << error_of(with("k_f = [100, 300]", "k_f = [100, 3e6]"));
    EXPECT_NE(error_of(with("coupling = [\"force\"", "coupling = [\"spring\"")).find("'spring' is not a coupling"),
              std::string::npos);
    EXPECT_NE(error_of(with("k_f = [100, 300]", "mass = [1, 2]")).find("'mass' is not a parameter"),
              std::string::npos);
    EXPECT_NE(error_of(with("order = \"sequential\"", "order = \"shuffled\"")).find("block[1].order"),
              std::string::npos);
    EXPECT_NE(error_of(with("start = 0.5", "start = 1.5")).find("start = 1.5"), std::string::npos)
        << error_of(with("start = 0.5", "start = 1.5"));
    EXPECT_NE(error_of(with("reference = { stiffness = 0.5 }", "")).find("the reference needs a value for 'stiffness'"),
              std::string::npos);
    EXPECT_NE(error_of(with("repeats = 2", "repeats = 2\nrepeat = 3")).find("unknown key 'block[1].repeat'"),
              std::string::npos);
    EXPECT_NE(error_of(with("name = \"c\"", "name = \"a\"")).find("'a' names two blocks"), std::string::npos);
    EXPECT_NE(error_of(with("id = \"demo-study\"", "id = \"../up\"")).find("study.id"), std::string::npos);
    EXPECT_NE(error_of("[study]\nid = \"x\"\n").find("at least one [[block]]"), std::string::npos);
    EXPECT_NE(error_of(with("iterations = [2, 20]", "iterations = [2.5]")).find("an integer"), std::string::npos);
    // each procedure's intervals, and QUEST's bounds
    EXPECT_NE(error_of(with("name = \"c\"", "name = \"c\"\nintervals = 1")).find("p.toml:38: block[3].intervals"),
              std::string::npos)
        << error_of(with("name = \"c\"", "name = \"c\"\nintervals = 1"));
    EXPECT_NE(error_of(with("repeats = 2", "repeats = 2\nintervals = 2")).find("expected intervals = 1"), std::string::npos);
    EXPECT_NE(error_of(with("max = 0.9", "max = 0.9\nmin = 0.4")).find("min must be above it"), std::string::npos)
        << error_of(with("max = 0.9", "max = 0.9\nmin = 0.4"));
    EXPECT_NE(error_of(with("max = 0.9", "max = 0.9\nbeta = -1")).find("block[4].quest.beta"), std::string::npos)
        << error_of(with("max = 0.9", "max = 0.9\nbeta = -1"));
    EXPECT_NE(error_of(with("[block.quest]", "[block.staircase]")).find("only a staircase block takes [block.staircase]"),
              std::string::npos);
    EXPECT_NE(error_of(with("procedure = \"quest\"", "procedure = \"qest\"")).find("quest or magnitude-estimation"),
              std::string::npos);
    EXPECT_NE(error_of(with("parameter = \"stiffness\"\nreference = { stiffness = 0.5 }",
                            "parameter = \"iterations\"\nreference = { iterations = 10 }"))
                  .find("takes whole numbers"),
              std::string::npos);
    EXPECT_NE(error_of(with("name = \"d\"", "name = \"d,e\"")).find("block[4].name"), std::string::npos);
}

// ---- session plans -------------------------------------------------------------------------

TEST(SessionPlan, TheSameSessionPlansTheSameTrialsAndAnotherDiffers) {
    const Protocol p = load_protocol_text(kProtocol, "/x/p.toml");
    const SessionPlan a = plan_session(p, "P03", 3, 1), again = plan_session(p, "P03", 3, 1);
    const SessionPlan other = plan_session(p, "P04", 3, 1);
    ASSERT_EQ(a.trials.size(), again.trials.size());
    // warm-up 2 + a 2x2x2 = 8 + staircase 6 (max_trials) + c 2
    EXPECT_EQ(a.trials.size(), 18u);
    bool differs = false;
    for (std::size_t k = 0; k < a.trials.size(); ++k) {
        EXPECT_EQ(a.trials[k].comparison, again.trials[k].comparison);
        EXPECT_EQ(a.trials[k].comparison_first, again.trials[k].comparison_first);
        differs = differs || a.trials[k].comparison_first != other.trials[k].comparison_first ||
                  a.trials[k].comparison != other.trials[k].comparison;
    }
    EXPECT_NE(a.seed, other.seed);
    EXPECT_TRUE(differs) << "another participant's random decisions differ somewhere";
    // practice first, then the Latin square row 3 of 3 blocks (odd: 6 rows): row 3 is row 0 mirrored
    EXPECT_EQ(a.block_order.front(), "warm-up");
    const std::vector<int> row = latin_square_row(3, 3);
    const std::vector<std::string> main = {"a", "b", "c"};
    for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(a.block_order[k + 1], main[static_cast<std::size_t>(row[k])]);
    // the sequential block keeps its order; its break falls after every third trial
    std::vector<const PlannedTrial*> block_a;
    for (const PlannedTrial& t : a.trials)
        if (t.block == "a") block_a.push_back(&t);
    ASSERT_EQ(block_a.size(), 8u);
    EXPECT_EQ(block_a[0]->comparison[1].second.text, "force");
    EXPECT_EQ(block_a[1]->comparison[1].second.text, "constraint");
    EXPECT_TRUE(block_a[2]->break_after);
    EXPECT_TRUE(block_a[5]->break_after);
    EXPECT_FALSE(block_a[7]->break_after) << "no break after a block's last trial";
    for (const PlannedTrial& t : a.trials) EXPECT_EQ(t.adaptive, t.block == "b");
    EXPECT_THROW(plan_session(p, "Jane Doe", 0, 1), std::invalid_argument) << "pseudonymous ids only";
    EXPECT_EQ(participant_index_of("P07"), 7);
    EXPECT_EQ(participant_index_of("anon"), -1);
}

TEST(SessionPlan, TheShippedProtocolPlansFromTheCommandLine) {
    const test::CliResult r =
        test::run_cli("trials plan " + std::string(OPH_ASSET_DIR) + "/protocols/stiffness-jnd.toml --participant P02 --json");
    ASSERT_EQ(r.status, 0) << r.out;
    const nlohmann::json j = nlohmann::json::parse(r.out.substr(r.out.find('{')));  // after the text on stderr
    EXPECT_EQ(j.at("study"), "stiffness-jnd");
    EXPECT_EQ(j.at("participant_index"), 2);
    // practice 2 + constant stimuli 7 x 8 + staircase 80 + QUEST 40
    EXPECT_EQ(j.at("planned_trials"), 178);
    EXPECT_EQ(j.at("block_order").at(0), "practice");
    int first = 0;
    for (const auto& t : j.at("trials")) first += t.at("comparison_first").get<bool>() ? 1 : 0;
    EXPECT_GT(first, 55);  // two intervals in a random order: 89 +- 5 sigma of 178 coin flips
    EXPECT_LT(first, 123);
    // the magnitude-estimation example: practice 2 + 5 levels x 6, one interval each
    const test::CliResult me = test::run_cli("trials plan " + std::string(OPH_ASSET_DIR) +
                                             "/protocols/stiffness-magnitude.toml --participant P02 --json");
    ASSERT_EQ(me.status, 0) << me.out;
    const nlohmann::json mj = nlohmann::json::parse(me.out.substr(me.out.find('{')));
    EXPECT_EQ(mj.at("planned_trials"), 32);
    for (const auto& t : mj.at("trials")) EXPECT_EQ(t.at("procedure"), "magnitude-estimation");
    const test::CliResult bad = test::run_cli("trials plan " + std::string(OPH_ASSET_DIR) +
                                              "/protocols/stiffness-jnd.toml --participant anon");
    EXPECT_EQ(bad.status, 2) << bad.out;
    EXPECT_NE(bad.out.find("--participant-index"), std::string::npos) << bad.out;
}

}  // namespace
}  // namespace oph::trials
