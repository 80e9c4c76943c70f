// Stability and fidelity measures of a recorded haptic run (method.md section 8).
#pragma once

#include <vector>

#include "haptics/session/session.hpp"

namespace oph::haptics {

struct RunMetrics {
    double max_force_N = 0.0;          ///< largest |F| rendered
    double p2p_force_N = 0.0;          ///< peak-to-peak of F·axis once contact has settled
    double zeta = 1.0;                 ///< damping ratio from the log decrement (1: no oscillation seen)
    double passivity_J = 0.0;          ///< max over time of Σ F_k·(x_{k+1} - x_k) (Hannaford & Ryu 2002)
    double max_penetration_m = 0.0;    ///< deepest the proxy sphere reached below the surface (>= 0)
    int pop_through = 0;               ///< times the proxy centre went from outside to inside
    double settle_time_s = 0.0;        ///< from the hold's start until F stays within 5 % of its final value
    double first_contact_s = -1.0;
    long rejected_readings = 0;        ///< ticks whose device reading was refused and held
    long nonfinite_readings = 0;       ///< of those, readings that were not finite (NaN, ±Inf)
    double final_force_N = 0.0;        ///< |F| at the last tick: what the user feels as the run ends
    double max_torque_Nm = 0.0;        ///< largest |τ| rendered (a 6-DOF tool; 0 with the sphere)
};

/// Metrics of `records` along `axis` (e.g. +y). [hold_start_s, hold_end_s] is the hold of
/// a press (the device at rest in contact): the settling time is measured from its start,
/// and p2p and ζ over it after its first 0.3 s ("after contact settles").
RunMetrics measure_run(const std::vector<TickRecord>& records, const Vec3& axis, double proxy_radius_m,
                       double hold_start_s, double hold_end_s);

/// Damping ratio from successive peaks of a signal about its mean: δ = ln(A_i / A_{i+1}),
/// ζ = δ / sqrt(4π² + δ²); 1 when fewer than two peaks stand above the noise floor.
double damping_ratio(const std::vector<double>& signal, double noise_floor);

}  // namespace oph::haptics
