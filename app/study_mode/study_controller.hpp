// The app's study mode (issue 14): a person's session, trial by trial, through the live
// haptic loop. No GL, no ImGui: the window's panels (app/shell/study_panel.hpp) and the
// headless tests drive the same controller.
//
// Each interval loads the protocol's scene with the interval's setting into the AppCore at
// rest, recording every tick to the interval's 1 kHz log; the participant presses it as
// long as they like and ends it (SPACE). After the last interval they answer: which was
// stiffer (1 or 2), or a number for how stiff it felt. What each interval felt like (peak
// force and the deflection along the push, the observer's measure) is read back from its
// log; an interval ends only after it has touched the object. The answer goes to trials.csv at once (StudySession), and the next trial waits for
// the participant (SPACE), after a break where the protocol puts one. Between intervals and
// trials the object is shown but neither deforms nor pushes back (the coupling "none", the
// force clamped to 1 nN): nothing is felt that is not recorded.
// The experimenter may pause, repeat a trial (its attempt saved as aborted, its logs kept),
// add notes and abort the session; every action is in events.jsonl.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "app/core/app_core.hpp"
#include "app/trials/run/study_session.hpp"

namespace oph::app {

enum class StudyStage {
    Ready,      ///< the next trial waits for the participant
    Interval,   ///< an interval runs: the participant presses, then ends it
    Respond,    ///< the question is asked
    Break,      ///< a break the protocol puts here
    Complete,   ///< every planned trial is done
    Aborted,    ///< the experimenter ended the session early
};
const char* to_string(StudyStage s);

/// One upcoming trial, as the experimenter panel lists it.
struct UpcomingTrial {
    int index = 0;
    std::string block;
    std::string condition;  ///< "stiffness 0.45 vs 0.5", "QUEST level", ... ("" in blind mode)
    bool practice = false;
};

class StudyController {
public:
    /// `base`: the app's parameters for the protocol's scene (device, press options); each
    /// interval overrides its coupling and solver with the interval's setting. `now_s`: a
    /// monotonic clock in seconds (the response time's), steady_clock when empty.
    StudyController(AppCore& core, trials::StudySession& session, AppParams base,
                    std::function<double()> now_s = {});
    /// Closing mid-trial (the window closed, the app quit): the attempt is saved as aborted
    /// and its log closed whole, so a resume runs the trial again under new log names.
    ~StudyController();
    StudyController(const StudyController&) = delete;
    StudyController& operator=(const StudyController&) = delete;

    StudyStage stage() const { return stage_; }
    /// What the participant is asked to do now (one or two short lines).
    std::string prompt() const;
    /// The interval running or next (0-based), of intervals().
    int interval() const { return interval_; }
    int intervals() const;
    /// The participant's keys: SPACE (begin a trial, end an interval, end a break), 1 or 2
    /// (the choice), a number then ENTER (a magnitude). Each returns false, changing nothing,
    /// where the key means nothing now (a 3, a choice during an interval, ...).
    bool press_space();
    /// Once per frame (or step), after AppCore::poll(): notes whether the running interval
    /// has touched the object. An interval ends only once it has: SPACE before the first
    /// touch is refused and the prompt says to press first.
    void poll();
    bool choose(int interval);              ///< 1 or 2
    bool give_magnitude(double magnitude);  ///< > 0
    /// The experimenter's controls. While paused the participant's keys do nothing, and a
    /// pause during the question does not count in the response time.
    void set_paused(bool paused);
    bool paused() const { return paused_; }
    /// During an interval or the question: the attempt saved as aborted, the trial next again.
    void repeat_trial(const std::string& reason = "repeated by the experimenter");
    void note(const std::string& text);
    void abort_session(const std::string& reason = "aborted by the experimenter");

    /// Progress and what comes next (the experimenter panel).
    const trials::StudySession& session() const { return session_; }
    std::vector<UpcomingTrial> upcoming(int count, bool blind) const;
    /// The current trial's condition ("" when complete), for the experimenter unless blind.
    std::string condition_text() const;
    /// The last error (a log that could not be written): the trial was aborted, shown in red.
    const std::string& last_error() const { return error_; }

private:
    void start_interval();
    void finish_interval();
    void next_trial();
    void save(trials::TrialAnswer answer);
    AppParams params_for(const trials::Setting& setting) const;
    AppParams between() const;  ///< the object, felt as nothing
    /// A trial that cannot go on (a log or a row that could not be written): its attempt
    /// marked aborted where the disk allows, the error kept, the trial next again.
    void lose_attempt(const std::exception& e);

    AppCore& core_;
    trials::StudySession& session_;
    AppParams base_;
    std::function<double()> now_s_;
    StudyStage stage_ = StudyStage::Ready;
    bool paused_ = false;
    int interval_ = 0;
    bool touched_ = false;         ///< the running interval has been in contact
    bool untouched_warning_ = false;  ///< SPACE came before the first touch
    std::vector<trials::IntervalSpec> specs_;
    std::vector<trials::Felt> felt_;
    double asked_at_s_ = 0.0;
    double paused_at_s_ = 0.0;        ///< when the running pause began
    double paused_in_question_s_ = 0.0;  ///< pauses while the question was asked
    unsigned long overruns_ = 0;      ///< the trial's intervals' haptic overruns
    std::string error_;
};

}  // namespace oph::app
