#include "app/trials/staircase.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace oph::trials {

StepType parse_step_type(const std::string& name) {
    if (name == "lin") return StepType::Linear;
    if (name == "log") return StepType::Log;
    if (name == "db") return StepType::Decibel;
    throw std::invalid_argument("step_type = '" + name + "': expected lin, log or db");
}

const char* to_string(StepType type) {
    switch (type) {
        case StepType::Linear: return "lin";
        case StepType::Log: return "log";
        case StepType::Decibel: return "db";
    }
    return "?";
}

std::string staircase_problem(const StaircaseSettings& s) {
    std::ostringstream m;
    auto finite = [](double v) { return std::isfinite(v); };
    if (!finite(s.min) || !finite(s.max) || !(s.min < s.max))
        m << "min = " << s.min << ", max = " << s.max << ": expected finite min < max";
    else if (!finite(s.start) || s.start < s.min || s.start > s.max)
        m << "start = " << s.start << ": expected within [min, max] = [" << s.min << ", " << s.max << "]";
    else if (s.step_type != StepType::Linear && !(s.min > 0))
        m << "min = " << s.min << ": step_type " << to_string(s.step_type) << " needs levels above 0";
    else if (s.step_sizes.empty())
        m << "step_sizes is empty: give at least one step";
    else if (s.n_up < 1 || s.n_down < 1)
        m << "n_up = " << s.n_up << ", n_down = " << s.n_down << ": expected at least 1 each";
    else if (s.n_reversals < 1)
        m << "n_reversals = " << s.n_reversals << ": expected at least 1";
    else if (s.n_trials < 1 || s.max_trials < s.n_trials || s.max_trials > 100000)
        m << "n_trials = " << s.n_trials << ", max_trials = " << s.max_trials
          << ": expected 1 <= n_trials <= max_trials <= 100000";
    else if (s.discard_reversals < 0)
        m << "discard_reversals = " << s.discard_reversals << ": expected 0 or more";
    else
        for (std::size_t k = 0; k < s.step_sizes.size(); ++k)
            if (!finite(s.step_sizes[k]) || !(s.step_sizes[k] > 0)) {
                m << "step_sizes[" << k << "] = " << s.step_sizes[k] << ": expected a positive step";
                break;
            }
    return m.str();
}

Staircase::Staircase(StaircaseSettings settings) : s_(std::move(settings)), level_(s_.start) {
    if (const std::string p = staircase_problem(s_); !p.empty()) throw std::invalid_argument("staircase: " + p);
}

double Staircase::stepped(double level, int direction, double size) const {
    double next = level;
    switch (s_.step_type) {
        case StepType::Linear: next = level + direction * size; break;
        case StepType::Log: next = level * std::pow(10.0, direction * size); break;
        case StepType::Decibel: next = level * std::pow(10.0, direction * size / 20.0); break;
    }
    return std::clamp(next, s_.min, s_.max);
}

void Staircase::respond(bool correct) {
    ++trials_;
    int step = 0;
    if (correct) {
        wrong_run_ = 0;
        if (++correct_run_ >= s_.n_down) step = -1, correct_run_ = 0;
    } else {
        correct_run_ = 0;
        if (++wrong_run_ >= s_.n_up) step = +1, wrong_run_ = 0;
    }
    if (step == 0) return;
    if (direction_ != 0 && step != direction_) reversals_.push_back(level_);
    direction_ = step;
    const std::size_t k = std::min(reversals_.size(), s_.step_sizes.size() - 1);
    level_ = stepped(level_, step, s_.step_sizes[k]);
}

bool Staircase::finished() const {
    if (trials_ >= s_.max_trials) return true;
    return trials_ >= s_.n_trials && static_cast<int>(reversals_.size()) >= s_.n_reversals;
}

double Staircase::threshold() const {
    if (reversals_.empty()) return std::numeric_limits<double>::quiet_NaN();
    const std::size_t skip = std::min(static_cast<std::size_t>(s_.discard_reversals), reversals_.size() - 1);
    double sum = 0.0;
    for (std::size_t k = skip; k < reversals_.size(); ++k) sum += reversals_[k];
    return sum / static_cast<double>(reversals_.size() - skip);
}

}  // namespace oph::trials
