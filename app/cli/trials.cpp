// `trials plan PROTOCOL --participant ID`: reads a study protocol (app/trials/protocol.hpp,
// docs/trials.md) and prints the session's plan: the seed, the block order and every trial
// with its condition and interval order, exactly as a run of that session will meet them.
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "app/cli/commands.hpp"
#include "app/cli/json_output.hpp"
#include "app/cli/options.hpp"
#include "app/cli/usage_error.hpp"
#include "app/trials/run/analysis.hpp"
#include "app/trials/run/session_runner.hpp"
#include "app/trials/session_plan.hpp"

namespace oph::cli {
namespace {

struct TrialsPlanOptions {
    std::string protocol;
    std::string participant;
    std::optional<int> participant_index;
    int session = 1;
    bool json = false;
};

const char* kPlanAbout =
    "Reads PROTOCOL (a study's TOML file: docs/trials.md), checks it, and prints the plan of\n"
    "one session: the seed (from the study id, the participant and the session), the block\n"
    "order (practice first; the others in the balanced Latin square row of the participant's\n"
    "index when the study counterbalances), and every trial: its block, its condition (for a\n"
    "staircase or QUEST: set when it runs), and for two intervals which comes first.\n"
    "The participant index is the number the id ends with (P07: 7) unless\n"
    "--participant-index gives it.\n"
    "\n"
    "--json: one object: study, version, protocol_hash, participant, participant_index,\n"
    "session, seed, block_order, planned_trials (a count) and trials (index, block,\n"
    "trial_in_block, practice, procedure, adaptive, comparison, reference, comparison_first,\n"
    "break_after).\n"
    "\n"
    "Exit status: 0, 1 when the protocol cannot be used, 2 on a usage error.";

using trials::setting_text;

Json setting_json(const trials::Setting& s) {
    Json j = Json::object();
    for (const auto& [k, v] : s) j[k] = v.text.empty() ? Json(v.number) : Json(v.text);
    return j;
}

Json plan_json(const trials::SessionPlan& p) {
    Json j;
    j["study"] = p.study;
    j["version"] = p.version;
    j["protocol_hash"] = p.protocol_hash;
    j["participant"] = p.participant;
    j["participant_index"] = p.participant_index;
    j["session"] = p.session;
    j["seed"] = p.seed;
    j["block_order"] = p.block_order;
    j["planned_trials"] = p.trials.size();
    Json list = Json::array();
    for (const trials::PlannedTrial& t : p.trials) {
        Json row;
        row["index"] = t.index;
        row["block"] = t.block;
        row["trial_in_block"] = t.trial_in_block;
        row["practice"] = t.practice;
        row["procedure"] = to_string(t.procedure);
        row["adaptive"] = t.adaptive;
        row["comparison"] = setting_json(t.comparison);
        row["reference"] = setting_json(t.reference);
        row["comparison_first"] = t.comparison_first;
        row["break_after"] = t.break_after;
        list.push_back(row);
    }
    j["trials"] = list;
    return j;
}

void print_plan(std::FILE* out, const trials::SessionPlan& p) {
    std::fprintf(out, "study %s v%d, participant %s (index %d), session %d, seed %llu; blocks:", p.study.c_str(),
                 p.version, p.participant.c_str(), p.participant_index, p.session,
                 static_cast<unsigned long long>(p.seed));
    for (const std::string& b : p.block_order) std::fprintf(out, " %s", b.c_str());
    std::fprintf(out, "; %zu planned trials\n", p.trials.size());
    for (const trials::PlannedTrial& t : p.trials) {
        const std::string comparison = t.adaptive ? std::string(trials::to_string(t.procedure)) + " level" : setting_text(t.comparison);
        std::fprintf(out, "%4d  %-18s %3d  %s%s%s%s\n", t.index, t.block.c_str(), t.trial_in_block,
                     comparison.c_str(),
                     t.reference.empty() ? "" : ("  vs reference " + setting_text(t.reference)).c_str(),
                     t.reference.empty() ? "" : (t.comparison_first ? " (comparison first)" : " (reference first)"),
                     t.break_after ? "  [break]" : "");
    }
}

trials::SessionPlan plan_of(const trials::Protocol& protocol, const TrialsPlanOptions& o) {
    try {
        trials::check_participant_id(o.participant);
    } catch (const std::invalid_argument& e) {
        throw UsageError(std::string("--participant: ") + e.what());
    }
    int index = o.participant_index.value_or(trials::participant_index_of(o.participant));
    if (index < 0)
        throw UsageError("--participant '" + o.participant +
                         "' ends with no number: give --participant-index N for the counterbalancing row");
    return trials::plan_session(protocol, o.participant, index, o.session);
}

struct TrialsRunOptions : TrialsPlanOptions {
    std::string out;
    double log_rate_hz = 1000.0;
    std::string observer;
    std::string experimenter;
    std::string device = "trajectory";
};

const char* kRunAbout =
    "Runs one session of PROTOCOL (or resumes it: run the same command again after a crash)\n"
    "with a simulated observer that feels every interval through the haptic loop (lockstep,\n"
    "faster than real time), estimates stiffness from its peak force over its peak\n"
    "deflection, adds Weber noise W and answers. Writes DIR/<study>/sub-<ID>/ses-<N>/:\n"
    "session.json (the plan, seed and state, written before trial 1), events.jsonl,\n"
    "trials.csv (one row per planned trial, fsynced at each trial's end; status done, or\n"
    "skipped for an adaptive trial after it finished) and servo/ (a 1 kHz tick log with its\n"
    "sidecar per interval). docs/trials.md describes every column.\n"
    "\n"
    "Exit status: 0 when the session is complete, 1 on an error (an unwritable DIR, a saved\n"
    "session of another plan), 2 on a usage error.";

int run_run(const TrialsRunOptions& o) {
    const trials::Protocol protocol = trials::load_protocol(o.protocol);
    const trials::SessionPlan plan = plan_of(protocol, o);
    trials::RunSettings rs;
    rs.out_dir = o.out;
    rs.experimenter = o.experimenter;
    rs.log_rate_hz = o.log_rate_hz;
    rs.device = o.device;
    try {
        trials::check_observer_device(o.device);
    } catch (const std::invalid_argument& e) {
        throw UsageError(std::string("--") + e.what());
    }
    try {
        rs.observer = trials::parse_observer(o.observer);
    } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
    }
    std::printf("study %s, participant %s, session %d: %zu planned trials\n", plan.study.c_str(), plan.participant.c_str(),
                plan.session, plan.trials.size());
    std::fflush(stdout);
    const trials::SessionOutcome r = trials::run_session(protocol, plan, rs);
    if (r.resumed_at >= 0) std::printf("resumed at trial %d\n", r.resumed_at);
    std::printf("%s: %d done, %d skipped (adaptive block finished), %s\n", r.dir.c_str(), r.done, r.skipped,
                r.complete ? "complete" : "incomplete");
    return r.complete ? 0 : 1;
}

struct TrialsAnalyzeOptions {
    std::string dir;
    std::string fit = "normal";
    bool json = false;
};

const char* kAnalyzeAbout =
    "Analyses every session's trials.csv under DIR (a study's folder from 'trials run', or a\n"
    "session's). Per two-interval constant-stimuli block: the psychometric function over the\n"
    "comparison's felt stiffness (its peak force over its peak deflection, N/m), a cumulative\n"
    "normal (or --fit logistic) fitted by maximum likelihood; PSE, JND (PSE to the 75 % point)\n"
    "and the Weber fraction JND / the reference's felt stiffness, each with a 95 %\n"
    "parametric-bootstrap interval. Per staircase block and session: the mean of its reversal\n"
    "levels after the first two; per QUEST block and session: its final posterior mean. Per\n"
    "magnitude-estimation block: Stevens' power law m = c K^a over the felt stiffness, by least\n"
    "squares in log-log, the exponent with a 95 % bootstrap interval.\n"
    "Writes DIR/analysis/BLOCK.png (the fit) and DIR/analysis/trials.tsv.gz (every\n"
    "row of every session, headerless, a session column first) with trials.json naming the\n"
    "columns.\n"
    "\n"
    "--json: one object: trials (done rows), sessions, pse, jnd, weber (the first fitted block;\n"
    "null when none), conditions (block, reference, reference_N_per_m, trials, pse_N_per_m,\n"
    "pse_ci, jnd_N_per_m, jnd_ci, weber, weber_ci, converged, png, levels: x_N_per_m, n, k),\n"
    "fit (normal or logistic), staircases (block, session, trials, reversals, threshold),\n"
    "quests (block, session, trials, threshold) and magnitudes (block, trials, exponent,\n"
    "exponent_ci, scale, r2, png, levels: condition, x_N_per_m, geometric_mean, n).";

int run_analyze(const TrialsAnalyzeOptions& o) {
    const trials::StudyAnalysis a = trials::analyze_study(o.dir, trials::parse_psychometric_function(o.fit));
    std::FILE* text = o.json ? stderr : stdout;
    std::fprintf(text, "%d sessions, %d trials done\n", a.sessions, a.trials);
    Json j;
    j["trials"] = a.trials;
    j["sessions"] = a.sessions;
    j["pse"] = a.conditions.empty() ? Json(nullptr) : json_number(a.conditions.front().fit.pse);
    j["jnd"] = a.conditions.empty() ? Json(nullptr) : json_number(a.conditions.front().fit.jnd);
    j["weber"] = a.conditions.empty() ? Json(nullptr) : json_number(a.conditions.front().weber);
    j["fit"] = trials::to_string(a.function);
    j["conditions"] = Json::array();
    for (const trials::ConditionResult& c : a.conditions) {
        std::fprintf(text, "%s: %d trials vs %s (%.4g N/m): PSE %.4g N/m [%.4g, %.4g], JND %.4g N/m [%.4g, %.4g], Weber %.3f [%.3f, %.3f]\n",
                     c.block.c_str(), c.fit.trials, c.reference.c_str(), c.reference_N_per_m, c.fit.pse, c.fit.pse_lo,
                     c.fit.pse_hi, c.fit.jnd, c.fit.jnd_lo, c.fit.jnd_hi, c.weber, c.weber_lo, c.weber_hi);
        Json levels = Json::array();
        for (const trials::LevelCount& l : c.levels) levels.push_back({{"x_N_per_m", json_number(l.x)}, {"n", l.n}, {"k", l.k}});
        j["conditions"].push_back({{"block", c.block}, {"reference", c.reference},
                                   {"reference_N_per_m", json_number(c.reference_N_per_m)}, {"trials", c.fit.trials},
                                   {"pse_N_per_m", json_number(c.fit.pse)},
                                   {"pse_ci", {json_number(c.fit.pse_lo), json_number(c.fit.pse_hi)}},
                                   {"jnd_N_per_m", json_number(c.fit.jnd)},
                                   {"jnd_ci", {json_number(c.fit.jnd_lo), json_number(c.fit.jnd_hi)}},
                                   {"weber", json_number(c.weber)}, {"weber_ci", {json_number(c.weber_lo), json_number(c.weber_hi)}},
                                   {"converged", c.fit.converged}, {"png", c.png}, {"levels", levels}});
    }
    j["staircases"] = Json::array();
    for (const trials::StaircaseResult& s : a.staircases) {
        std::fprintf(text, "%s (%s): %d trials, %zu reversals, threshold %.4g\n", s.block.c_str(), s.session_dir.c_str(),
                     s.trials, s.reversal_levels.size(), s.threshold);
        j["staircases"].push_back({{"block", s.block}, {"session", s.session_dir}, {"trials", s.trials},
                                   {"reversals", s.reversal_levels}, {"threshold", json_number(s.threshold)}});
    }
    j["quests"] = Json::array();
    for (const trials::QuestResult& q : a.quests) {
        std::fprintf(text, "%s (%s): QUEST, %d trials, threshold %.4g\n", q.block.c_str(), q.session_dir.c_str(), q.trials,
                     q.threshold);
        j["quests"].push_back(
            {{"block", q.block}, {"session", q.session_dir}, {"trials", q.trials}, {"threshold", json_number(q.threshold)}});
    }
    j["magnitudes"] = Json::array();
    for (const trials::MagnitudeResult& m : a.magnitudes) {
        std::fprintf(text, "%s: %d magnitude estimates: exponent %.3f [%.3f, %.3f], r2 %.3f\n", m.block.c_str(), m.trials,
                     m.exponent, m.exponent_lo, m.exponent_hi, m.r2);
        Json levels = Json::array();
        for (const trials::MagnitudeLevel& l : m.levels)
            levels.push_back({{"condition", l.condition}, {"x_N_per_m", json_number(l.x_N_per_m)},
                              {"geometric_mean", json_number(l.geometric_mean)}, {"n", l.n}});
        j["magnitudes"].push_back({{"block", m.block}, {"trials", m.trials}, {"exponent", json_number(m.exponent)},
                                   {"exponent_ci", {json_number(m.exponent_lo), json_number(m.exponent_hi)}},
                                   {"scale", json_number(m.scale)}, {"r2", json_number(m.r2)}, {"png", m.png},
                                   {"levels", levels}});
    }
    std::fprintf(text, "wrote %s\n", a.table.c_str());
    if (o.json) print_json(j);
    return 0;
}

int run_plan(const TrialsPlanOptions& o) {
    const trials::Protocol protocol = trials::load_protocol(o.protocol);
    const trials::SessionPlan plan = plan_of(protocol, o);
    print_plan(o.json ? stderr : stdout, plan);
    if (o.json) print_json(plan_json(plan));
    return 0;
}

/// The options that pick a session: the protocol, the participant, the counterbalancing row
/// and the session number (plan and run take the same).
void add_session_options(CLI::App* cmd, TrialsPlanOptions& o) {
    cmd->add_option("protocol", o.protocol, "the study's protocol (.toml; assets/protocols/ has an example)")
        ->type_name("PROTOCOL.toml")
        ->required();
    cmd->add_option("--participant", o.participant, "a pseudonymous id (letters, digits, _ and -)")->type_name("ID")->required();
    cmd->add_option("--participant-index", o.participant_index, "the counterbalancing row (default: the id's number)")
        ->type_name("N")
        ->check(integer_in(0, 1000000));
    cmd->add_option("--session", o.session, "the session number")->type_name("N")->check(integer_in(1, 1000))->capture_default_str();
}

}  // namespace

void add_trials(CLI::App& app, int& status) {
    CLI::App* t = app.add_subcommand("trials", "user studies from a protocol: 'trials plan', 'trials run', 'trials analyze'");
    t->require_subcommand(0, 1);
    t->callback([t] {
        if (t->get_subcommands().empty())
            throw UsageError("expected 'trials plan', 'trials run' or 'trials analyze' (see 'op-haptics-cli trials --help')");
    });
    auto o = std::make_shared<TrialsPlanOptions>();
    CLI::App* plan = t->add_subcommand("plan", "check a study protocol and print one session's planned trials");
    add_session_options(plan, *o);
    plan->add_flag("--json", o->json, "one JSON object on stdout, the text on stderr (fields below)");
    plan->footer(kPlanAbout);
    plan->callback([o, &status] { status = run_plan(*o); });

    auto r = std::make_shared<TrialsRunOptions>();
    CLI::App* run = t->add_subcommand("run", "run or resume one session with the simulated observer");
    add_session_options(run, *r);
    run->add_option("--out", r->out, "where the study's sessions go")->type_name("DIR")->required();
    run->add_option("--device", r->device,
                    "the simulated device the observer presses through: trajectory (the press played exactly), "
                    "hand (a simulated hand follows it), spidar-sim (that hand holds the simulated SPIDAR-G6)")
        ->type_name("KIND")
        ->capture_default_str();
    run->add_option("--observer", r->observer,
                    "the simulated participant: weber=W (its Weber fraction, 0 < W <= 2), exponent=A (its magnitude "
                    "estimates are (perceived N/m)^A, 0 < A <= 5, default 1), seed=S (required: a person's sessions run "
                    "in the app's study mode)")
        ->type_name("weber=W,exponent=A,seed=S")
        ->required();
    run->add_option("--experimenter", r->experimenter, "recorded in session.json")->type_name("NAME");
    run->add_option("--log-rate", r->log_rate_hz, "rows per second of each interval's tick log (a 1 kHz log is ~0.5 MB a press)")
        ->type_name("HZ")
        ->check(CLI::Range(1.0, 1000.0))
        ->capture_default_str();
    run->footer(kRunAbout);
    run->callback([r, &status] { status = run_run(*r); });

    auto a = std::make_shared<TrialsAnalyzeOptions>();
    CLI::App* analyze = t->add_subcommand("analyze", "fit the psychometric functions, staircases, QUEST and magnitudes of a study's sessions");
    analyze->add_option("dir", a->dir, "a study's folder (or a session's), as 'trials run --out' filled it")->type_name("DIR")->required();
    analyze->add_option("--fit", a->fit, "the psychometric function fitted to two-interval blocks")
        ->type_name("normal|logistic")
        ->check(CLI::IsMember({"normal", "logistic"}))
        ->capture_default_str();
    analyze->add_flag("--json", a->json, "one JSON object on stdout, the text on stderr (fields below)");
    analyze->footer(kAnalyzeAbout);
    analyze->callback([a, &status] { status = run_analyze(*a); });
}

}  // namespace oph::cli
