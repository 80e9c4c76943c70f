#include "haptics/session/metrics.hpp"

#include <algorithm>
#include <cmath>

namespace oph::haptics {

namespace {
constexpr double kSettleAllowance_s = 0.3;  // p2p and ζ are taken after this much of the hold
}  // namespace

double damping_ratio(const std::vector<double>& x, double noise_floor) {
    if (x.size() < 5) return 1.0;
    double mean = 0.0;
    for (double v : x) mean += v;
    mean /= static_cast<double>(x.size());
    // amplitudes of successive local maxima above the mean
    std::vector<double> peaks;
    for (std::size_t i = 1; i + 1 < x.size(); ++i) {
        const double a = x[i] - mean;
        if (a > noise_floor && x[i] >= x[i - 1] && x[i] > x[i + 1]) peaks.push_back(a);
    }
    if (peaks.size() < 2) return 1.0;
    // mean log decrement over the peaks (robust to one noisy pair)
    double sum = 0.0;
    int n = 0;
    for (std::size_t i = 0; i + 1 < peaks.size(); ++i) {
        sum += std::log(peaks[i] / peaks[i + 1]);
        ++n;
    }
    const double delta = std::max(0.0, sum / n);
    return delta / std::sqrt(4.0 * M_PI * M_PI + delta * delta);
}

RunMetrics measure_run(const std::vector<TickRecord>& r, const Vec3& axis, double radius,
                       double from_s, double to_s) {
    RunMetrics m;
    double energy = 0.0;
    bool inside = false;
    std::vector<double> held;
    for (std::size_t k = 0; k < r.size(); ++k) {
        m.max_force_N = std::max(m.max_force_N, r[k].force_N.norm());
        m.max_torque_Nm = std::max(m.max_torque_Nm, r[k].torque_Nm.norm());
        m.max_penetration_m = std::max(m.max_penetration_m, -r[k].penetration_m);
        const bool now_inside = r[k].penetration_m + radius < 0.0;  // the centre is below the surface
        if (now_inside && !inside) ++m.pop_through;
        if (r[k].reading_rejected) ++m.rejected_readings;
        if (r[k].reading_nonfinite) ++m.nonfinite_readings;
        inside = now_inside;
        if (r[k].contact && m.first_contact_s < 0.0) m.first_contact_s = r[k].time_s;
        if (k + 1 < r.size()) {
            // energy the environment delivers to the user port: Σ F · Δx of the device
            energy += r[k].force_N.dot(r[k + 1].device_m - r[k].device_m);
            m.passivity_J = std::max(m.passivity_J, energy);
        }
        if (r[k].time_s >= from_s + kSettleAllowance_s && r[k].time_s <= to_s) held.push_back(r[k].force_N.dot(axis));
    }
    m.max_penetration_m = std::max(0.0, m.max_penetration_m);
    if (!r.empty()) m.final_force_N = r.back().force_N.norm();
    if (!held.empty()) {
        const auto [lo, hi] = std::minmax_element(held.begin(), held.end());
        m.p2p_force_N = *hi - *lo;
        m.zeta = damping_ratio(held, 1e-3 * std::max(1e-9, std::abs(held.back())) + 1e-9);
        // settling: from the start of the hold until |F - F_end| stays within 5 % of |F_end|
        const double f_end = held.back();
        double last_out = from_s;
        for (const TickRecord& t : r)
            if (t.time_s >= from_s && t.time_s <= to_s &&
                std::abs(t.force_N.dot(axis) - f_end) > 0.05 * std::abs(f_end))
                last_out = t.time_s;
        m.settle_time_s = last_out - from_s;
    }
    return m;
}

}  // namespace oph::haptics
