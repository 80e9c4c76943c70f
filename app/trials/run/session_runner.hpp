// Runs one study session with the simulated observer (issue 14, `trials run`): the planned
// trials in order (study_session.hpp keeps the files and the plan's state), each felt by the
// observer through the haptic loop, every result saved as it happens, and resumed after a
// crash by running the same command again. Nothing is lost or written twice.
#pragma once

#include <functional>
#include <string>

#include "app/trials/run/observer.hpp"
#include "app/trials/run/study_session.hpp"
#include "app/trials/session_plan.hpp"

namespace oph::trials {

struct RunSettings {
    std::string out_dir;            ///< DIR; the session goes to session_dir(DIR, ...)
    ObserverParams observer;
    std::string experimenter;       ///< recorded in session.json
    double log_rate_hz = 1000.0;    ///< the servo logs' rows per second (the haptic rate, or fewer)
    std::string device = "trajectory";  ///< the simulated device the observer presses through
};

struct SessionOutcome {
    std::string dir;
    int planned = 0;
    int done = 0;                   ///< rows with status done (all attempts of this and earlier runs)
    int skipped = 0;                ///< staircase trials not needed (it had finished)
    int resumed_at = -1;            ///< the first trial this run ran, when the session had been opened before
    bool complete = false;
};


/// Runs (or resumes) the session of `plan` from `protocol`. `after_trial` (optional) is
/// called after each trial's row is safe on disk, with its index. std::runtime_error naming
/// the file and field for an unwritable DIR (before trial 1), a session.json of another
/// plan, or a saved row that disagrees with the plan.
SessionOutcome run_session(const Protocol& protocol, const SessionPlan& plan, const RunSettings& settings,
                           const std::function<void(int)>& after_trial = {});

}  // namespace oph::trials
