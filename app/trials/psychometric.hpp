// The psychometric function of a two-interval discrimination, fitted by maximum likelihood
// (issue 14, `trials analyze`): P(the comparison is judged stiffer | x) = Phi((x - mu) /
// sigma), a cumulative normal over the comparison's stimulus x. The PSE is mu; the JND is
// the distance from the PSE to the 75 % point, sigma Phi^-1(0.75) = 0.6745 sigma; the
// Weber fraction is JND / reference. Confidence intervals by parametric bootstrap (seeded).
#pragma once

#include <cstdint>
#include <vector>

namespace oph::trials {

/// Trials at one stimulus level: n presented, k judged "comparison stiffer".
struct LevelCount {
    double x = 0.0;
    int n = 0, k = 0;
};

struct PsychometricFit {
    double pse = 0.0, sigma = 0.0;   ///< mu and sigma of the cumulative normal (x's units)
    double jnd = 0.0;                ///< 0.6745 sigma
    double log_likelihood = 0.0;
    bool converged = false;
    double pse_lo = 0.0, pse_hi = 0.0, jnd_lo = 0.0, jnd_hi = 0.0;  ///< 95 % bootstrap intervals
    int trials = 0;
};

/// The fraction of the normal below the 75 % point: Phi^-1(0.75).
inline constexpr double kJndPerSigma = 0.6744897501960817;

/// The maximum-likelihood fit (Newton's method on (mu, log sigma) from a moment start, with
/// step halving; the likelihood of each level clamped away from 0 and 1), then
/// `bootstrap` parametric resamples from the fit, seeded by `seed`, for the intervals
/// (0: none). std::invalid_argument for fewer than two levels or no trials.
PsychometricFit fit_cumulative_normal(const std::vector<LevelCount>& levels, int bootstrap = 200, std::uint64_t seed = 1);

/// Phi(z), the standard normal's distribution function.
double normal_cdf(double z);

}  // namespace oph::trials
