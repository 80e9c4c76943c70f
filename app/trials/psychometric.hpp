// The psychometric function of a two-interval discrimination, fitted by maximum likelihood
// (issue 14, `trials analyze`): P(the comparison is judged stiffer | x) = F((x - mu) / s)
// over the comparison's stimulus x, with F the cumulative normal Phi (s = sigma) or the
// logistic 1 / (1 + e^-z). The PSE is mu; the JND is the distance from the PSE to the 75 %
// point: 0.6745 sigma for the normal, s ln 3 for the logistic. The Weber fraction is JND /
// reference. Confidence intervals by parametric bootstrap (seeded).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace oph::trials {

/// Trials at one stimulus level: n presented, k judged "comparison stiffer".
struct LevelCount {
    double x = 0.0;
    int n = 0, k = 0;
};

enum class PsychometricFunction { CumulativeNormal, Logistic };
/// "normal" or "logistic"; std::invalid_argument naming the value otherwise.
PsychometricFunction parse_psychometric_function(const std::string& name);
const char* to_string(PsychometricFunction f);

struct PsychometricFit {
    PsychometricFunction function = PsychometricFunction::CumulativeNormal;
    double pse = 0.0, sigma = 0.0;   ///< mu and the scale s (x's units): sigma for the normal
    double jnd = 0.0;                ///< 0.6745 sigma, or s ln 3
    double p(double x) const;        ///< the fitted F((x - pse) / sigma)
    double log_likelihood = 0.0;
    bool converged = false;
    double pse_lo = 0.0, pse_hi = 0.0, jnd_lo = 0.0, jnd_hi = 0.0;  ///< 95 % bootstrap intervals
    int trials = 0;
};

/// The 75 % point in units of the scale: Phi^-1(0.75) for the normal, ln 3 for the logistic.
inline constexpr double kJndPerSigma = 0.6744897501960817;
inline constexpr double kJndPerLogisticScale = 1.0986122886681098;

/// The maximum-likelihood fit (Newton's method on (mu, log sigma) from a moment start, with
/// step halving; the likelihood of each level clamped away from 0 and 1), then
/// `bootstrap` parametric resamples from the fit, seeded by `seed`, for the intervals
/// (0: none). std::invalid_argument for fewer than two levels or no trials.
PsychometricFit fit_psychometric(const std::vector<LevelCount>& levels,
                                 PsychometricFunction function = PsychometricFunction::CumulativeNormal,
                                 int bootstrap = 200, std::uint64_t seed = 1);

/// Phi(z), the standard normal's distribution function.
double normal_cdf(double z);

}  // namespace oph::trials
