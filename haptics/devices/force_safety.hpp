// The device layer's safety on the force (and torque) sent to a haptic device, applied every
// tick in this order:
//   1. NaN guard: a non-finite request is replaced by the last safe output (held) and counted;
//   2. clamp: |F| <= max_force_N and |tau| <= max_torque_Nm, scaled down keeping direction
//      (clamped, never zeroed);
//   3. rate limit: |F_k - F_{k-1}| <= max_force_rate_N_per_s x dt (and the same for torque);
//   4. gain: the soft-start ramp (0 -> 1 linearly over soft_start_s after enable()) times an
//      external gain in [0, 1] (the device's own: SpidarDevice's ramp to zero after a
//      reconnect).
// The rate limit acts before the gain, so a disable or the external gain ramps down at its own
// pace, not the rate limit's. The session's physics watchdog (watchdog.hpp) scales the force
// before the device sees it, so its ramp does pass through the rate limit: the output reaches
// zero at most max_force_N / max_force_rate_N_per_s after the request did; validate() keeps
// that lag (and the torque's) within kMaxSafetyLag_s, the watchdog's 50 ms budget.
#pragma once

#include <cstdint>
#include <string>

#include "engine/math.hpp"

namespace oph::haptics {

struct SafetySettings {
    double max_force_N = 6.0;              ///< |F| clamp (N), > 0
    double max_torque_Nm = 0.1;            ///< |tau| clamp (N m), > 0
    double max_force_rate_N_per_s = 2000.0;    ///< |dF/dt| limit (N/s), > 0
    double max_torque_rate_Nm_per_s = 40.0;    ///< |dtau/dt| limit (N m/s), > 0
    double soft_start_s = 0.5;             ///< ramp time after enable() (s), >= 0 (0 = at once)
};
/// The largest max_force_N / max_force_rate_N_per_s (and torque) validate() accepts (s).
inline constexpr double kMaxSafetyLag_s = 0.005;
/// Empty when usable, else the field, value and range.
std::string validate(const SafetySettings& s);

/// What the filter did, counted since construction (plain data).
struct SafetyStatus {
    std::uint64_t ticks = 0;
    std::uint64_t non_finite = 0;      ///< requests replaced by the held output (NaN guard)
    std::uint64_t clamped = 0;         ///< ticks whose force or torque was clamped
    std::uint64_t rate_limited = 0;    ///< ticks whose change was limited
    bool holding = false;              ///< the last request was non-finite (output held)
    double gain = 0.0;                 ///< the last soft-start x external gain applied
};

class ForceSafety {
public:
    /// Throws std::invalid_argument with validate()'s message.
    explicit ForceSafety(const SafetySettings& settings = {});

    /// Starts the soft-start ramp at time t (s). Before enable() the output is zero.
    void enable(double time_s);
    /// Output zero from now on (the next enable() ramps up again).
    void disable();
    bool enabled() const { return enabled_; }

    /// The safe output for the request at time t (s); `external_gain` in [0, 1] scales it
    /// (a non-finite or out-of-range gain counts as 0). Allocation-free.
    void filter(double time_s, const Vec3& force_N, const Vec3& torque_Nm, double external_gain, Vec3& force_out_N,
                Vec3& torque_out_Nm);

    const SafetyStatus& status() const { return status_; }
    const SafetySettings& settings() const { return settings_; }

private:
    SafetySettings settings_;
    SafetyStatus status_;
    bool enabled_ = false;
    bool started_ = false;            ///< a filter() call has set last_time_s_
    double enable_time_s_ = 0.0;
    double last_time_s_ = 0.0;
    Vec3 limited_force_N_ = Vec3::Zero();    ///< after the rate limit, before the gain
    Vec3 limited_torque_Nm_ = Vec3::Zero();
    Vec3 safe_force_N_ = Vec3::Zero();       ///< the last clamped finite request
    Vec3 safe_torque_Nm_ = Vec3::Zero();
};

}  // namespace oph::haptics
