// The physics watchdog of the haptic loop: if the physics side stops publishing surface
// snapshots, the rendered force ramps to zero, and it ramps back when publishing resumes.
//
//   gain(t): 1 while the last publish is at most timeout_s old; after that it falls linearly
//   to 0 over ramp_down_s; after a new publish it rises linearly to 1 over ramp_up_s.
//
// The 50 ms bound of the specification, for every session (session.cpp): physics dt_s <=
// kMaxHapticPhysicsDt_s (20 ms), the timeout is max(20 ms, 1.5 dt) <= 30 ms, the ramp 15 ms,
// and the device's rate limit may lag the ramp's end by at most max_force_N /
// max_force_rate_N_per_s <= kMaxSafetyLag_s (5 ms, force_safety.hpp): 30 + 15 + 5 = 50 ms.
#pragma once

#include <cstdint>
#include <string>

namespace oph::haptics {

/// The longest physics step (s) a haptic session accepts (physics >= 50 Hz).
inline constexpr double kMaxHapticPhysicsDt_s = 0.020;
/// The longest the force after the watchdog may take to reach zero (s): the specification.
inline constexpr double kWatchdogZeroBound_s = 0.050;

struct WatchdogSettings {
    double timeout_s = 0.020;   ///< a publish older than this trips it (s); > 0
    double ramp_down_s = 0.015; ///< then the gain falls 1 -> 0 over this (s); > 0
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
