// The session state the observer runner and the app's study mode share
// (app/trials/run/study_session.hpp): an aborted attempt is a row of its own and the trial
// runs again under new log names, a reopened session counts the attempts and resumes at the
// repeated trial, an answer of the wrong kind is refused, and an aborted session resumes.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/trials/run/analysis.hpp"
#include "app/trials/run/study_session.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/support/trials_csv.hpp"

namespace oph::trials {
namespace {

namespace fs = std::filesystem;

const char* kTwoBlocks = R"(
[study]
id = "two-blocks"
scene = "paper-box"

[[block]]
name = "pairs"
reference = { stiffness = 0.5 }
  [block.factors]
  stiffness = [0.3, 0.7]

[[block]]
name = "numbers"
procedure = "magnitude-estimation"
  [block.factors]
  stiffness = [0.4, 0.6]
)";


TrialAnswer felt_answer(int chosen, double magnitude) {
    TrialAnswer a;
    a.chosen = chosen;
    a.magnitude = magnitude;
    a.comparison.peak_force_N = a.reference.peak_force_N = 1.0;
    a.comparison.peak_deflection_m = 0.004;
    a.reference.peak_deflection_m = 0.005;
    a.rt_s = 0.8;
    return a;
}

TEST(StudySession, AnAbortedAttemptIsARowAndTheTrialRunsAgainUnderNewLogNames) {
    test::TempDir d("study_session_abort");
    const Protocol p = load_protocol_text(kTwoBlocks, (d.path / "p.toml").string());
    const SessionPlan plan = plan_session(p, "P01", 0, 1);
    SessionSetup setup;
    setup.out_dir = d.path.string();
    setup.device = "spidar-sim";
    fs::path csv;
    {
        StudySession s(p, plan, setup);
        csv = fs::path(s.dir()) / "trials.csv";
        EXPECT_EQ(s.current(), 0);
        EXPECT_EQ(s.intervals().size(), 2u);
        EXPECT_EQ(s.intervals()[0].log_path.substr(s.intervals()[0].log_path.size() - 19), "trial-0000-int1.csv");
        s.answer(felt_answer(1, 0.0));
        EXPECT_EQ(s.current(), 1);
        s.abort_trial("the participant let go");
        EXPECT_EQ(s.current(), 1) << "the same trial again";
        EXPECT_EQ(s.attempt(), 1);
        const std::string log = s.intervals()[1].log_path;
        EXPECT_EQ(log.substr(log.size() - 22), "trial-0001-r1-int2.csv") << "the aborted attempt's logs are kept";
        EXPECT_THROW(s.answer(felt_answer(0, 0.0)), std::invalid_argument) << "two intervals: 1 or 2";
        s.note("asked for a break");
    }  // a crash here: the next opening resumes at trial 1, attempt 1
    {
        StudySession s(p, plan, setup);
        EXPECT_EQ(s.current(), 1);
        EXPECT_EQ(s.attempt(), 1);
        EXPECT_EQ(s.aborted(), 1);
        EXPECT_EQ(s.resumed_at(), 1);
        s.answer(felt_answer(2, 0.0));
        EXPECT_EQ(s.intervals().size(), 1u) << "magnitude estimation: one interval";
        EXPECT_THROW(s.answer(felt_answer(0, -3.0)), std::invalid_argument) << "a magnitude above 0";
        s.abort_session("fire alarm");
    }
    const fs::path session_json = csv.parent_path() / "session.json";
    EXPECT_EQ(nlohmann::json::parse(std::ifstream(session_json)).at("state"), "aborted");
    {
        StudySession s(p, plan, setup);  // an aborted session resumes
        EXPECT_EQ(nlohmann::json::parse(std::ifstream(session_json)).at("state"), "running");
        EXPECT_EQ(s.current(), 2);
        s.answer(felt_answer(0, 12.0));
        TrialAnswer stiffer = felt_answer(0, 20.0);
        stiffer.comparison.peak_deflection_m = 0.002;
        s.answer(stiffer);
        EXPECT_TRUE(s.complete());
    }
    const nlohmann::json j = nlohmann::json::parse(std::ifstream(session_json));
    EXPECT_EQ(j.at("state"), "complete");
    EXPECT_EQ(j.at("device"), "spidar-sim");
    EXPECT_TRUE(j.contains("software_commit"));
    const auto rows = test::trial_rows(csv);
    ASSERT_EQ(rows.size(), 5u);  // 4 trials and 1 aborted attempt
    const std::vector<std::string> index{"0", "1", "1", "2", "3"}, status{"done", "aborted", "done", "done", "done"};
    for (std::size_t k = 0; k < rows.size(); ++k) {
        EXPECT_EQ(rows[k][0], index[k]);
        EXPECT_EQ(rows[k][20], status[k]);
    }
    // the analysis counts done rows only
    const StudyAnalysis a = analyze_study(d.path.string());
    EXPECT_EQ(a.trials, 4);
    ASSERT_EQ(a.magnitudes.size(), 1u);
    EXPECT_EQ(a.magnitudes.front().trials, 2);
    // 250 N/m answered 12, 500 N/m answered 20: a = log(20 / 12) / log(2)
    EXPECT_NEAR(a.magnitudes.front().exponent, std::log(20.0 / 12.0) / std::log(2.0), 1e-9);
    // events: start, trial, abort, note, resume, trial, abort of the session, resume, ...
    std::ifstream ev(csv.parent_path() / "events.jsonl");
    std::vector<std::string> kinds;
    for (std::string line; std::getline(ev, line);) kinds.push_back(nlohmann::json::parse(line).at("event"));
    const std::vector<std::string> expected{"start", "trial", "trial_aborted", "note", "resume", "trial",
                                            "session_aborted", "resume", "trial", "trial", "complete"};
    EXPECT_EQ(kinds, expected);
}

// The disk fills while answers are saved (a child process under a file size limit, writes
// past it failing with EFBIG as a full disk fails with ENOSPC). The answer whose row could not
// be written changes nothing: the retry fails the same way; once there is room again the next
// try saves its row on a line of its own (no partial line was left), and the session reopens
// with its rows in order.
TEST(StudySession, AnAnswerTheDiskRefusedChangesNothingAndTheSessionResumes) {
    test::TempDir d("study_session_full");
    const std::string text = std::string(kTwoBlocks).replace(std::string(kTwoBlocks).find("name = \"pairs\""), 14,
                                                             "name = \"pairs\"\nrepeats = 5");
    const Protocol p = load_protocol_text(text, (d.path / "p.toml").string());
    const SessionPlan plan = plan_session(p, "P02", 0, 1);
    SessionSetup setup;
    setup.out_dir = d.path.string();
    std::string dir;
    {
        StudySession s(p, plan, setup);  // the plan, the header and the start event on disk
        dir = s.dir();
    }
    const auto csv_size = fs::file_size(fs::path(dir) / "trials.csv");
    const pid_t child = fork();
    if (child == 0) {
        signal(SIGXFSZ, SIG_IGN);
        const rlim_t limit = static_cast<rlim_t>(csv_size + 700);  // about three rows more
        const rlimit r{limit, RLIM_INFINITY};
        setrlimit(RLIMIT_FSIZE, &r);
        int code = 10;
        try {
            StudySession s(p, plan, setup);
            for (int i = 0; i < 10; ++i) {
                const int before = s.current();
                try {
                    s.answer(felt_answer(1 + i % 2, 0.0));
                } catch (const std::runtime_error& e) {
                    const bool named = std::string(e.what()).find("trials.csv") != std::string::npos;
                    if (s.current() != before || !named) _exit(11);  // moved on, or said nothing useful
                    try {
                        s.answer(felt_answer(1, 0.0));
                        _exit(12);  // the disk is still full: the retry cannot succeed
                    } catch (const std::runtime_error&) {
                    }
                    if (s.current() != before) _exit(13);
                    const rlimit room{RLIM_INFINITY, RLIM_INFINITY};  // room again, in the same run
                    setrlimit(RLIMIT_FSIZE, &room);
                    s.answer(felt_answer(2, 0.0));  // its row starts a line of its own
                    _exit(s.current() == before + 1 ? before + 1 : 15);
                }
            }
        } catch (...) {
            code = 14;
        }
        _exit(code);
    }
    int status = 0;
    waitpid(child, &status, 0);
    ASSERT_TRUE(WIFEXITED(status));
    const int stopped_at = WEXITSTATUS(status);  // the rows saved, the retried one included
    ASSERT_GE(stopped_at, 2) << "exit " << stopped_at << ": the disk filled before any row, or the test's limit is wrong";
    ASSERT_LE(stopped_at, 10) << "exit " << stopped_at;
    // room again
    StudySession s(p, plan, setup);
    EXPECT_EQ(s.current(), stopped_at);
    EXPECT_EQ(s.done(), stopped_at);
    const auto rows = test::trial_rows(fs::path(dir) / "trials.csv");
    ASSERT_EQ(rows.size(), static_cast<std::size_t>(stopped_at)) << "no partial line, no row of the refused answer";
    for (std::size_t k = 0; k < rows.size(); ++k) EXPECT_EQ(rows[k][0], std::to_string(k));
    while (!s.complete()) s.answer(felt_answer(1, 5.0 + s.current()));
    EXPECT_EQ(test::trial_rows(fs::path(dir) / "trials.csv").size(), plan.trials.size());
}

}  // namespace
}  // namespace oph::trials
