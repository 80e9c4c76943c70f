// The app's study mode without the window (app/study_mode/study_controller.hpp): a person's
// session through the live loop in lockstep, the mouse pressing the paper box through the
// simulated SPIDAR-G6. Each interval presents its setting (the stiffer box is felt
// stiffer), is logged at 1 kHz and replays to 0 N, keys out of turn do nothing, a break
// waits where the protocol puts it, a repeated trial leaves an aborted row, and the response
// time is the clock's.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/core/app_core.hpp"
#include "app/study_mode/study_controller.hpp"
#include "app/trials/run/study_session.hpp"
#include "haptics/scene/haptic_scene.hpp"
#include "tests/support/cli_runner.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/support/trials_csv.hpp"

namespace oph::app {
namespace {

namespace fs = std::filesystem;

const char* kProtocol = R"(
[study]
id = "live"
scene = "paper-box"

[[block]]
name = "pairs"
break_every = 1
reference = { stiffness = 0.5 }
  [block.factors]
  stiffness = [0.3, 0.7]

[[block]]
name = "numbers"
procedure = "magnitude-estimation"
  [block.factors]
  stiffness = [0.6]
)";

/// The participant's hand: from the grip's home down 5 mm into the box's top and back up,
/// 0.6 s in all, one physics step (10 ms) at a time.
void press(AppCore& core, StudyController& c) {
    const Vec3 home = core.grip_home_m();
    const double top = core.rest_bounds_m().hi.y();
    for (int k = 0; k <= 60; ++k) {
        const double s = k <= 30 ? k / 30.0 : (60 - k) / 30.0;  // down, then up
        const double y = home.y() + s * (top - 0.005 - home.y());
        core.mouse_target().set(Vec3(home.x(), y, home.z()));
        core.advance(1);
        c.poll();
    }
}


TEST(StudyMode, APersonsSessionThroughTheLiveLoop) {
    test::TempDir d("study_mode");
    const trials::Protocol p = trials::load_protocol_text(kProtocol, (d.path / "live.toml").string());
    const trials::SessionPlan plan = trials::plan_session(p, "P01", 0, 1);
    trials::SessionSetup setup;
    setup.out_dir = d.path.string();
    setup.device = "spidar-sim";
    trials::StudySession session(p, plan, setup);
    AppCore core(Runtime::Lockstep);
    core.set_measure_timing(false);
    const AppParams base = AppCore::defaults_for(p.scene);
    core.load(base);
    double clock = 100.0;
    StudyController c(core, session, base, [&] { return clock; });

    EXPECT_EQ(c.stage(), StudyStage::Ready);
    EXPECT_NE(c.prompt().find("Trial 1 of 3"), std::string::npos) << c.prompt();
    EXPECT_FALSE(c.choose(1)) << "no question yet";
    EXPECT_FALSE(c.give_magnitude(3.0));
    // trial 0: two intervals, a choice, then the protocol's break
    ASSERT_TRUE(c.press_space());
    EXPECT_EQ(c.stage(), StudyStage::Interval);
    EXPECT_TRUE(core.recording());
    core.advance(5);
    c.poll();
    EXPECT_FALSE(c.press_space()) << "nothing touched yet: the interval goes on";
    EXPECT_NE(c.prompt().find("Press the object first"), std::string::npos) << c.prompt();
    press(core, c);
    ASSERT_TRUE(c.press_space());
    EXPECT_EQ(c.interval(), 1);
    EXPECT_NE(c.prompt().find("Interval 2 of 2"), std::string::npos) << c.prompt();
    press(core, c);
    ASSERT_TRUE(c.press_space());
    EXPECT_EQ(c.stage(), StudyStage::Respond);
    EXPECT_FALSE(core.recording());
    EXPECT_FALSE(c.choose(3));
    EXPECT_FALSE(c.give_magnitude(2.0)) << "two intervals: a choice, not a number";
    // while the question is asked the object renders no force: nothing felt goes unrecorded
    press(core, c);
    EXPECT_LT(core.plots().force_N.max(), 1e-8f);
    EXPECT_EQ(core.params().coupling.kind, CouplingDesc::Kind::None);
    clock += 1.0;
    c.set_paused(true);
    clock += 30.0;  // a pause in the question does not count in the response time
    EXPECT_FALSE(c.choose(2)) << "paused";
    c.set_paused(false);
    clock += 0.25;
    ASSERT_TRUE(c.choose(2));
    EXPECT_EQ(c.stage(), StudyStage::Break);
    EXPECT_FALSE(c.choose(1));
    ASSERT_TRUE(c.press_space());
    EXPECT_EQ(c.stage(), StudyStage::Ready);
    // trial 1: repeated by the experimenter in its first interval, then run again
    ASSERT_TRUE(c.press_space());
    press(core, c);
    c.repeat_trial();
    EXPECT_EQ(c.stage(), StudyStage::Ready);
    EXPECT_EQ(session.current(), 1);
    EXPECT_EQ(session.attempt(), 1);
    ASSERT_TRUE(c.press_space());
    press(core, c);
    ASSERT_TRUE(c.press_space());
    press(core, c);
    ASSERT_TRUE(c.press_space());
    c.note("pressed hard");
    ASSERT_TRUE(c.choose(1));
    // trial 2: one interval, a number
    ASSERT_TRUE(c.press_space());  // no break after the last of a block's trials (break_every: not after the last)
    press(core, c);
    ASSERT_TRUE(c.press_space());
    EXPECT_NE(c.prompt().find("Type a number"), std::string::npos) << c.prompt();
    EXPECT_FALSE(c.choose(1));
    EXPECT_FALSE(c.give_magnitude(-1.0));
    ASSERT_TRUE(c.give_magnitude(42.0));
    EXPECT_EQ(c.stage(), StudyStage::Complete);

    const fs::path dir = session.dir();
    const auto rows = test::trial_rows(dir / "trials.csv");
    ASSERT_EQ(rows.size(), 4u);  // 3 trials and the aborted attempt
    EXPECT_EQ(rows[1][20], "aborted");
    EXPECT_EQ(rows[0][12], "1.25") << "the response time: from the question to the answer";
    // each done row felt its press (N, m), and the 0.7 box stiffer than the 0.3 one
    double felt_03 = 0.0, felt_07 = 0.0;
    for (const auto& r : rows) {
        if (r[20] != "done") continue;
        const double force = std::stod(r[13]), deflection = std::stod(r[14]);
        EXPECT_GT(force, 0.05) << r[5];
        EXPECT_GT(deflection, 0.5e-3) << r[5];
        EXPECT_LT(deflection, 6.5e-3) << r[5];
        if (r[5] == "stiffness=0.3") felt_03 = force / deflection;
        if (r[5] == "stiffness=0.7") felt_07 = force / deflection;
    }
    EXPECT_GT(felt_07, 1.2 * felt_03) << "each interval presented its own setting";
    EXPECT_EQ(rows[3][9], "42");
    // every interval's log is whole, the aborted attempt's kept beside it, and a lockstep log
    // replays to the newton
    for (const char* name : {"trial-0000-int1", "trial-0000-int2", "trial-0001-int1" /* the aborted attempt */,
                             "trial-0001-r1-int1", "trial-0001-r1-int2", "trial-0002-int1"}) {
        EXPECT_TRUE(fs::exists(dir / "servo" / (std::string(name) + ".json"))) << name;
    }
    const test::CliResult r = test::run_cli("replay " + (dir / "servo" / "trial-0000-int2.csv").string() + " --json");
    ASSERT_EQ(r.status, 0) << r.out;
    const nlohmann::json j = test::json_line(r.out);
    EXPECT_EQ(j.at("max_force_diff_N").get<double>(), 0.0) << r.out;
    EXPECT_GT(j.at("ticks").get<int>(), 500);
    EXPECT_EQ(nlohmann::json::parse(std::ifstream(dir / "session.json")).at("state"), "complete");
}

TEST(StudyMode, ResumesAnInterruptedSessionAtItsTrialAndTheExperimentersControlsAreLogged) {
    test::TempDir d("study_mode_resume");
    const trials::Protocol p = trials::load_protocol_text(kProtocol, (d.path / "live.toml").string());
    const trials::SessionPlan plan = trials::plan_session(p, "P02", 0, 1);
    trials::SessionSetup setup;
    setup.out_dir = d.path.string();
    AppCore core(Runtime::Lockstep);
    const AppParams base = AppCore::defaults_for(p.scene);
    core.load(base);
    {
        trials::StudySession session(p, plan, setup);
        StudyController c(core, session, base);
        c.press_space();
        press(core, c);
        c.set_paused(true);
        EXPECT_TRUE(c.paused());
        EXPECT_TRUE(core.paused());
        EXPECT_FALSE(c.press_space()) << "paused: the participant's keys do nothing";
        c.set_paused(false);
        // the app closes mid-interval: the attempt is saved as aborted, its log closed whole
    }
    EXPECT_FALSE(core.recording());
    trials::StudySession session(p, plan, setup);
    EXPECT_EQ(session.current(), 0);
    EXPECT_EQ(session.attempt(), 1) << "the next attempt's logs get new names";
    EXPECT_EQ(session.resumed_at(), 0);
    StudyController c(core, session, base);
    EXPECT_EQ(c.stage(), StudyStage::Ready);
    c.abort_session("the participant had to leave");
    EXPECT_EQ(c.stage(), StudyStage::Aborted);
    EXPECT_FALSE(c.press_space());
    std::ifstream ev(fs::path(session.dir()) / "events.jsonl");
    std::vector<std::string> kinds;
    for (std::string line; std::getline(ev, line);) kinds.push_back(nlohmann::json::parse(line).at("event"));
    const std::vector<std::string> expected{"start", "pause", "unpause", "trial_aborted", "resume", "session_aborted"};
    EXPECT_EQ(kinds, expected);
}

}  // namespace
}  // namespace oph::app
