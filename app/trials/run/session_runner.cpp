#include "app/trials/run/session_runner.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "app/trials/adaptive.hpp"
#include "app/trials/run/session_files.hpp"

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
    const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
    std::tm tm{};
    gmtime_r(&t, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    return buf;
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

Json plan_json(const Protocol& protocol, const SessionPlan& plan, const RunSettings& rs, const std::string& state) {
    Json j;
    j["study"] = plan.study;
    j["version"] = plan.version;
    j["protocol"] = protocol.path;
    j["protocol_hash"] = hex(plan.protocol_hash);
    j["participant"] = plan.participant;
    j["participant_index"] = plan.participant_index;
    j["session"] = plan.session;
    j["seed"] = hex(plan.seed);
    j["experimenter"] = rs.experimenter;
    j["scene"] = protocol.scene;
    j["coupling"] = protocol.coupling;
    j["device"] = "simulated observer";
    j["observer"] = {{"weber", rs.observer.weber}, {"exponent", rs.observer.exponent}, {"seed", rs.observer.seed}};
    j["haptic_rate_hz"] = 1000.0;
    j["log_rate_hz"] = rs.log_rate_hz;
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
std::string check_saved_session(const std::string& path, const Protocol& protocol, const SessionPlan& plan) {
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
    return j.value("state", std::string("running"));
}

struct Row {
    std::string status = "done";
    double level = std::nan("");
    double estimate = std::nan("");  ///< an adaptive block's threshold estimate after this trial
    std::string response, chose_comparison, correct;
    Felt comparison, reference;
};

std::string row_line(const PlannedTrial& t, const Setting& comparison, const Row& r) {
    const std::vector<std::string> f{std::to_string(t.index), t.block, std::to_string(t.trial_in_block),
                                     t.practice ? "1" : "0", to_string(t.procedure), csv_setting(comparison),
                                     csv_setting(t.reference), t.reference.empty() ? "" : (t.comparison_first ? "1" : "0"),
                                     std::isnan(r.level) ? "" : num(r.level), r.response, r.chose_comparison, r.correct,
                                     num(r.comparison.duration_s + r.reference.duration_s), num(r.comparison.peak_force_N),
                                     num(r.comparison.peak_deflection_m), num(r.reference.peak_force_N),
                                     num(r.reference.peak_deflection_m), std::isnan(r.estimate) ? "" : num(r.estimate),
                                     std::to_string(r.comparison.dropped_ticks + r.reference.dropped_ticks), "0", r.status,
                                     now_iso()};
    std::string line;
    for (std::size_t k = 0; k < f.size(); ++k) line += (k ? "," : "") + f[k];
    return line;
}

std::string header_line() {
    std::string line;
    for (std::size_t k = 0; k < trial_columns().size(); ++k) line += (k ? "," : "") + trial_columns()[k];
    return line;
}

/// The comparison a trial presents: its planned condition, or the reference with the
/// staircase's parameter at the staircase's level.
Setting comparison_of(const PlannedTrial& t, const Block& b, double level) {
    if (!t.adaptive) return t.comparison;
    Setting s = t.reference;
    bool set = false;
    for (auto& [k, v] : s)
        if (k == b.adaptive_parameter) {
            v.number = level;
            set = true;
        }
    if (!set) s.push_back({b.adaptive_parameter, Level{level, ""}});
    return s;
}

/// The value that decides "stiffer": the compared parameter (the first of the comparison).
double compared_value(const Setting& s, const std::string& key) {
    for (const auto& [k, v] : s)
        if (k == key) return v.number;
    return std::nan("");
}

/// The observer of this session: its seed mixed with the session's, so that two
/// participants (or sessions) of one simulated observer draw independent noise.
ObserverParams session_observer(ObserverParams o, const SessionPlan& plan) {
    o.seed ^= plan.seed;
    return o;
}

class Runner {
public:
    Runner(const Protocol& p, const SessionPlan& plan, const RunSettings& rs)
        : p_(p), plan_(plan), rs_(rs), observer_(session_observer(rs.observer, plan)),
          scene_(haptics::find_haptic_scene(p.scene)) {
        for (const Block& b : p.blocks)
            if (is_adaptive(b.procedure)) tracks_.emplace(b.name, AdaptiveTrack(b));
    }

    /// Checks a saved row against the plan and replays it into the staircases.
    void replay(const std::vector<std::string>& cols, int expected, const std::string& where) {
        const auto col = [&](const char* name) -> const std::string& {
            for (std::size_t k = 0; k < trial_columns().size(); ++k)
                if (trial_columns()[k] == name && k < cols.size()) return cols[k];
            throw std::runtime_error(where + ": column " + name + " missing");
        };
        if (cols.size() != trial_columns().size())
            throw std::runtime_error(where + ": " + std::to_string(cols.size()) + " fields, expected " +
                                     std::to_string(trial_columns().size()));
        if (col("trial_index") != std::to_string(expected))
            throw std::runtime_error(where + ": trial_index = " + col("trial_index") + ": expected " + std::to_string(expected) +
                                     " (the rows must follow the plan, each once)");
        const PlannedTrial& t = plan_.trials[static_cast<std::size_t>(expected)];
        if (col("block") != t.block)
            throw std::runtime_error(where + ": block = " + col("block") + ": the plan has '" + t.block + "'");
        const std::string status = col("status");
        if (!t.adaptive) {
            if (col("comparison") != csv_setting(t.comparison))
                throw std::runtime_error(where + ": comparison = " + col("comparison") + ": the plan has " +
                                         csv_setting(t.comparison));
            return;
        }
        AdaptiveTrack& s = tracks_.at(t.block);
        if (status == "skipped") {
            if (!s.finished()) throw std::runtime_error(where + ": status = skipped, but the " + std::string(to_string(t.procedure)) + " had not finished");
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
        s.respond(level, col("correct") == "1");
    }

    Row run(const PlannedTrial& t, const fs::path& servo) {
        const Block& b = block_named(p_, t.block);
        Row r;
        double level = std::nan("");
        if (t.adaptive) {
            AdaptiveTrack& s = tracks_.at(t.block);
            if (s.finished()) {
                r.status = "skipped";
                comparison_ = comparison_of(t, b, s.level());
                return r;
            }
            level = s.level();
        }
        r.level = level;
        comparison_ = comparison_of(t, b, level);
        char name[64];
        const auto log = [&](int interval) {
            std::snprintf(name, sizeof name, "trial-%04d-int%d.csv", t.index, interval);
            return (servo / name).string();
        };
        if (b.intervals == 2) {
            const Setting& first = t.comparison_first ? comparison_ : t.reference;
            const Setting& second = t.comparison_first ? t.reference : comparison_;
            const Felt f1 = feel_interval(haptics_scene(first), log(1), rs_.log_rate_hz);
            const Felt f2 = feel_interval(haptics_scene(second), log(2), rs_.log_rate_hz);
            const int chosen = observer_.choose_stiffer(f1, f2, t.index);
            const bool chose_comparison = (chosen == 1) == t.comparison_first;
            r.comparison = t.comparison_first ? f1 : f2;
            r.reference = t.comparison_first ? f2 : f1;
            r.response = std::to_string(chosen);
            r.chose_comparison = chose_comparison ? "1" : "0";
            const std::string key = t.adaptive ? b.adaptive_parameter : comparison_.empty() ? "" : comparison_.front().first;
            const double c = compared_value(comparison_, key), ref = compared_value(t.reference, key);
            // "which was stiffer?": correct names the stiffer; a tie counts choosing the comparison
            const bool correct = c >= ref ? chose_comparison : !chose_comparison;
            r.correct = correct ? "1" : "0";
            if (t.adaptive) {
                AdaptiveTrack& s = tracks_.at(t.block);
                s.respond(level, correct);
                r.estimate = s.estimate();
            }
        } else {
            r.comparison = feel_interval(haptics_scene(comparison_), log(1), rs_.log_rate_hz);
            r.response = num(observer_.magnitude(r.comparison, t.index));  // a magnitude estimate (N/m)
        }
        return r;
    }

    const Setting& comparison() const { return comparison_; }

private:
    haptics::HapticScene haptics_scene(const Setting& s) const { return scene_with(scene_, p_.coupling, s); }

    const Protocol& p_;
    const SessionPlan& plan_;
    const RunSettings& rs_;
    SimulatedObserver observer_;
    haptics::HapticScene scene_;
    std::map<std::string, AdaptiveTrack> tracks_;
    Setting comparison_;
};

void make_dirs(const fs::path& dir) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw std::runtime_error("cannot create " + dir.string() + ": " + ec.message());
}

}  // namespace

SessionOutcome run_session(const Protocol& protocol, const SessionPlan& plan, const RunSettings& rs,
                           const std::function<void(int)>& after_trial) {
    SessionOutcome out;
    out.dir = session_dir(rs.out_dir, plan.study, plan.participant, plan.session);
    out.planned = static_cast<int>(plan.trials.size());
    const fs::path dir = out.dir, servo = dir / "servo";
    make_dirs(servo);
    const std::string session_json = (dir / "session.json").string();
    if (fs::exists(session_json)) {
        if (check_saved_session(session_json, protocol, plan) == "complete") {
            out.complete = true;
        }
    } else {
        // the whole plan is on disk before trial 1 (and an unwritable DIR fails here)
        write_file_atomically(session_json, plan_json(protocol, plan, rs, "running").dump(2) + "\n");
    }
    LineFile events((dir / "events.jsonl").string());
    LineFile trials((dir / "trials.csv").string());
    const std::string header = header_line();
    if (trials.existing().empty()) {
        trials.append(header);
    } else if (trials.existing().front() != header) {
        throw std::runtime_error((dir / "trials.csv").string() + ":1: the header differs from this version's columns");
    }
    Runner runner(protocol, plan, rs);
    int next = 0;
    for (std::size_t k = 1; k < trials.existing().size(); ++k, ++next) {
        const std::string where = (dir / "trials.csv").string() + ":" + std::to_string(k + 1);
        if (next >= out.planned) throw std::runtime_error(where + ": more rows than the plan's " + std::to_string(out.planned));
        const std::vector<std::string> cols = split_csv(trials.existing()[k]);
        runner.replay(cols, next, where);
        const std::string& status = cols[trial_columns().size() - 2];
        out.done += status == "done";
        out.skipped += status == "skipped";
    }
    if (out.complete && next == out.planned) return out;
    if (next > 0) out.resumed_at = next;
    events.append(Json{{"time", now_iso()}, {"event", next > 0 ? "resume" : "start"}, {"trial", next}}.dump());
    for (int i = next; i < out.planned; ++i) {
        const PlannedTrial& t = plan.trials[static_cast<std::size_t>(i)];
        const Row r = runner.run(t, servo);
        trials.append(row_line(t, runner.comparison(), r));
        out.done += r.status == "done";
        out.skipped += r.status == "skipped";
        if (r.status == "done")
            events.append(Json{{"time", now_iso()}, {"event", "trial"}, {"trial", i}, {"response", r.response}}.dump());
        if (t.break_after) events.append(Json{{"time", now_iso()}, {"event", "break"}, {"after_trial", i}}.dump());
        if (after_trial) after_trial(i);
    }
    write_file_atomically(session_json, plan_json(protocol, plan, rs, "complete").dump(2) + "\n");
    events.append(Json{{"time", now_iso()}, {"event", "complete"}}.dump());
    out.complete = true;
    return out;
}

}  // namespace oph::trials
