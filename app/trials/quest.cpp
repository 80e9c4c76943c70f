#include "app/trials/quest.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace oph::trials {

std::string quest_problem(const QuestSettings& s) {
    std::ostringstream m;
    const auto finite = [](double v) { return std::isfinite(v); };
    if (!finite(s.min) || !finite(s.max) || !(s.min < s.max))
        m << "min = " << s.min << ", max = " << s.max << ": expected finite min < max";
    else if (!finite(s.offset) || !(s.min > s.offset))
        m << "min = " << s.min << ": QUEST works in log10 of the distance above " << s.offset
          << " (the reference), so min must be above it";
    else if (!finite(s.start) || s.start < s.min || s.start > s.max)
        m << "start = " << s.start << ": expected within [min, max] = [" << s.min << ", " << s.max << "]";
    else if (!(s.start_sd > 0.0) || s.start_sd > 10.0)
        m << "start_sd = " << s.start_sd << ": expected in (0, 10] log10 units";
    else if (!(s.gamma >= 0.0 && s.gamma < 1.0))
        m << "gamma = " << s.gamma << ": expected in [0, 1) (0.5 for two intervals)";
    else if (!(s.delta >= 0.0 && s.delta < 0.5))
        m << "delta = " << s.delta << ": expected in [0, 0.5)";
    else if (!(s.p_threshold > s.delta * s.gamma + (1 - s.delta) * s.gamma && s.p_threshold < 1.0 - s.delta * (1 - s.gamma)))
        m << "p_threshold = " << s.p_threshold << ": expected between the guess rate and the lapse ceiling";
    else if (!(s.beta > 0.0) || s.beta > 100.0)
        m << "beta = " << s.beta << ": expected in (0, 100]";
    else if (!(s.grain >= 1e-4) || s.grain > 1.0)
        m << "grain = " << s.grain << ": expected in [1e-4, 1] log10 units";
    else if (!(s.range >= 10.0 * s.grain) || s.range / s.grain > 100000.0)
        m << "range = " << s.range << ": expected 10 to 100000 grains wide";
    else if (s.n_trials < 1)
        m << "n_trials = " << s.n_trials << ": expected at least 1";
    return m.str();
}

Quest::Quest(QuestSettings settings) : s_(settings) {
    if (const std::string e = quest_problem(s_); !e.empty()) throw std::invalid_argument(e);
    // P(x = T) = p_threshold:  (1 - gamma) exp(-10^(beta eps)) = 1 - (p - delta gamma) / (1 - delta)
    const double q = (1.0 - (s_.p_threshold - s_.delta * s_.gamma) / (1.0 - s_.delta)) / (1.0 - s_.gamma);
    eps_ = std::log10(-std::log(q)) / s_.beta;
    const double guess = std::log10(s_.start - s_.offset);
    const int half = static_cast<int>(std::lround(0.5 * s_.range / s_.grain));
    for (int i = -half; i <= half; ++i) {
        const double t = guess + i * s_.grain;
        t_.push_back(t);
        const double z = (t - guess) / s_.start_sd;
        log_post_.push_back(-0.5 * z * z);  // the Gaussian prior
    }
}

double Quest::p_correct(double x, double t) const {
    const double w = 1.0 - (1.0 - s_.gamma) * std::exp(-std::pow(10.0, s_.beta * (x - t + eps_)));
    return s_.delta * s_.gamma + (1.0 - s_.delta) * w;
}

double Quest::mean_log() const {
    double sum = 0.0, wsum = 0.0;
    for (std::size_t i = 0; i < t_.size(); ++i) {
        const double w = std::exp(log_post_[i]);
        sum += w * t_[i];
        wsum += w;
    }
    return sum / wsum;
}

double Quest::sd_log() const {
    const double mu = mean_log();
    double sum = 0.0, wsum = 0.0;
    for (std::size_t i = 0; i < t_.size(); ++i) {
        const double w = std::exp(log_post_[i]);
        sum += w * (t_[i] - mu) * (t_[i] - mu);
        wsum += w;
    }
    return std::sqrt(sum / wsum);
}

double Quest::threshold() const { return s_.offset + std::pow(10.0, mean_log()); }

double Quest::level() const { return std::clamp(threshold(), s_.min, s_.max); }

void Quest::respond(double level, bool correct) {
    const double x = std::log10(std::max(level - s_.offset, 1e-300));
    double top = -1e300;
    for (std::size_t i = 0; i < t_.size(); ++i) {
        const double p = p_correct(x, t_[i]);
        log_post_[i] += std::log(std::max(correct ? p : 1.0 - p, 1e-300));
        top = std::max(top, log_post_[i]);
    }
    for (double& l : log_post_) l -= top;  // keep the largest at 0: no underflow over any number of trials
    ++trials_;
}

}  // namespace oph::trials
