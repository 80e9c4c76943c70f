// `trials analyze DIR` (issue 14): every session's trials.csv under DIR, pooled. Per
// two-interval constant-stimuli block, the psychometric function over the comparison's felt
// stiffness (N/m: its peak force over its peak deflection, as the observer and a person feel
// it), with PSE, JND and the Weber fraction JND / reference stiffness; per staircase block
// and session, the threshold from its late reversals. Writes DIR/analysis/: one PNG per
// fitted block and the merged table trials.tsv.gz (BIDS-style: headerless, with a JSON
// sidecar naming the columns).
#pragma once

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

struct StudyAnalysis {
    int sessions = 0;
    int trials = 0;                 ///< rows with status done
    std::vector<ConditionResult> conditions;
    std::vector<StaircaseResult> staircases;
    std::string table;              ///< DIR/analysis/trials.tsv.gz
};

/// Analyses DIR (a study folder, a session folder, or any folder above them).
/// std::runtime_error naming the file and line for a trials.csv it cannot read, or when DIR
/// holds no trials.csv.
StudyAnalysis analyze_study(const std::string& dir);

}  // namespace oph::trials
