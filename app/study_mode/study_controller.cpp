#include "app/study_mode/study_controller.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "haptics/record/tick_log.hpp"

namespace oph::app {

const char* to_string(StudyStage s) {
    switch (s) {
        case StudyStage::Ready: return "ready";
        case StudyStage::Interval: return "interval";
        case StudyStage::Respond: return "respond";
        case StudyStage::Break: return "break";
        case StudyStage::Complete: return "complete";
        case StudyStage::Aborted: return "aborted";
    }
    return "?";
}

namespace {

double steady_seconds() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string condition_of(const trials::PlannedTrial& t, double level) {
    std::string c;
    if (t.adaptive) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "%s level %.4g", trials::to_string(t.procedure), level);
        c = std::isnan(level) ? std::string(trials::to_string(t.procedure)) + " level" : buf;
    } else {
        c = trials::setting_text(t.comparison);
    }
    if (!t.reference.empty()) c += " vs " + trials::setting_text(t.reference);
    return c;
}

}  // namespace

StudyController::StudyController(AppCore& core, trials::StudySession& session, AppParams base,
                                 std::function<double()> now_s)
    : core_(core), session_(session), base_(std::move(base)), now_s_(now_s ? std::move(now_s) : steady_seconds) {
    while (session_.skip_if_finished()) {
    }
    stage_ = session_.complete() ? StudyStage::Complete : StudyStage::Ready;
    core_.load(between());
}

StudyController::~StudyController() {
    try {
        repeat_trial("the app closed during the trial");  // nothing when no trial is under way
    } catch (const std::exception&) {
        // the disk refuses: the attempt has no row and runs again on resume
    }
}

AppParams StudyController::between() const {
    AppParams p = base_;
    p.coupling.kind = CouplingDesc::Kind::None;  // the object neither deforms under the grip
    p.coupling.max_force_N = 1e-9;               // nor pushes back: 1 nN, below any sense
    return p;
}

int StudyController::intervals() const {
    return session_.complete() ? 0 : static_cast<int>(session_.intervals().size());
}

std::string StudyController::prompt() const {
    char buf[160];
    switch (stage_) {
        case StudyStage::Ready:
            std::snprintf(buf, sizeof buf, "Trial %d of %d. Press SPACE to begin.", session_.current() + 1,
                          session_.planned());
            return buf;
        case StudyStage::Interval:
            if (untouched_warning_) return "Press the object first, then press SPACE.";
            if (specs_.size() == 1) return "Press the object to feel how stiff it is.\nPress SPACE when done.";
            std::snprintf(buf, sizeof buf, "Interval %d of %zu: press the object.\nPress SPACE when done.",
                          interval_ + 1, specs_.size());
            return buf;
        case StudyStage::Respond:
            return specs_.size() == 2 ? "Which was stiffer? Press 1 or 2."
                                      : "How stiff was it? Type a number, then ENTER.";
        case StudyStage::Break: return "A break. Press SPACE when you are ready to go on.";
        case StudyStage::Complete: return "The session is complete. Thank you!";
        case StudyStage::Aborted: return "The session has ended.";
    }
    return "";
}

AppParams StudyController::params_for(const trials::Setting& setting) const {
    const haptics::HapticScene scene = session_.scene_for(setting);  // the observer's path: one place
    AppParams p = base_;
    p.coupling = scene.coupling;
    p.solver = scene.objects.front().solver;
    return p;
}

void StudyController::start_interval() {
    const trials::IntervalSpec& spec = specs_[static_cast<std::size_t>(interval_)];
    core_.load_recorded(params_for(spec.setting), spec.log_path);
    core_.set_paused(paused_);
    stage_ = StudyStage::Interval;
    touched_ = untouched_warning_ = false;
}

void StudyController::finish_interval() {
    const AppParams rest = between();
    const AppCore::RecordingSummary summary = core_.end_recording(&rest);
    const haptics::TickLog log = haptics::read_tick_log(summary.log.csv_path);
    trials::Felt f = trials::felt_from_ticks(log.ticks);
    f.dropped_ticks = summary.log.dropped_ticks;
    f.duration_s = static_cast<double>(f.ticks) / log.meta.rate_hz;
    felt_.push_back(f);
    overruns_ += summary.overruns;
    ++interval_;
    if (interval_ < static_cast<int>(specs_.size())) {
        start_interval();
    } else {
        stage_ = StudyStage::Respond;
        asked_at_s_ = now_s_();
        paused_in_question_s_ = 0.0;
    }
}

void StudyController::lose_attempt(const std::exception& e) {
    error_ = e.what();
    if (core_.recording()) {
        try {
            const AppParams rest = between();
            (void)core_.end_recording(&rest);
        } catch (const std::exception&) {
        }
    }
    try {
        session_.abort_trial(std::string("the attempt could not be saved: ") + e.what());
    } catch (const std::exception&) {
        // the disk refuses even that: the attempt has no row, and runs again on resume
    }
    stage_ = StudyStage::Ready;
}

bool StudyController::press_space() {
    if (paused_) return false;
    try {
        if (stage_ == StudyStage::Ready) {
            specs_ = session_.intervals();
            felt_.clear();
            interval_ = 0;
            overruns_ = 0;
            error_.clear();
            start_interval();
            return true;
        }
        if (stage_ == StudyStage::Interval) {
            if (!touched_) {  // nothing felt yet: an answer now would be a guess
                untouched_warning_ = true;
                return false;
            }
            finish_interval();
            return true;
        }
    } catch (const std::exception& e) {
        lose_attempt(e);  // a log that could not be written: the attempt is lost, and says so
        return false;
    }
    if (stage_ == StudyStage::Break) {
        session_.event("break_end");
        stage_ = StudyStage::Ready;
        return true;
    }
    return false;
}

void StudyController::poll() {
    if (stage_ == StudyStage::Interval && core_.in_contact()) {
        touched_ = true;
        untouched_warning_ = false;
    }
}

void StudyController::save(trials::TrialAnswer a) {
    a.rt_s = now_s_() - asked_at_s_ - paused_in_question_s_;
    a.overruns = overruns_;
    const bool two = specs_.size() == 2;
    a.comparison = two && !specs_[0].comparison ? felt_[1] : felt_[0];
    if (two) a.reference = specs_[0].comparison ? felt_[1] : felt_[0];
    const bool break_after = session_.trial().break_after;
    const int trial = session_.current();
    try {
        session_.answer(a);
    } catch (const std::exception& e) {
        if (session_.current() == trial) {  // no row: the answer is lost with its attempt
            lose_attempt(e);
            return;
        }
        error_ = e.what();  // the row is safe; an event after it was not written
    }
    next_trial();
    if (break_after && stage_ == StudyStage::Ready) {
        session_.event("break_start");
        stage_ = StudyStage::Break;
    }
}

bool StudyController::choose(int interval) {
    if (paused_ || stage_ != StudyStage::Respond || specs_.size() != 2 || (interval != 1 && interval != 2)) return false;
    trials::TrialAnswer a;
    a.chosen = interval;
    save(a);
    return true;
}

bool StudyController::give_magnitude(double magnitude) {
    if (paused_ || stage_ != StudyStage::Respond || specs_.size() != 1 || !(magnitude > 0.0) || !std::isfinite(magnitude))
        return false;
    trials::TrialAnswer a;
    a.magnitude = magnitude;
    save(a);
    return true;
}

void StudyController::next_trial() {
    while (session_.skip_if_finished()) {
    }
    stage_ = session_.complete() ? StudyStage::Complete : StudyStage::Ready;
}

void StudyController::set_paused(bool paused) {
    if (paused == paused_ || stage_ == StudyStage::Complete || stage_ == StudyStage::Aborted) return;
    paused_ = paused;
    core_.set_paused(paused);
    if (paused)
        paused_at_s_ = now_s_();
    else if (stage_ == StudyStage::Respond)
        paused_in_question_s_ += now_s_() - paused_at_s_;
    session_.event(paused ? "pause" : "unpause");
}

void StudyController::repeat_trial(const std::string& reason) {
    if (stage_ != StudyStage::Interval && stage_ != StudyStage::Respond) return;  // nothing begun to repeat
    if (core_.recording()) {
        try {
            const AppParams rest = between();
            (void)core_.end_recording(&rest);
        } catch (const std::exception& e) {
            error_ = e.what();
        }
    }
    stage_ = StudyStage::Ready;
    session_.abort_trial(reason);
}

void StudyController::note(const std::string& text) {
    if (!text.empty()) session_.note(text);
}

void StudyController::abort_session(const std::string& reason) {
    if (stage_ == StudyStage::Complete || stage_ == StudyStage::Aborted) return;
    if (stage_ == StudyStage::Interval || stage_ == StudyStage::Respond) repeat_trial("the session was aborted");
    session_.abort_session(reason);
    stage_ = StudyStage::Aborted;
}

std::string StudyController::condition_text() const {
    return session_.complete() ? "" : condition_of(session_.trial(), session_.level());
}

std::vector<UpcomingTrial> StudyController::upcoming(int count, bool blind) const {
    std::vector<UpcomingTrial> out;
    const auto& trials = session_.plan().trials;
    for (int i = session_.current(); i < session_.planned() && static_cast<int>(out.size()) < count; ++i) {
        const trials::PlannedTrial& t = trials[static_cast<std::size_t>(i)];
        UpcomingTrial u;
        u.index = i;
        u.block = t.block;
        u.practice = t.practice;
        if (!blind) u.condition = condition_of(t, i == session_.current() ? session_.level() : std::nan(""));
        out.push_back(u);
    }
    return out;
}

}  // namespace oph::app
