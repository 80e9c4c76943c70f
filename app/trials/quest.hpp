// QUEST (Watson & Pelli 1983): a Bayesian adaptive procedure. The unknown threshold T is
// tracked as a posterior over a grid of log10 intensities; each trial is placed at the
// posterior's mean (King-Smith et al. 1994 found the mean better than the mode), and each
// answer multiplies the posterior by its likelihood under a Weibull psychometric function
// in log units (PsychoPy's QuestHandler, Psychtoolbox's Quest):
//   P(correct | x, T) = delta gamma + (1 - delta) (1 - (1 - gamma) exp(-10^(beta (x - T + eps))))
// with eps chosen so that P(correct | x = T) = p_threshold. Defaults: p_threshold 0.82,
// beta 3.5, delta 0.01, gamma 0.5 (two intervals), grain 0.01, range 5 log10 units.
//
// Levels: a trial's level (the compared parameter's value) is offset + 10^x, so that for a
// two-interval discrimination x is the log10 of the comparison's distance above the
// reference (offset = the reference's value), clamped to [min, max] with min > offset.
// It is finished after n_trials trials (a fixed bound).
#pragma once

#include <string>
#include <vector>

namespace oph::trials {

struct QuestSettings {
    double start = 0.6;        ///< the prior's guess of the threshold level (the parameter's units)
    double start_sd = 0.5;     ///< the prior's sd, log10 units
    double p_threshold = 0.82;
    double beta = 3.5, delta = 0.01, gamma = 0.5;
    double grain = 0.01;       ///< the grid step, log10 units
    double range = 5.0;        ///< the grid's width around the guess, log10 units
    int n_trials = 40;
    double min = 0.5, max = 1.0;  ///< levels are clamped here (min > offset)
    double offset = 0.0;          ///< the level of intensity zero: the reference's value
};

/// Empty when usable, else what is wrong, naming the field and value.
std::string quest_problem(const QuestSettings& s);

class Quest {
public:
    /// std::invalid_argument with quest_problem's text for bad settings.
    explicit Quest(QuestSettings settings);

    /// The level of the next trial: offset + 10^(posterior mean), clamped to [min, max].
    double level() const;
    /// Records the answer to a trial at `level` (normally level()).
    void respond(double level, bool correct);
    void respond(bool correct) { respond(level(), correct); }
    bool finished() const { return trials_ >= s_.n_trials; }
    int trials() const { return trials_; }

    /// The posterior's mean and sd of T (log10 units).
    double mean_log() const;
    double sd_log() const;
    /// The threshold as a level: offset + 10^mean_log().
    double threshold() const;
    /// P(correct | intensity x, threshold t), both log10.
    double p_correct(double x, double t) const;
    /// eps: the Weibull's shift that puts p_threshold at x = T.
    double epsilon() const { return eps_; }
    const QuestSettings& settings() const { return s_; }

private:
    QuestSettings s_;
    double eps_ = 0.0;
    std::vector<double> t_;         ///< the grid of thresholds, log10
    std::vector<double> log_post_;  ///< unnormalised log posterior (its max kept at 0)
    int trials_ = 0;
};

}  // namespace oph::trials
