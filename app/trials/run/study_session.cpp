#include "app/trials/run/study_session.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#ifndef OPH_GIT_COMMIT
#define OPH_GIT_COMMIT "unknown"
#endif

namespace oph::trials {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

const std::vector<std::string>& trial_columns() {
    static const std::vector<std::string> columns{
        "trial_index", "block", "trial_in_block", "practice", "procedure", "comparison", "reference",
        "comparison_first", "level", "response", "chose_comparison", "correct", "rt_s", "peak_force_N",
        "peak_deflection_m", "reference_peak_force_N", "reference_peak_deflection_m", "estimate", "dropped_ticks",
        "overruns", "status", "finished_at"};
    return columns;
}

namespace {

std::string hex(std::uint64_t v) {
    char buf[24];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
    return buf;
}

std::string now_iso() {
    const auto now = std::chrono::system_clock::now();
    const std::time_t t = std::chrono::system_clock::to_time_t(now);
    const long ms = static_cast<long>(
        std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000);
    std::tm tm{};
    gmtime_r(&t, &tm);
    char buf[40];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
    char out[48];
    std::snprintf(out, sizeof out, "%s.%03ldZ", buf, ms);
    return out;
}

/// "stiffness=0.5;k_f=300": a setting in one CSV field.
std::string csv_setting(const Setting& s) {
    std::string out;
    for (const auto& [k, v] : s) out += (out.empty() ? "" : ";") + k + "=" + v.str();
    return out;
}

std::string num(double x) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.9g", x);
    return buf;
}

const Block& block_named(const Protocol& p, const std::string& name) {
    for (const Block& b : p.blocks)
        if (b.name == name) return b;
    throw std::runtime_error(p.path + ": no block named '" + name + "'");
}

/// A simulated observer's parameters, or null for a person.
Json observer_json(const SessionSetup& s) {
    if (!s.observer) return Json();
    return {{"weber", s.observer->weber}, {"exponent", s.observer->exponent}, {"seed", s.observer->seed}};
}

Json plan_json(const Protocol& protocol, const SessionPlan& plan, const SessionSetup& s, const std::string& state) {
    Json j;
    j["study"] = plan.study;
    j["version"] = plan.version;
    j["protocol"] = protocol.path;
    j["protocol_hash"] = hex(plan.protocol_hash);
    j["software_commit"] = OPH_GIT_COMMIT;
    j["participant"] = plan.participant;
    j["participant_index"] = plan.participant_index;
    j["session"] = plan.session;
    j["seed"] = hex(plan.seed);
    j["experimenter"] = s.experimenter;
    j["scene"] = protocol.scene;
    j["coupling"] = protocol.coupling;
    j["device"] = s.device;
    j["device_detail"] = s.device_detail;
    j["observer"] = observer_json(s);
    j["haptic_rate_hz"] = s.haptic_rate_hz;
    j["log_rate_hz"] = s.log_rate_hz;
    j["block_order"] = plan.block_order;
    j["planned_trials"] = plan.trials.size();
    j["state"] = state;
    Json trials = Json::array();
    for (const PlannedTrial& t : plan.trials)
        trials.push_back({{"index", t.index}, {"block", t.block}, {"trial_in_block", t.trial_in_block},
                          {"practice", t.practice}, {"adaptive", t.adaptive},
                          {"comparison", t.adaptive ? std::string(to_string(t.procedure)) + " level" : csv_setting(t.comparison)},
                          {"reference", csv_setting(t.reference)}, {"comparison_first", t.comparison_first}});
    j["trials"] = trials;
    return j;
}

/// An existing session.json must be this plan's: same study, participant, session, seed,
/// protocol and trial count.
Json check_saved_session(const std::string& path, const Protocol& protocol, const SessionPlan& plan,
                         const SessionSetup& setup) {
    std::ifstream in(path);
    Json j;
    try {
        j = Json::parse(in);
    } catch (const std::exception& e) {
        throw std::runtime_error(path + ": not JSON (" + e.what() + "); move it away to start the session afresh");
    }
    const auto expect = [&](const char* field, const Json& want) {
        if (!j.contains(field) || j[field] != want)
            throw std::runtime_error(path + ": " + field + " = " + (j.contains(field) ? j[field].dump() : "missing") +
                                     ": this run's plan has " + want.dump() +
                                     " (another protocol or participant; never overwritten)");
    };
    expect("study", plan.study);
    expect("participant", plan.participant);
    expect("session", plan.session);
    expect("participant_index", plan.participant_index);
    expect("seed", hex(plan.seed));
    expect("protocol_hash", hex(protocol.hash));
    expect("planned_trials", plan.trials.size());
    // one session, one kind of participant: a pilot's observer and a person never share one
    expect("device", Json(setup.device));
    expect("observer", observer_json(setup));
    return j;
}

std::string header_line() {
    std::string line;
    for (std::size_t k = 0; k < trial_columns().size(); ++k) line += (k ? "," : "") + trial_columns()[k];
    return line;
}

/// The value that decides "stiffer": the compared parameter.
double compared_value(const Setting& s, const std::string& key) {
    for (const auto& [k, v] : s)
        if (k == key) return v.number;
    return std::nan("");
}

void make_dirs(const fs::path& dir) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw std::runtime_error("cannot create " + dir.string() + ": " + ec.message());
}

}  // namespace

StudySession::StudySession(const Protocol& protocol, const SessionPlan& plan, const SessionSetup& setup)
    : protocol_(protocol), plan_(plan), setup_(setup),
      dir_(session_dir(setup.out_dir, plan.study, plan.participant, plan.session)),
      scene_(haptics::find_haptic_scene(protocol.scene)) {
    for (const Block& b : protocol_.blocks)
        if (is_adaptive(b.procedure)) tracks_.emplace(b.name, AdaptiveTrack(b));
    const fs::path dir = dir_;
    make_dirs(dir / "servo");
    const std::string session_json = (dir / "session.json").string();
    const bool existed = fs::exists(session_json);
    if (existed) {
        saved_ = std::make_unique<Json>(check_saved_session(session_json, protocol_, plan_, setup_));
    } else {
        // the whole plan is on disk before trial 1 (and an unwritable DIR fails here)
        write_state("running");
    }
    events_ = std::make_unique<LineFile>((dir / "events.jsonl").string());
    trials_ = std::make_unique<LineFile>((dir / "trials.csv").string());
    const std::string header = header_line();
    if (trials_->existing().empty()) {
        trials_->append(header);
    } else if (trials_->existing().front() != header) {
        throw std::runtime_error((dir / "trials.csv").string() + ":1: the header differs from this version's columns");
    }
    for (std::size_t k = 1; k < trials_->existing().size(); ++k)
        replay_row(split_csv(trials_->existing()[k]), (dir / "trials.csv").string() + ":" + std::to_string(k + 1));
    if (complete()) {
        write_state("complete");  // a crash between the last row and the state: settle it
        return;
    }
    if (existed) resumed_at_ = next_;  // opened before: resumed, at its first trial without a row
    if (existed && saved_->value("state", std::string()) != "running") write_state("running");  // aborted earlier
    // who and what runs this opening: a resume may come from another experimenter or build
    events_->append(Json{{"time", now_iso()},
                         {"event", resumed_at_ >= 0 ? "resume" : "start"},
                         {"trial", next_},
                         {"experimenter", setup_.experimenter},
                         {"software_commit", OPH_GIT_COMMIT}}
                        .dump());
}

StudySession::~StudySession() = default;

const PlannedTrial& StudySession::trial() const {
    if (complete()) throw std::logic_error("the session is complete: no current trial");
    return plan_.trials[static_cast<std::size_t>(next_)];
}

int StudySession::attempt() const {
    const auto it = aborted_attempts_.find(next_);
    return it == aborted_attempts_.end() ? 0 : it->second;
}

void StudySession::replay_row(const std::vector<std::string>& cols, const std::string& where) {
    const auto col = [&](const char* name) -> const std::string& {
        for (std::size_t k = 0; k < trial_columns().size(); ++k)
            if (trial_columns()[k] == name && k < cols.size()) return cols[k];
        throw std::runtime_error(where + ": column " + name + " missing");
    };
    if (cols.size() != trial_columns().size())
        throw std::runtime_error(where + ": " + std::to_string(cols.size()) + " fields, expected " +
                                 std::to_string(trial_columns().size()));
    if (complete()) throw std::runtime_error(where + ": more rows than the plan's " + std::to_string(planned()));
    if (col("trial_index") != std::to_string(next_))
        throw std::runtime_error(where + ": trial_index = " + col("trial_index") + ": expected " + std::to_string(next_) +
                                 " (the rows must follow the plan, each once)");
    const PlannedTrial& t = trial();
    if (col("block") != t.block)
        throw std::runtime_error(where + ": block = " + col("block") + ": the plan has '" + t.block + "'");
    const std::string status = col("status");
    if (status != "done" && status != "skipped" && status != "aborted")
        throw std::runtime_error(where + ": status = '" + status + "': expected done, skipped or aborted");
    if (status == "aborted") {  // the same trial follows
        ++aborted_attempts_[next_];
        ++aborted_;
        return;
    }
    ++next_;
    if (status == "done") ++done_;
    if (status == "skipped") ++skipped_;
    if (!t.adaptive) {
        if (col("comparison") != csv_setting(t.comparison))
            throw std::runtime_error(where + ": comparison = " + col("comparison") + ": the plan has " +
                                     csv_setting(t.comparison));
        return;
    }
    AdaptiveTrack& s = tracks_.at(t.block);
    if (status == "skipped") {
        if (!s.finished())
            throw std::runtime_error(where + ": status = skipped, but the " + std::string(to_string(t.procedure)) +
                                     " had not finished");
        return;
    }
    double level = 0.0;
    try {
        std::size_t used = 0;
        level = std::stod(col("level"), &used);
        if (used != col("level").size()) throw std::invalid_argument("trailing");
    } catch (const std::exception&) {
        throw std::runtime_error(where + ": level = '" + col("level") + "': expected a number");
    }
    if (std::abs(level - s.level()) > 1e-9 * std::max(1.0, std::abs(level)))
        throw std::runtime_error(where + ": level = " + col("level") + ": the " + std::string(to_string(t.procedure)) +
                                 " rebuilt from the rows before is at " + num(s.level()));
    // the row prints the level to 9 digits; the track goes on from the level it had itself, so
    // a resumed session's next levels are the uninterrupted one's to the last bit
    s.respond(s.level(), col("correct") == "1");
}

double StudySession::level() const {
    const PlannedTrial& t = trial();
    return t.adaptive ? tracks_.at(t.block).level() : std::nan("");
}

Setting StudySession::comparison_now() const {
    const PlannedTrial& t = trial();
    if (!t.adaptive) return t.comparison;
    const Block& b = block_named(protocol_, t.block);
    Setting s = t.reference;
    bool set = false;
    for (auto& [k, v] : s)
        if (k == b.adaptive_parameter) {
            v.number = level();
            set = true;
        }
    if (!set) s.push_back({b.adaptive_parameter, Level{level(), ""}});
    return s;
}

std::vector<IntervalSpec> StudySession::intervals() const {
    const PlannedTrial& t = trial();
    const Block& b = block_named(protocol_, t.block);
    char name[64];
    const auto log = [&](int interval) {
        if (attempt() == 0)
            std::snprintf(name, sizeof name, "trial-%04d-int%d.csv", t.index, interval);
        else
            std::snprintf(name, sizeof name, "trial-%04d-r%d-int%d.csv", t.index, attempt(), interval);
        return (fs::path(dir_) / "servo" / name).string();
    };
    const Setting comparison = comparison_now();
    if (b.intervals == 1) return {IntervalSpec{comparison, true, log(1)}};
    IntervalSpec c{comparison, true, ""}, r{t.reference, false, ""};
    std::vector<IntervalSpec> out = t.comparison_first ? std::vector<IntervalSpec>{c, r} : std::vector<IntervalSpec>{r, c};
    out[0].log_path = log(1);
    out[1].log_path = log(2);
    return out;
}

haptics::HapticScene StudySession::scene_for(const Setting& setting) const {
    return scene_with(scene_, protocol_.coupling, setting);
}

bool StudySession::skip_if_finished() {
    if (complete()) return false;
    const PlannedTrial& t = trial();
    if (!t.adaptive || !tracks_.at(t.block).finished()) return false;
    write_row(t, comparison_now(), "skipped", std::nan(""), nullptr, "", "", std::nan(""));
    ++skipped_;
    ++next_;
    if (complete()) {
        write_state("complete");
        events_->append(Json{{"time", now_iso()}, {"event", "complete"}}.dump());
    }
    return true;
}

void StudySession::answer(const TrialAnswer& a) {
    const PlannedTrial& t = trial();
    const Block& b = block_named(protocol_, t.block);
    const Setting comparison = comparison_now();
    const double level = this->level();
    std::string chose, correct;
    double estimate = std::nan("");
    std::optional<AdaptiveTrack> updated;
    if (b.intervals == 2) {
        if (a.chosen != 1 && a.chosen != 2)
            throw std::invalid_argument("answer: chosen = " + std::to_string(a.chosen) + ": expected 1 or 2 (two intervals)");
        const bool chose_comparison = (a.chosen == 1) == t.comparison_first;
        chose = chose_comparison ? "1" : "0";
        const std::string key = t.adaptive ? b.adaptive_parameter : comparison.empty() ? "" : comparison.front().first;
        const double c = compared_value(comparison, key), ref = compared_value(t.reference, key);
        // "which was stiffer?": correct names the stiffer; a tie counts choosing the comparison
        const bool right = c >= ref ? chose_comparison : !chose_comparison;
        correct = right ? "1" : "0";
        if (t.adaptive) {  // on a copy: the track moves only once the row is safe
            updated.emplace(tracks_.at(t.block));
            updated->respond(level, right);
            estimate = updated->estimate();
        }
    } else if (!(a.magnitude > 0.0) || !std::isfinite(a.magnitude)) {
        throw std::invalid_argument("answer: magnitude = " + num(a.magnitude) + ": expected a number above 0");
    }
    write_row(t, comparison, "done", level, &a, chose, correct, estimate);  // throws: nothing changed
    if (updated) tracks_.at(t.block) = *updated;
    ++done_;
    ++next_;
    // the row is the record; the events and the state follow it (a failure here leaves a
    // consistent session that resumes at the next trial)
    events_->append(Json{{"time", now_iso()}, {"event", "trial"}, {"trial", t.index},
                         {"response", b.intervals == 2 ? std::to_string(a.chosen) : num(a.magnitude)}}
                        .dump());
    if (t.break_after) events_->append(Json{{"time", now_iso()}, {"event", "break"}, {"after_trial", t.index}}.dump());
    if (complete()) {
        write_state("complete");
        events_->append(Json{{"time", now_iso()}, {"event", "complete"}}.dump());
    }
}

void StudySession::abort_trial(const std::string& reason) {
    const PlannedTrial& t = trial();
    write_row(t, comparison_now(), "aborted", level(), nullptr, "", "", std::nan(""));
    ++aborted_attempts_[next_];  // the next attempt's logs get the next name, whatever follows
    ++aborted_;
    events_->append(Json{{"time", now_iso()}, {"event", "trial_aborted"}, {"trial", t.index}, {"reason", reason}}.dump());
}

void StudySession::note(const std::string& text) {
    events_->append(Json{{"time", now_iso()}, {"event", "note"}, {"trial", next_}, {"text", text}}.dump());
}

void StudySession::event(const std::string& name) {
    events_->append(Json{{"time", now_iso()}, {"event", name}, {"trial", next_}}.dump());
}

void StudySession::abort_session(const std::string& reason) {
    events_->append(Json{{"time", now_iso()}, {"event", "session_aborted"}, {"trial", next_}, {"reason", reason}}.dump());
    write_state("aborted");
}

void StudySession::write_state(const std::string& state) {
    // a resumed session keeps what it was started with (experimenter, commit, ...): only its
    // state changes
    Json j = saved_ ? *saved_ : plan_json(protocol_, plan_, setup_, state);
    j["state"] = state;
    write_file_atomically((fs::path(dir_) / "session.json").string(), j.dump(2) + "\n");
}

void StudySession::write_row(const PlannedTrial& t, const Setting& comparison, const std::string& status, double level,
                             const TrialAnswer* a, const std::string& chose, const std::string& correct,
                             double estimate) {
    const TrialAnswer none;
    const TrialAnswer& r = a ? *a : none;
    const Block& b = block_named(protocol_, t.block);
    const std::string response = !a ? "" : b.intervals == 2 ? std::to_string(r.chosen) : num(r.magnitude);
    const std::vector<std::string> f{std::to_string(t.index), t.block, std::to_string(t.trial_in_block),
                                     t.practice ? "1" : "0", to_string(t.procedure), csv_setting(comparison),
                                     csv_setting(t.reference), t.reference.empty() ? "" : (t.comparison_first ? "1" : "0"),
                                     std::isnan(level) ? "" : num(level), response, chose, correct,
                                     a ? num(r.rt_s) : "", num(r.comparison.peak_force_N),
                                     num(r.comparison.peak_deflection_m), num(r.reference.peak_force_N),
                                     num(r.reference.peak_deflection_m), std::isnan(estimate) ? "" : num(estimate),
                                     std::to_string(r.comparison.dropped_ticks + r.reference.dropped_ticks),
                                     std::to_string(r.overruns), status, now_iso()};
    std::string line;
    for (std::size_t k = 0; k < f.size(); ++k) line += (k ? "," : "") + f[k];
    trials_->append(line);
}

}  // namespace oph::trials
