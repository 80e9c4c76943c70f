#include "haptics/session/watchdog.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace oph::haptics {

std::string validate(const WatchdogSettings& s) {
    std::ostringstream o;
    if (!(s.timeout_s > 0.0 && s.timeout_s <= 10.0)) o << "timeout_s = " << s.timeout_s << ": expected (0, 10] s";
    else if (!(s.ramp_down_s > 0.0 && s.ramp_down_s <= 10.0)) o << "ramp_down_s = " << s.ramp_down_s << ": expected (0, 10] s";
    else if (!(s.ramp_up_s > 0.0 && s.ramp_up_s <= 10.0)) o << "ramp_up_s = " << s.ramp_up_s << ": expected (0, 10] s";
    return o.str();
}

Watchdog::Watchdog(const WatchdogSettings& settings, double time_s)
    : settings_(settings), last_feed_s_(time_s), last_update_s_(time_s) {
    if (const std::string e = validate(settings); !e.empty()) throw std::invalid_argument("watchdog: " + e);
}

void Watchdog::feed(double time_s) { last_feed_s_ = time_s; }

double Watchdog::update(double t) {
    if (t < last_update_s_) last_update_s_ = last_feed_s_ = t;  // a restarted clock: re-base
    const double dt = std::max(0.0, t - last_update_s_);
    last_update_s_ = std::max(last_update_s_, t);
    const double age = t - last_feed_s_;
    if (age > settings_.timeout_s) {
        if (!tripped_) ++trips_;
        tripped_ = true;
        // the ramp starts at the timeout, not at this tick: never later than timeout + ramp
        const double since = std::min(dt, age - settings_.timeout_s);
        gain_ = gain_ - since / settings_.ramp_down_s;
        if (gain_ < 1e-9) gain_ = 0.0;  // rounding must not leave a residue of force
    } else {
        tripped_ = false;
        gain_ = std::min(1.0, gain_ + dt / settings_.ramp_up_s);
    }
    return gain_;
}

}  // namespace oph::haptics
