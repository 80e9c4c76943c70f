#include "app/trials/run/session_runner.hpp"

#include "app/trials/run/study_session.hpp"

namespace oph::trials {
namespace {

/// The observer of this session: its seed mixed with the session's, so that two
/// participants (or sessions) of one simulated observer draw independent noise.
ObserverParams session_observer(ObserverParams o, const SessionPlan& plan) {
    o.seed ^= plan.seed;
    return o;
}

/// The observer feels the current trial's intervals and answers.
TrialAnswer observe(const StudySession& s, const SimulatedObserver& observer, const RunSettings& rs) {
    const std::vector<IntervalSpec> intervals = s.intervals();
    std::vector<Felt> felt;
    for (const IntervalSpec& i : intervals)
        felt.push_back(feel_interval(s.scene_for(i.setting), i.log_path, rs.log_rate_hz, rs.device));
    TrialAnswer a;
    const int trial = s.current();
    if (intervals.size() == 2) {
        a.chosen = observer.choose_stiffer(felt[0], felt[1], trial);
        a.comparison = intervals[0].comparison ? felt[0] : felt[1];
        a.reference = intervals[0].comparison ? felt[1] : felt[0];
    } else {
        a.comparison = felt[0];
        a.magnitude = observer.magnitude(felt[0], trial);
    }
    a.rt_s = a.comparison.duration_s + a.reference.duration_s;  // the observer answers as the last press ends
    return a;
}

}  // namespace

SessionOutcome run_session(const Protocol& protocol, const SessionPlan& plan, const RunSettings& rs,
                           const std::function<void(int)>& after_trial) {
    check_observer_device(rs.device);  // before anything is written
    SessionSetup setup;
    setup.out_dir = rs.out_dir;
    setup.device = "simulated observer via " + rs.device;
    setup.experimenter = rs.experimenter;
    setup.observer = rs.observer;
    setup.log_rate_hz = rs.log_rate_hz;
    StudySession s(protocol, plan, setup);
    SessionOutcome out;
    out.dir = s.dir();
    out.planned = s.planned();
    out.resumed_at = s.resumed_at();
    const SimulatedObserver observer(session_observer(rs.observer, plan));
    while (!s.complete()) {
        const int i = s.current();
        if (!s.skip_if_finished()) s.answer(observe(s, observer, rs));
        if (after_trial) after_trial(i);
    }
    out.done = s.done();
    out.skipped = s.skipped();
    out.complete = true;
    return out;
}

}  // namespace oph::trials
