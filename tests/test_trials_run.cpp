// Running a study session (app/trials/run/): the simulated observer's answers against
// Weber's law, the session's files (every planned trial once, in order; the plan on disk
// before trial 1), resume after a crash at every stage and after a SIGKILL, a torn last
// line, and refusals: an unwritable --out before trial 1, a saved session of another plan.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/trials/run/session_files.hpp"
#include "app/trials/run/session_runner.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/support/cli_runner.hpp"

namespace oph::trials {
namespace {

namespace fs = std::filesystem;

// A small study on the paper box: 2 practice trials, 2 levels x 2 repeats, a staircase of at
// most 6 trials (finished after 3 with 1 reversal, or at 6), 3 QUEST trials and 2 magnitude
// estimates.
const char* kSmall = R"(
[study]
id = "small"
version = 1
scene = "paper-box"
coupling = "constraint"

[[block]]
name = "practice"
practice = true
intervals = 2
reference = { stiffness = 0.5 }
  [block.factors]
  stiffness = [0.3, 0.7]

[[block]]
name = "main"
repeats = 2
intervals = 2
reference = { stiffness = 0.5 }
  [block.factors]
  stiffness = [0.4, 0.6]

[[block]]
name = "stairs"
procedure = "staircase"
parameter = "stiffness"
intervals = 2
reference = { stiffness = 0.5 }
  [block.staircase]
  start = 0.7
  min = 0.5
  max = 0.9
  step_sizes = [0.1]
  n_reversals = 1
  n_trials = 3
  max_trials = 6

[[block]]
name = "quest"
procedure = "quest"
parameter = "stiffness"
reference = { stiffness = 0.5 }
  [block.quest]
  start = 0.7
  max = 0.9
  n_trials = 3

[[block]]
name = "magnitudes"
procedure = "magnitude-estimation"
  [block.factors]
  stiffness = [0.4, 0.6]
)";

/// A fresh folder for one test.
struct Dir : test::TempDir {
    explicit Dir(const std::string& name) : test::TempDir("trials_run_" + name) {}
};

Protocol small_protocol(const Dir& d) {
    const fs::path file = d.path / "small.toml";
    std::ofstream(file) << kSmall;
    return load_protocol(file.string());
}

std::vector<std::string> lines_of(const fs::path& p) {
    std::ifstream in(p);
    std::vector<std::string> out;
    for (std::string l; std::getline(in, l);) out.push_back(l);
    return out;
}

/// trials.csv rows without the wall-clock column (the last), for comparing runs.
std::vector<std::string> rows_without_time(const fs::path& csv) {
    std::vector<std::string> out;
    for (const std::string& l : lines_of(csv)) out.push_back(l.substr(0, l.rfind(',')));
    return out;
}

RunSettings settings_for(const fs::path& out) {
    RunSettings rs;
    rs.out_dir = out.string();
    rs.observer.weber = 0.15;
    rs.observer.seed = 7;
    return rs;
}

TEST(Observer, ChoosesTheStifferAsWebersLawPredicts) {
    // two estimates with relative noise W: P(correct) = Phi((K2 - K1) / (W sqrt(K1^2 + K2^2)))
    SimulatedObserver o({0.15, 11});
    Felt a, b;
    a.stiffness_N_per_m = 100.0;
    b.stiffness_N_per_m = 120.0;
    int correct = 0;
    const int n = 20000;
    for (int t = 0; t < n; ++t) correct += o.choose_stiffer(a, b, t) == 2;
    const double expected = 0.5 * std::erfc(-(20.0 / (0.15 * std::hypot(100.0, 120.0))) / std::sqrt(2.0));
    EXPECT_NEAR(static_cast<double>(correct) / n, expected, 0.015) << "expected " << expected;
    // the same trial always gets the same answer (a resumed session answers the same)
    for (int t = 0; t < 50; ++t) EXPECT_EQ(o.choose_stiffer(a, b, t), o.choose_stiffer(a, b, t));
    // with almost no noise the stiffer one is always chosen, in either order
    SimulatedObserver sharp({1e-6, 1});
    for (int t = 0; t < 100; ++t) {
        EXPECT_EQ(sharp.choose_stiffer(a, b, t), 2);
        EXPECT_EQ(sharp.choose_stiffer(b, a, t), 1);
    }
    EXPECT_THROW(parse_observer("weber=0"), std::invalid_argument);
    EXPECT_THROW(parse_observer("weber=0.1,speed=3"), std::invalid_argument);
    EXPECT_EQ(parse_observer("weber=0.2,seed=9").seed, 9u);
}

TEST(Observer, FeelsAStifferBoxAsStiffer) {
    const haptics::HapticScene box = haptics::find_haptic_scene("paper-box");
    const Felt soft = feel_interval(scene_with(box, "constraint", {{"stiffness", Level{0.3, ""}}}), "");
    const Felt hard = feel_interval(scene_with(box, "constraint", {{"stiffness", Level{0.7, ""}}}), "");
    EXPECT_GT(soft.peak_force_N, 0.05);
    EXPECT_GT(soft.peak_deflection_m, 0.5e-3);
    EXPECT_LT(soft.peak_deflection_m, 6.5e-3);  // less than the 5 mm press plus the proxy's radius
    EXPECT_GT(hard.stiffness_N_per_m, 1.2 * soft.stiffness_N_per_m);
}

TEST(TrialsRun, WritesEveryPlannedTrialOnceWithThePlanFirst) {
    Dir d("files");
    const Protocol p = small_protocol(d);
    const SessionPlan plan = plan_session(p, "P01", 1, 1);
    const RunSettings rs = settings_for(d.path / "out");
    bool plan_on_disk_before_trial_1 = false;
    const SessionOutcome r = run_session(p, plan, rs, [&](int i) {
        if (i == 0) {
            std::ifstream in(fs::path(session_dir(rs.out_dir, "small", "P01", 1)) / "session.json");
            const nlohmann::json j = nlohmann::json::parse(in);
            plan_on_disk_before_trial_1 = j.at("state") == "running" && j.at("trials").size() == plan.trials.size();
        }
    });
    EXPECT_TRUE(plan_on_disk_before_trial_1);
    ASSERT_TRUE(r.complete);
    const fs::path dir = r.dir;
    EXPECT_EQ(dir, d.path / "out" / "small" / "sub-P01" / "ses-1");
    std::ifstream in(dir / "session.json");
    const nlohmann::json j = nlohmann::json::parse(in);
    EXPECT_EQ(j.at("state"), "complete");
    EXPECT_EQ(j.at("planned_trials"), plan.trials.size());
    const std::vector<std::string> rows = lines_of(dir / "trials.csv");
    ASSERT_EQ(rows.size(), plan.trials.size() + 1);
    int done = 0;
    for (std::size_t k = 1; k < rows.size(); ++k) {
        const std::vector<std::string> c = split_csv(rows[k]);
        ASSERT_EQ(c.size(), trial_columns().size());
        EXPECT_EQ(c[0], std::to_string(k - 1));
        EXPECT_EQ(c[1], plan.trials[k - 1].block);
        const std::string& status = c[c.size() - 2];
        EXPECT_TRUE(status == "done" || status == "skipped") << rows[k];
        if (status != "done") continue;
        ++done;
        // every interval's log and sidecar is there, and the answer is one of them (two
        // intervals) or a positive magnitude (one)
        const bool magnitude = c[4] == "magnitude-estimation";
        for (int interval = 1; interval <= (magnitude ? 1 : 2); ++interval) {
            char name[64];
            std::snprintf(name, sizeof name, "trial-%04zu-int%d", k - 1, interval);
            EXPECT_TRUE(fs::exists(dir / "servo" / (std::string(name) + ".csv"))) << name;
            EXPECT_TRUE(fs::exists(dir / "servo" / (std::string(name) + ".json"))) << name;
        }
        if (magnitude) {
            EXPECT_GT(std::stod(c[9]), 0.0) << rows[k];
        } else {
            EXPECT_TRUE(c[9] == "1" || c[9] == "2") << rows[k];
        }
        if (c[4] == "quest") {
            EXPECT_GT(std::stod(c[17]), 0.5) << "QUEST's estimate, above the reference: " << rows[k];
        }
        EXPECT_GT(std::stod(c[13]), 0.05) << "the comparison was really pressed: " << rows[k];
    }
    EXPECT_EQ(done, r.done);
    EXPECT_GE(done, 2 + 4 + 3 + 3 + 2);  // practice, constant stimuli, the staircase's first 3, QUEST, magnitudes
    EXPECT_EQ(r.done + r.skipped, static_cast<int>(plan.trials.size()));
    // the events: a start, one line per trial run, a complete
    const std::vector<std::string> events = lines_of(dir / "events.jsonl");
    EXPECT_NE(events.front().find("\"start\""), std::string::npos);
    EXPECT_NE(events.back().find("\"complete\""), std::string::npos);
    // a second run of a complete session runs nothing and changes nothing
    const std::vector<std::string> before = lines_of(dir / "trials.csv");
    EXPECT_TRUE(run_session(p, plan, rs).complete);
    EXPECT_EQ(lines_of(dir / "trials.csv"), before);
}

// A crash after any trial (here: an exception from the after-trial hook, the process
// carrying on as a fresh run would) and a torn last line: the resumed session ends with the
// same rows as one never interrupted.
TEST(TrialsRun, ResumesAfterACrashAtEveryStageWithTheSameRows) {
    Dir d("resume");
    const Protocol p = small_protocol(d);
    const SessionPlan plan = plan_session(p, "P02", 2, 1);
    const RunSettings whole = settings_for(d.path / "whole");
    const fs::path whole_csv = fs::path(run_session(p, plan, whole).dir) / "trials.csv";
    const std::vector<std::string> expected = rows_without_time(whole_csv);
    for (int stop = 0; stop + 1 < static_cast<int>(plan.trials.size()); ++stop) {
        SCOPED_TRACE("crash after trial " + std::to_string(stop));
        const RunSettings rs = settings_for(d.path / ("cut" + std::to_string(stop)));
        EXPECT_THROW(run_session(p, plan, rs,
                                 [stop](int i) {
                                     if (i == stop) throw std::runtime_error("crash");
                                 }),
                     std::runtime_error);
        const fs::path csv = fs::path(session_dir(rs.out_dir, "small", "P02", 1)) / "trials.csv";
        if (stop % 3 == 1) std::ofstream(csv, std::ios::app) << "99,torn";  // a write cut short
        const SessionOutcome r = run_session(p, plan, rs);
        EXPECT_TRUE(r.complete);
        EXPECT_EQ(r.resumed_at, stop + 1);
        EXPECT_EQ(rows_without_time(csv), expected);
    }
}

// A trial's tick log replays to the newton: its sidecar holds the interval's solver (the
// stiffness of the setting, not the scene file's), so `replay` steps what was felt. With the
// solvers taken out of the sidecar the same log replays with the scene's own stiffness, and
// its forces differ: the check has teeth.
TEST(TrialsRun, AReplayOfATrialsLogRendersItsLoggedForcesExactly) {
    Dir d("replay");
    const Protocol p = small_protocol(d);
    RunSettings rs = settings_for(d.path / "out");
    ASSERT_TRUE(run_session(p, plan_session(p, "P01", 1, 1), rs).complete);
    const fs::path servo = fs::path(session_dir(rs.out_dir, "small", "P01", 1)) / "servo";
    for (const char* name : {"trial-0000-int1", "trial-0000-int2", "trial-0005-int1"}) {
        const test::CliResult r = test::run_cli("replay " + (servo / (std::string(name) + ".csv")).string() + " --json");
        ASSERT_EQ(r.status, 0) << r.out;
        const nlohmann::json j = nlohmann::json::parse(r.out.substr(r.out.find("\n{") + 1));
        EXPECT_GT(j.at("ticks").get<int>(), 1000) << name;
        EXPECT_EQ(j.at("max_force_diff_N").get<double>(), 0.0) << name << ": " << r.out;
        EXPECT_EQ(j.at("mode"), "lockstep");
    }
    // the practice trial's interval whose stiffness (0.3, 0.5 or 0.7) is not the scene's own,
    // without its recorded solver
    const double own = haptics::find_haptic_scene("paper-box").objects.front().solver.stiffness;
    fs::path sidecar;
    nlohmann::json side;
    for (const char* name : {"trial-0000-int1.json", "trial-0000-int2.json"}) {
        nlohmann::json j = nlohmann::json::parse(std::ifstream(servo / name));
        ASSERT_EQ(j.at("oph").at("solvers").size(), 1u);
        if (j.at("oph").at("solvers")[0].at("stiffness").get<double>() != own) {
            sidecar = servo / name;
            side = j;
        }
    }
    ASSERT_FALSE(sidecar.empty()) << "the practice pair is 0.3 or 0.7 against 0.5: one differs from " << own;
    side["oph"].erase("solvers");
    std::ofstream(sidecar) << side.dump(2);
    const std::string csv = sidecar.string().substr(0, sidecar.string().size() - 5) + ".csv";
    const test::CliResult old = test::run_cli("replay " + csv + " --json");
    ASSERT_EQ(old.status, 0) << old.out;
    const nlohmann::json oj = nlohmann::json::parse(old.out.substr(old.out.find("\n{") + 1));
    EXPECT_GT(oj.at("max_force_diff_N").get<double>(), 1e-3) << "the scene's own stiffness feels different";
}

// The observer pilots through the simulated SPIDAR-G6 in its simulated hand: every trial
// runs, session.json names the device, and an interval's log (the hand's readings) replays
// to 0 N. Real hardware is no observer's device.
TEST(TrialsRun, TheObserverPressesThroughTheSimulatedSpidar) {
    Dir d("spidar");
    small_protocol(d);
    const std::string args = "trials run " + (d.path / "small.toml").string() +
                             " --participant P08 --observer weber=0.15,seed=7 --out " + (d.path / "out").string();
    const test::CliResult r = test::run_cli(args + " --device spidar-sim");
    ASSERT_EQ(r.status, 0) << r.out;
    const fs::path dir = fs::path(session_dir((d.path / "out").string(), "small", "P08", 1));
    const nlohmann::json j = nlohmann::json::parse(std::ifstream(dir / "session.json"));
    EXPECT_EQ(j.at("device"), "simulated observer via spidar-sim");
    EXPECT_EQ(j.at("state"), "complete");
    const nlohmann::json side = nlohmann::json::parse(std::ifstream(dir / "servo" / "trial-0000-int1.json"));
    EXPECT_EQ(side.at("oph").at("device"), "spidar-sim");
    const test::CliResult replay = test::run_cli("replay " + (dir / "servo" / "trial-0000-int1.csv").string() + " --json");
    ASSERT_EQ(replay.status, 0) << replay.out;
    EXPECT_EQ(test::json_line(replay.out).at("max_force_diff_N").get<double>(), 0.0) << replay.out;
    const test::CliResult hardware = test::run_cli(args + " --device spidar");
    EXPECT_EQ(hardware.status, 2) << hardware.out;
    EXPECT_NE(hardware.out.find("trajectory, hand, spidar-sim"), std::string::npos) << hardware.out;
}

TEST(TrialsRun, RefusesAnotherPlansSessionAndARowThatDisagrees) {
    Dir d("refuse");
    const Protocol p = small_protocol(d);
    const RunSettings rs = settings_for(d.path / "out");
    const SessionPlan plan = plan_session(p, "P03", 3, 1);
    EXPECT_THROW(run_session(p, plan, rs, [](int i) {
                     if (i == 2) throw std::runtime_error("crash");
                 }),
                 std::runtime_error);
    const fs::path dir = session_dir(rs.out_dir, "small", "P03", 1);
    // the same folder, another protocol version: never overwritten
    Protocol other = p;
    other.hash ^= 1;
    try {
        run_session(other, plan_session(other, "P03", 3, 1), rs);
        ADD_FAILURE() << "ran over another plan's session";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("protocol_hash"), std::string::npos) << e.what();
    }
    // a saved row whose condition is not the plan's
    std::vector<std::string> rows = lines_of(dir / "trials.csv");
    ASSERT_GE(rows.size(), 3u);
    const std::size_t at = rows[2].find("stiffness=");
    rows[2].replace(at, rows[2].find(',', at) - at, "stiffness=0.123");
    std::ofstream out(dir / "trials.csv");
    for (const std::string& r : rows) out << r << "\n";
    out.close();
    try {
        run_session(p, plan, rs);
        ADD_FAILURE() << "resumed over a row that disagrees with the plan";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("trials.csv:3"), std::string::npos) << e.what();
    }
}

TEST(TrialsRun, AnUnwritableOutFailsBeforeTrialOne) {
    Dir d("unwritable");
    const Protocol p = small_protocol(d);
    const fs::path file = d.path / "a-file";
    std::ofstream(file) << "x";
    const RunSettings rs = settings_for(file / "under-a-file");
    bool ran = false;
    try {
        run_session(p, plan_session(p, "P04", 4, 1), rs, [&](int) { ran = true; });
        ADD_FAILURE() << "no error";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("cannot create"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("under-a-file"), std::string::npos) << e.what();
    }
    EXPECT_FALSE(ran);
}

/// The CLI with its file size limited to `blocks` x 512 bytes (the shell's ulimit -f) and
/// SIGXFSZ ignored, so a write past the limit fails with EFBIG as a full disk fails with
/// ENOSPC: a write that the kernel refuses.
test::CliResult run_cli_with_file_limit(int blocks, const std::string& args) {
    const std::string cmd = "ulimit -f " + std::to_string(blocks) + "; trap '' XFSZ; exec " + std::string(OPH_CLI_PATH) +
                            " " + args + " 2>&1";
    test::CliResult r;
    FILE* pipe = popen(cmd.c_str(), "r");
    if (!pipe) return r;
    char buf[4096];
    while (std::fgets(buf, sizeof buf, pipe)) r.out += buf;
    const int status = pclose(pipe);
    r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
}

// A disk that refuses writes: the session fails with the file and the system's reason
// named, before the trial whose data it could not keep is counted, and loses nothing. With
// room again, the same command runs every planned trial exactly once.
TEST(TrialsRun, AFullDiskFailsLoudlyAndLosesNothing) {
    Dir d("full");
    small_protocol(d);
    const std::string args = "trials run " + (d.path / "small.toml").string() +
                             " --participant P06 --observer weber=0.15,seed=7 --out " + (d.path / "out").string();
    const fs::path dir = fs::path(session_dir((d.path / "out").string(), "small", "P06", 1));
    // 1 KB: session.json (the whole plan) does not fit; nothing runs
    const test::CliResult tiny = run_cli_with_file_limit(2, args);
    EXPECT_EQ(tiny.status, 1) << tiny.out;
    EXPECT_NE(tiny.out.find("session.json"), std::string::npos) << tiny.out;
    EXPECT_NE(tiny.out.find("File too large"), std::string::npos) << tiny.out;
    EXPECT_FALSE(fs::exists(dir / "trials.csv")) << "no trial before the plan is safe";
    // 100 KB: the plan fits, the first interval's 1 kHz log (about 0.5 MB) does not
    const test::CliResult small = run_cli_with_file_limit(200, args);
    EXPECT_EQ(small.status, 1) << small.out;
    EXPECT_NE(small.out.find("trial-0000-int1.csv"), std::string::npos) << small.out;
    EXPECT_NE(small.out.find("File too large"), std::string::npos) << small.out;
    EXPECT_EQ(lines_of(dir / "trials.csv").size(), 1u) << "the trial whose log was lost has no row";
    // room again: the plan resumes and every trial runs once
    const test::CliResult room = test::run_cli(args);
    ASSERT_EQ(room.status, 0) << room.out;
    const std::vector<std::string> rows = lines_of(dir / "trials.csv");
    const SessionPlan plan = plan_session(load_protocol((d.path / "small.toml").string()), "P06", 6, 1);
    ASSERT_EQ(rows.size(), plan.trials.size() + 1);
    for (std::size_t k = 1; k < rows.size(); ++k) EXPECT_EQ(split_csv(rows[k])[0], std::to_string(k - 1));
}

// The command killed with SIGKILL mid-session and run again: every planned trial in
// trials.csv exactly once, the same rows as an uninterrupted session, every completed
// trial's logs intact (each log ends with its sidecar written: closed whole).
TEST(TrialsRun, SigkillMidSessionThenRunAgainLosesAndRepeatsNothing) {
    Dir d("sigkill");
    const Protocol p = small_protocol(d);
    const std::string protocol = (d.path / "small.toml").string();
    const std::string args = "trials run " + protocol + " --participant P05 --observer weber=0.15,seed=7 --out ";
    const test::CliResult whole = test::run_cli(args + (d.path / "whole").string());
    ASSERT_EQ(whole.status, 0) << whole.out;
    const fs::path whole_dir = session_dir((d.path / "whole").string(), "small", "P05", 1);
    const fs::path cut_dir = session_dir((d.path / "cut").string(), "small", "P05", 1);
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
        const std::string out = (d.path / "cut").string();
        execl(OPH_CLI_PATH, OPH_CLI_PATH, "trials", "run", protocol.c_str(), "--participant", "P05", "--observer",
              "weber=0.15,seed=7", "--out", out.c_str(), static_cast<char*>(nullptr));
        _exit(127);
    }
    // kill it once a few trials are safe on disk (header + 3 rows)
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (std::chrono::steady_clock::now() < deadline && lines_of(cut_dir / "trials.csv").size() < 4)
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    kill(child, SIGKILL);
    int status = 0;
    waitpid(child, &status, 0);
    const std::size_t rows_at_kill = lines_of(cut_dir / "trials.csv").size();
    ASSERT_GE(rows_at_kill, 4u);
    if (rows_at_kill == lines_of(whole_dir / "trials.csv").size()) GTEST_SKIP() << "the run ended before the kill";
    const test::CliResult again = test::run_cli(args + (d.path / "cut").string());
    ASSERT_EQ(again.status, 0) << again.out;
    EXPECT_NE(again.out.find("resumed at trial"), std::string::npos) << again.out;
    EXPECT_EQ(rows_without_time(cut_dir / "trials.csv"), rows_without_time(whole_dir / "trials.csv"));
    // every log of the whole run is in the resumed one, whole: as many rows (the tick
    // timing columns are wall-clock, so the bytes differ), and a sidecar that counts them
    int logs = 0;
    for (const auto& e : fs::directory_iterator(whole_dir / "servo")) {
        if (e.path().extension() != ".csv") continue;
        ++logs;
        const fs::path mine = cut_dir / "servo" / e.path().filename();
        ASSERT_TRUE(fs::exists(mine)) << mine;
        const std::size_t rows = lines_of(mine).size();
        EXPECT_EQ(rows, lines_of(e.path()).size()) << mine;
        fs::path sidecar = mine;
        sidecar.replace_extension(".json");
        std::ifstream in(sidecar);
        const nlohmann::json j = nlohmann::json::parse(in);
        EXPECT_EQ(j.at("oph").at("rows").get<std::size_t>() + 1, rows) << sidecar;
    }
    EXPECT_GT(logs, 10);
}

}  // namespace
}  // namespace oph::trials
