// The physics watchdog of the haptic loop: if the physics side stops publishing surface
// snapshots, the rendered force ramps to zero, and it ramps back when publishing resumes.
//
//   gain(t): 1 while the last publish is at most timeout_s old; after that it falls linearly
//   to 0 over ramp_down_s (so the force is zero at most timeout_s + ramp_down_s after the
//   last publish: 20 + 25 = 45 ms by default, within the 50 ms of the specification); after a
//   new publish it rises linearly to 1 over ramp_up_s.
#pragma once

#include <cstdint>
#include <string>

namespace oph::haptics {

struct WatchdogSettings {
    double timeout_s = 0.020;   ///< a publish older than this trips it (s); > 0
    double ramp_down_s = 0.025; ///< then the gain falls 1 -> 0 over this (s); > 0
    double ramp_up_s = 0.100;   ///< after a publish it rises 0 -> 1 over this (s); > 0
};
/// Empty when usable, else the field, value and range.
std::string validate(const WatchdogSettings& s);

class Watchdog {
public:
    /// Throws std::invalid_argument with validate()'s message. Starts fed at time_s.
    explicit Watchdog(const WatchdogSettings& settings = {}, double time_s = 0.0);
    /// The physics side published at time t (s).
    void feed(double time_s);
    /// Advances to time t (s) and returns the gain in [0, 1]. Allocation-free.
    double update(double time_s);
    double gain() const { return gain_; }
    /// The last publish is older than timeout_s.
    bool tripped() const { return tripped_; }
    /// Times it has tripped.
    std::uint64_t trips() const { return trips_; }
    const WatchdogSettings& settings() const { return settings_; }

private:
    WatchdogSettings settings_;
    double last_feed_s_;
    double last_update_s_;
    double gain_ = 1.0;
    bool tripped_ = false;
    std::uint64_t trips_ = 0;
};

}  // namespace oph::haptics
