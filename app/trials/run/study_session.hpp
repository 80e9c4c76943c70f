// One participant's session, trial by trial, on disk (issue 14; docs/trials.md): the state
// that `trials run` (a simulated observer) and the app's study mode (a person) share.
//
// Opening it creates DIR/<study>/sub-<ID>/ses-<N>/ with the whole plan in session.json before
// trial 1, or resumes a saved one: session.json must be this plan's (never overwritten), the
// saved rows of trials.csv are checked against the plan one by one, the adaptive tracks
// (staircase, QUEST) are rebuilt from their answers, and the next trial is the first without
// a done or skipped row (an interrupted trial runs again). Then, for each trial: its
// intervals (settings and log paths, in the order presented), and one call that saves the
// answer as a row (fsynced) and moves on. A trial may be aborted (the experimenter's
// "repeat"): its attempt gets a row with status aborted and the same trial runs again, its
// logs kept under another name. Every event goes to events.jsonl as it happens.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "app/trials/adaptive.hpp"
#include "app/trials/run/observer.hpp"
#include "app/trials/run/session_files.hpp"
#include "app/trials/session_plan.hpp"

namespace oph::trials {

/// What session.json says about how the session is run.
struct SessionSetup {
    std::string out_dir;             ///< DIR
    std::string experimenter;
    std::string device = "simulated observer";  ///< the device kind, or "simulated observer"
    std::string device_detail;       ///< e.g. the SPIDAR-G6 frame and its calibration
    std::optional<ObserverParams> observer;  ///< a simulated participant's parameters
    double haptic_rate_hz = 1000.0;
    double log_rate_hz = 1000.0;     ///< the servo logs' rows per second
};

/// One interval of the current trial, as presented.
struct IntervalSpec {
    Setting setting;                 ///< what it presents
    bool comparison = true;          ///< the comparison (else the reference)
    std::string log_path;            ///< servo/trial-NNNN[-rA]-intK.csv
};

/// The answer to a trial and what its intervals felt like.
struct TrialAnswer {
    Felt comparison, reference;      ///< reference: two intervals only
    int chosen = 0;                  ///< two intervals: 1 or 2, the interval judged stiffer
    double magnitude = 0.0;          ///< one interval: the number given (> 0)
    double rt_s = 0.0;               ///< the response time (s): from the prompt to the answer
    unsigned long overruns = 0;      ///< haptic ticks that overran their period
};

class StudySession {
public:
    /// Opens or resumes; std::runtime_error naming the file, line and field for an unwritable
    /// DIR (before trial 1), a session.json of another plan (or device, or observer: a pilot
    /// and a person never share a session), or a saved row that disagrees. A resumed session
    /// keeps session.json as it was started; each opening's experimenter and software commit
    /// go to its start or resume event.
    StudySession(const Protocol& protocol, const SessionPlan& plan, const SessionSetup& setup);
    ~StudySession();
    StudySession(const StudySession&) = delete;
    StudySession& operator=(const StudySession&) = delete;

    const std::string& dir() const { return dir_; }
    const Protocol& protocol() const { return protocol_; }
    const SessionPlan& plan() const { return plan_; }
    int planned() const { return static_cast<int>(plan_.trials.size()); }
    bool complete() const { return next_ >= planned(); }
    /// The trial to run next (planned() when complete).
    int current() const { return next_; }
    const PlannedTrial& trial() const;
    /// Attempts of the current trial aborted so far (its logs are named -rA- from the first repeat).
    int attempt() const;
    int done() const { return done_; }
    int skipped() const { return skipped_; }
    int aborted() const { return aborted_; }
    /// The first trial this opening runs, when the session had been opened before; else -1.
    int resumed_at() const { return resumed_at_; }

    /// An adaptive trial whose track has finished: writes its skipped row, moves on and
    /// returns true. False (nothing written) for any other trial.
    bool skip_if_finished();
    /// The current trial's intervals in the order presented (its adaptive level set).
    std::vector<IntervalSpec> intervals() const;
    /// The level of the current adaptive trial (NaN for others).
    double level() const;
    /// The protocol's scene with `setting` applied, as an interval presents it.
    haptics::HapticScene scene_for(const Setting& setting) const;

    /// Saves the answer to the current trial as its done row (fsynced), updates its adaptive
    /// track, and moves on; the session's state becomes complete after the last trial.
    /// std::invalid_argument for an answer of the wrong kind (a choice for one interval).
    void answer(const TrialAnswer& a);
    /// The current attempt aborted (`reason` to events.jsonl): an aborted row, the same trial next.
    void abort_trial(const std::string& reason);
    /// A timestamped note in events.jsonl (the experimenter's).
    void note(const std::string& text);
    /// An event with no data: "pause", "unpause", "break_start", "break_end".
    void event(const std::string& name);
    /// Ends the session before its last trial: state "aborted" (running it again resumes).
    void abort_session(const std::string& reason);

private:
    void replay_row(const std::vector<std::string>& cols, const std::string& where);
    void write_row(const PlannedTrial& t, const Setting& comparison, const std::string& status, double level,
                   const TrialAnswer* a, const std::string& chose, const std::string& correct, double estimate);
    void write_state(const std::string& state);
    Setting comparison_now() const;

    Protocol protocol_;
    SessionPlan plan_;
    SessionSetup setup_;
    std::string dir_;
    haptics::HapticScene scene_;
    std::map<std::string, AdaptiveTrack> tracks_;
    std::unique_ptr<LineFile> events_, trials_;
    std::unique_ptr<nlohmann::ordered_json> saved_;  ///< a resumed session's session.json, as started
    std::map<int, int> aborted_attempts_;  ///< trial index -> aborted attempts
    int next_ = 0;
    int done_ = 0, skipped_ = 0, aborted_ = 0;
    int resumed_at_ = -1;
};

/// The trials.csv columns, in order.
const std::vector<std::string>& trial_columns();

}  // namespace oph::trials
