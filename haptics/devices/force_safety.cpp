#include "haptics/devices/force_safety.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace oph::haptics {

std::string validate(const SafetySettings& s) {
    std::ostringstream o;
    auto positive = [&](const char* name, double v, const char* unit) {
        if (o.str().empty() && !(v > 0.0 && std::isfinite(v))) o << name << " = " << v << ": expected > 0 " << unit;
    };
    positive("max_force_N", s.max_force_N, "N");
    positive("max_torque_Nm", s.max_torque_Nm, "N m");
    positive("max_force_rate_N_per_s", s.max_force_rate_N_per_s, "N/s");
    positive("max_torque_rate_Nm_per_s", s.max_torque_rate_Nm_per_s, "N m/s");
    if (o.str().empty() && s.max_force_N / s.max_force_rate_N_per_s > kMaxSafetyLag_s * (1.0 + 1e-9))
        o << "max_force_rate_N_per_s = " << s.max_force_rate_N_per_s << ": expected >= max_force_N / "
          << kMaxSafetyLag_s << " s = " << s.max_force_N / kMaxSafetyLag_s << " N/s (the watchdog's 50 ms budget)";
    if (o.str().empty() && s.max_torque_Nm / s.max_torque_rate_Nm_per_s > kMaxSafetyLag_s * (1.0 + 1e-9))
        o << "max_torque_rate_Nm_per_s = " << s.max_torque_rate_Nm_per_s << ": expected >= max_torque_Nm / "
          << kMaxSafetyLag_s << " s = " << s.max_torque_Nm / kMaxSafetyLag_s << " N m/s (the watchdog's 50 ms budget)";
    if (o.str().empty() && !(s.soft_start_s >= 0.0 && s.soft_start_s <= 60.0))
        o << "soft_start_s = " << s.soft_start_s << ": expected [0, 60] s";
    return o.str();
}

ForceSafety::ForceSafety(const SafetySettings& settings) : settings_(settings) {
    if (const std::string e = validate(settings); !e.empty()) throw std::invalid_argument("safety: " + e);
}

void ForceSafety::enable(double time_s) {
    enabled_ = true;
    enable_time_s_ = time_s;
}

void ForceSafety::disable() { enabled_ = false; }

namespace {

// Scales v down to at most max in magnitude (never zeroes it); true when it did.
bool clamp_norm(Vec3& v, double max) {
    const double n = v.norm();
    if (n <= max) return false;
    v *= max / n;
    return true;
}

}  // namespace

void ForceSafety::filter(double t, const Vec3& force_N, const Vec3& torque_Nm, double external_gain, Vec3& f_out,
                         Vec3& tau_out) {
    ++status_.ticks;
    // 1. NaN guard: hold the last safe request
    Vec3 f = safe_force_N_, tau = safe_torque_Nm_;
    status_.holding = !(force_N.allFinite() && torque_Nm.allFinite());
    if (status_.holding) {
        ++status_.non_finite;
    } else {
        f = force_N;
        tau = torque_Nm;
        // 2. clamp, never zero
        const bool cf = clamp_norm(f, settings_.max_force_N);
        const bool ct = clamp_norm(tau, settings_.max_torque_Nm);
        if (cf || ct) ++status_.clamped;
        safe_force_N_ = f;
        safe_torque_Nm_ = tau;
    }
    // 3. rate limit over the time since the last call (none on the first call or a repeat)
    const double dt = started_ ? std::max(0.0, t - last_time_s_) : 0.0;
    if (started_) {
        Vec3 df = f - limited_force_N_, dtau = tau - limited_torque_Nm_;
        const bool rf = clamp_norm(df, settings_.max_force_rate_N_per_s * dt);
        const bool rt = clamp_norm(dtau, settings_.max_torque_rate_Nm_per_s * dt);
        if (rf || rt) ++status_.rate_limited;
        limited_force_N_ += df;
        limited_torque_Nm_ += dtau;
    } else {
        // the first output starts from zero: the soft start (gain 0 at enable) makes it safe
        limited_force_N_ = f;
        limited_torque_Nm_ = tau;
    }
    started_ = true;
    last_time_s_ = t;
    // 4. gain: soft start x external
    double g = 0.0;
    if (enabled_) {
        g = settings_.soft_start_s > 0.0 ? std::clamp((t - enable_time_s_) / settings_.soft_start_s, 0.0, 1.0) : 1.0;
    }
    const double ext = (std::isfinite(external_gain) && external_gain >= 0.0) ? std::min(external_gain, 1.0) : 0.0;
    g *= ext;
    status_.gain = g;
    f_out = g * limited_force_N_;
    tau_out = g * limited_torque_Nm_;
}

}  // namespace oph::haptics
