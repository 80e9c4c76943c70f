// `trials analyze DIR` (issue 14): every session's trials.csv under DIR, pooled. Per
// two-interval constant-stimuli block, the psychometric function over the comparison's felt
// stiffness (N/m: its peak force over its peak deflection, as the observer and a person feel
// it), with PSE, JND and the Weber fraction JND / reference stiffness; per staircase block
// and session, the threshold from its late reversals; per QUEST block and session, its
// final posterior mean; per magnitude-estimation block, Stevens' power law m = c K^a fitted
// over the felt stiffness, with a bootstrap interval on the exponent a. Writes
// DIR/analysis/: one PNG per fitted block and the merged table trials.tsv.gz (BIDS-style:
// headerless, with a JSON sidecar naming the columns).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "app/trials/psychometric.hpp"

namespace oph::trials {

struct ConditionResult {
    std::string block;
    std::string reference;          ///< the reference setting ("stiffness=0.5")
    double reference_N_per_m = 0.0; ///< its felt stiffness
    std::vector<LevelCount> levels; ///< x: the comparison's felt stiffness (N/m)
    PsychometricFit fit;
    double weber = 0.0, weber_lo = 0.0, weber_hi = 0.0;
    std::string png;                ///< the figure's path
};

struct StaircaseResult {
    std::string block, session_dir;
    int trials = 0;
    std::vector<double> reversal_levels;
    double threshold = 0.0;         ///< mean of the reversals after the first two (the parameter's units)
};

struct QuestResult {
    std::string block, session_dir;
    int trials = 0;
    double threshold = 0.0;         ///< the posterior mean after the last trial (the parameter's units)
};

/// One magnitude-estimation condition: its felt stiffness and the answers' geometric mean.
struct MagnitudeLevel {
    std::string condition;          ///< "k_f=300"
    double x_N_per_m = 0.0;
    double geometric_mean = 0.0;
    int n = 0;
};

struct MagnitudeResult {
    std::string block;
    int trials = 0;
    double exponent = 0.0, exponent_lo = 0.0, exponent_hi = 0.0;  ///< a, with its 95 % bootstrap interval
    double scale = 0.0;             ///< c in m = c K^a (K in N/m)
    double r2 = 0.0;                ///< of the log-log fit over the trials
    std::vector<MagnitudeLevel> levels;
    std::string png;
};

struct StudyAnalysis {
    int sessions = 0;
    int trials = 0;                 ///< rows with status done
    PsychometricFunction function = PsychometricFunction::CumulativeNormal;
    std::vector<ConditionResult> conditions;
    std::vector<StaircaseResult> staircases;
    std::vector<QuestResult> quests;
    std::vector<MagnitudeResult> magnitudes;
    std::string table;              ///< DIR/analysis/trials.tsv.gz
};

/// Analyses DIR (a study folder, a session folder, or any folder above them).
/// std::runtime_error naming the file and line for a trials.csv it cannot read, or when DIR
/// holds no trials.csv.
StudyAnalysis analyze_study(const std::string& dir,
                            PsychometricFunction function = PsychometricFunction::CumulativeNormal);

/// Stevens' power law by least squares on (log10 K, log10 m) over trials, with `bootstrap`
/// case resamples (seeded) for the exponent's 95 % interval. std::invalid_argument for fewer
/// than two distinct stimuli or a non-positive value.
MagnitudeResult fit_power_law(const std::vector<double>& stimulus, const std::vector<double>& magnitude,
                              int bootstrap = 200, std::uint64_t seed = 1);

}  // namespace oph::trials
