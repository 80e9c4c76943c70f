// An n-up/m-down staircase (Levitt 1971), with PsychoPy's StairHandler conventions:
//   - after n_down correct responses in a row the level steps down (harder), after n_up
//     wrong ones in a row it steps up; 1-up-2-down converges on 70.7 % correct, 1-up-3-down
//     on 79.4 %;
//   - a step whose direction differs from the previous step's is a reversal; its level is
//     kept, and the step size advances to the next entry of step_sizes (the last one stays);
//     the step at a reversal already uses the new size;
//   - step_type lin adds the step, log adds it in log10 units, db in decibels (level x
//     10^(step / 20)); the level is clamped to [min, max];
//   - it is finished once it has run n_trials trials and seen n_reversals reversals, or at
//     max_trials whatever it has seen (a fixed bound).
#pragma once

#include <string>
#include <vector>

namespace oph::trials {

enum class StepType { Linear, Log, Decibel };

/// "lin", "log", "db"; std::invalid_argument naming the value otherwise.
StepType parse_step_type(const std::string& name);
const char* to_string(StepType type);

struct StaircaseSettings {
    double start = 1.0;
    int n_up = 1, n_down = 2;
    std::vector<double> step_sizes{0.1};  ///< > 0 each, in the step type's units
    StepType step_type = StepType::Linear;
    int n_reversals = 8;
    int n_trials = 40;
    int max_trials = 120;                 ///< the bound: finished here in any case
    double min = 0.0, max = 1.0;
    int discard_reversals = 2;            ///< the threshold is the mean of the reversals after these
};

/// Empty when usable, else what is wrong, naming the field and value (start within
/// [min, max], min < max, positive sizes, log and db need min > 0, counts at least 1,
/// n_trials <= max_trials).
std::string staircase_problem(const StaircaseSettings& s);

class Staircase {
public:
    /// std::invalid_argument with staircase_problem's text for bad settings.
    explicit Staircase(StaircaseSettings settings);

    /// The level of the next trial.
    double level() const { return level_; }
    /// Records the response to the trial at level(), and moves the level.
    void respond(bool correct);
    bool finished() const;

    int trials() const { return trials_; }
    const std::vector<double>& reversal_levels() const { return reversals_; }
    /// Mean of the reversal levels after the first discard_reversals (all but the last
    /// when fewer), or NaN with no reversal.
    double threshold() const;
    const StaircaseSettings& settings() const { return s_; }

private:
    double stepped(double level, int direction, double size) const;

    StaircaseSettings s_;
    double level_;
    int trials_ = 0;
    int correct_run_ = 0, wrong_run_ = 0;
    int direction_ = 0;   ///< of the last step: -1 down, +1 up, 0 none yet
    std::vector<double> reversals_;
};

}  // namespace oph::trials
