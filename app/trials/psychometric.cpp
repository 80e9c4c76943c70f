#include "app/trials/psychometric.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "app/trials/seeded_rng.hpp"

namespace oph::trials {

double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

PsychometricFunction parse_psychometric_function(const std::string& name) {
    if (name == "normal") return PsychometricFunction::CumulativeNormal;
    if (name == "logistic") return PsychometricFunction::Logistic;
    throw std::invalid_argument("'" + name + "': expected normal or logistic");
}

const char* to_string(PsychometricFunction f) {
    return f == PsychometricFunction::Logistic ? "logistic" : "normal";
}

namespace {

double normal_pdf(double z) { return std::exp(-0.5 * z * z) / std::sqrt(2.0 * M_PI); }
double logistic_cdf(double z) { return 1.0 / (1.0 + std::exp(-z)); }

/// F(z) and its derivative f(z).
double cdf(PsychometricFunction F, double z) {
    return F == PsychometricFunction::Logistic ? logistic_cdf(z) : normal_cdf(z);
}
double pdf(PsychometricFunction F, double z) {
    if (F == PsychometricFunction::Logistic) {
        const double p = logistic_cdf(z);
        return p * (1.0 - p);
    }
    return normal_pdf(z);
}

double log_likelihood(const std::vector<LevelCount>& L, PsychometricFunction F, double mu, double sigma) {
    double ll = 0.0;
    for (const LevelCount& l : L) {
        const double p = std::clamp(cdf(F, (l.x - mu) / sigma), 1e-12, 1.0 - 1e-12);
        ll += l.k * std::log(p) + (l.n - l.k) * std::log(1.0 - p);
    }
    return ll;
}

/// Gradient and Fisher information of the log-likelihood in (mu, s = log sigma).
void score(const std::vector<LevelCount>& L, PsychometricFunction F, double mu, double sigma, double g[2], double H[3]) {
    g[0] = g[1] = H[0] = H[1] = H[2] = 0.0;
    for (const LevelCount& l : L) {
        const double z = (l.x - mu) / sigma;
        const double p = std::clamp(cdf(F, z), 1e-12, 1.0 - 1e-12);
        const double f = pdf(F, z);
        const double w = (l.k - l.n * p) / (p * (1.0 - p));  // dLL/dp
        const double dp_dmu = -f / sigma, dp_ds = -f * z;   // d p / d mu, d p / d log sigma
        g[0] += w * dp_dmu;
        g[1] += w * dp_ds;
        const double info = l.n / (p * (1.0 - p));           // Fisher: E[-d2LL/dp2] n
        H[0] += info * dp_dmu * dp_dmu;
        H[1] += info * dp_dmu * dp_ds;
        H[2] += info * dp_ds * dp_ds;
    }
}

PsychometricFit ml_fit(const std::vector<LevelCount>& L, PsychometricFunction F) {
    // start: the level nearest 50 % for mu, a quarter of the span for sigma
    double lo = 1e300, hi = -1e300, best = 1e300, mu = 0.0;
    int trials = 0;
    for (const LevelCount& l : L) {
        lo = std::min(lo, l.x);
        hi = std::max(hi, l.x);
        trials += l.n;
        const double d = std::abs(static_cast<double>(l.k) / std::max(l.n, 1) - 0.5);
        if (d < best) {
            best = d;
            mu = l.x;
        }
    }
    double s = std::log(std::max(0.25 * (hi - lo), 1e-12));
    PsychometricFit f;
    f.function = F;
    f.trials = trials;
    double ll = log_likelihood(L, F, mu, std::exp(s));
    for (int it = 0; it < 100; ++it) {  // Fisher scoring with step halving: a fixed bound
        double g[2], H[3];
        score(L, F, mu, std::exp(s), g, H);
        const double det = H[0] * H[2] - H[1] * H[1];
        if (!(det > 0.0)) break;
        double dmu = (H[2] * g[0] - H[1] * g[1]) / det, ds = (H[0] * g[1] - H[1] * g[0]) / det;
        ds = std::clamp(ds, -1.0, 1.0);
        bool improved = false;
        for (int h = 0; h < 30; ++h, dmu *= 0.5, ds *= 0.5) {
            const double next = log_likelihood(L, F, mu + dmu, std::exp(s + ds));
            if (next >= ll) {
                mu += dmu;
                s += ds;
                improved = next - ll > 1e-12;
                ll = next;
                break;
            }
        }
        if (!improved) {
            f.converged = std::abs(g[0]) * std::exp(s) < 1e-6 * trials + 1e-9 || std::abs(dmu) < 1e-12;
            break;
        }
    }
    f.pse = mu;
    f.sigma = std::exp(s);
    f.jnd = (F == PsychometricFunction::Logistic ? kJndPerLogisticScale : kJndPerSigma) * f.sigma;
    f.log_likelihood = ll;
    return f;
}

double percentile(std::vector<double> v, double q) {
    std::sort(v.begin(), v.end());
    const double at = q * static_cast<double>(v.size() - 1);
    const std::size_t i = static_cast<std::size_t>(at);
    return i + 1 < v.size() ? v[i] + (at - static_cast<double>(i)) * (v[i + 1] - v[i]) : v.back();
}

}  // namespace

double PsychometricFit::p(double x) const { return cdf(function, (x - pse) / sigma); }

PsychometricFit fit_psychometric(const std::vector<LevelCount>& levels, PsychometricFunction function, int bootstrap,
                                 std::uint64_t seed) {
    int trials = 0;
    for (const LevelCount& l : levels) trials += l.n;
    if (levels.size() < 2 || trials == 0)
        throw std::invalid_argument("psychometric fit: needs at least two stimulus levels with trials (have " +
                                    std::to_string(levels.size()) + " levels, " + std::to_string(trials) + " trials)");
    PsychometricFit f = ml_fit(levels, function);
    f.pse_lo = f.pse_hi = f.pse;
    f.jnd_lo = f.jnd_hi = f.jnd;
    if (bootstrap <= 0) return f;
    SeededRng rng(seed);
    std::vector<double> pses, jnds;
    std::vector<LevelCount> sample = levels;
    for (int b = 0; b < bootstrap; ++b) {
        for (std::size_t i = 0; i < levels.size(); ++i) {
            const double p = f.p(levels[i].x);
            int k = 0;
            for (int t = 0; t < levels[i].n; ++t) k += rng.unit() < p;
            sample[i].k = k;
        }
        const PsychometricFit r = ml_fit(sample, function);
        pses.push_back(r.pse);
        jnds.push_back(r.jnd);
    }
    f.pse_lo = percentile(pses, 0.025);
    f.pse_hi = percentile(pses, 0.975);
    f.jnd_lo = percentile(jnds, 0.025);
    f.jnd_hi = percentile(jnds, 0.975);
    return f;
}

}  // namespace oph::trials
