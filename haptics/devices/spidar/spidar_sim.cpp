#include "haptics/devices/spidar/spidar_sim.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace oph::haptics {

std::string validate(const SpidarSimParams& p) {
    std::ostringstream o;
    if (!(p.torque_constant_N_m_per_A > 0.0 && std::isfinite(p.torque_constant_N_m_per_A)))
        o << "torque_constant_N_m_per_A = " << p.torque_constant_N_m_per_A << ": expected > 0";
    else if (!(p.pulley_radius_m > 0.0 && p.pulley_radius_m < 1.0))
        o << "pulley_radius_m = " << p.pulley_radius_m << ": expected (0, 1) m";
    else if (const std::string h = validate(p.hand); !h.empty())
        o << "hand: " << h;
    else if (!(p.grip_radius_m > 0.0 && p.grip_radius_m < 1.0))
        o << "grip_radius_m = " << p.grip_radius_m << ": expected (0, 1) m";
    else if (!(p.inertia_kg_m2 >= 0.0 && std::isfinite(p.inertia_kg_m2)))
        o << "inertia_kg_m2 = " << p.inertia_kg_m2 << ": expected >= 0 (0 = a sphere's)";
    else if (!(p.rotational_stiffness_N_m_per_rad > 0.0 && std::isfinite(p.rotational_stiffness_N_m_per_rad)))
        o << "rotational_stiffness_N_m_per_rad = " << p.rotational_stiffness_N_m_per_rad << ": expected > 0";
    else if (!(p.rotational_damping_ratio >= 0.0 && std::isfinite(p.rotational_damping_ratio)))
        o << "rotational_damping_ratio = " << p.rotational_damping_ratio << ": expected >= 0";
    else if (!(p.rate_Hz >= 100.0 && p.rate_Hz <= 20000.0))
        o << "rate_Hz = " << p.rate_Hz << ": expected [100, 20000] Hz";
    else if (p.substeps < 1 || p.substeps > 1000)
        o << "substeps = " << p.substeps << ": expected 1..1000";
    return o.str();
}

SimulatedSpidarHardware::SimulatedSpidarHardware(SpidarFrame frame, const SpidarSimParams& params, Target target)
    : frame_(std::move(frame)), params_(params), target_(std::move(target)) {
    if (const std::string e = validate(frame_); !e.empty()) throw std::invalid_argument("SPIDAR frame: " + e);
    if (const std::string e = validate(params_); !e.empty()) throw std::invalid_argument("simulated SPIDAR: " + e);
    if (!target_) throw std::invalid_argument("simulated SPIDAR: the hand needs a target");
    centre_length_m_ = string_lengths(frame_, SpidarPose{});
    for (int i = 0; i < kSpidarMotors; ++i)
        amp_gain_A_per_V_[i] = params_.pulley_radius_m /
                               (params_.torque_constant_N_m_per_A * frame_.motors[static_cast<std::size_t>(i)].volts_per_newton);
    const double m = params_.hand.mass_kg;
    inertia_kg_m2_ = params_.inertia_kg_m2 > 0.0 ? params_.inertia_kg_m2 : 0.4 * m * params_.grip_radius_m * params_.grip_radius_m;
    snapshot_ = state_;
}

std::string SimulatedSpidarHardware::describe() const {
    return "simulated SPIDAR-G6 " + frame_.name + " (no hardware)";
}

SpidarCounts SimulatedSpidarHardware::counts_at(const SpidarPose& pose) const {
    const SpidarLengths l = string_lengths(frame_, pose);
    SpidarCounts c{};
    for (std::size_t i = 0; i < c.size(); ++i)
        c[i] = params_.start_counts[i] +
               static_cast<std::int32_t>(std::lround((l[i] - centre_length_m_[i]) / frame_.motors[i].metres_per_count));
    return c;
}

bool SimulatedSpidarHardware::exchange(std::span<const double> volts, std::span<std::int32_t> counts) {
    ++stats_.exchanges;
    // the last commands have acted since the previous exchange: advance to this one
    double dt = 1.0 / params_.rate_Hz;
    if (exchange_time_s_ >= 0.0) dt = std::clamp(exchange_time_s_ - state_.time_s, 0.0, 1.0);
    exchange_time_s_ = -1.0;
    if (dt > 0.0) {
        // sub-steps no longer than a period's 1/substeps, also across a stalled loop's gap; a
        // gap longer than kMaxCatchUpPeriods periods is skipped up to its last ones (the grip
        // held where it was, then the hand's spring catches up), so one exchange integrates at
        // most kMaxCatchUpPeriods * substeps sub-steps: a fixed bound in the tick
        const double covered = std::min(dt, kMaxCatchUpPeriods / params_.rate_Hz);
        if (covered < dt) {
            state_.time_s += dt - covered;
            ++stats_.gaps_skipped;
        }
        const double h_max = 1.0 / (params_.rate_Hz * params_.substeps);
        const int n = std::max(1, static_cast<int>(std::ceil(covered / h_max - 1e-9)));
        for (int k = 0; k < n; ++k) integrate(covered / n);
    }
    // the reply: the counts at the start of the exchange (the board's header-time snapshot)
    snapshot_ = state_;
    const SpidarCounts c = counts_at(state_.pose);
    for (std::size_t i = 0; i < c.size(); ++i) counts[i] = c[i];
    // the new commands: tension T = k_t g V / r, acting until the next exchange; a string
    // cannot push
    for (std::size_t i = 0; i < tension_N_.size(); ++i) {
        const double v = std::isfinite(volts[i]) ? volts[i] : 0.0;
        const double t = params_.torque_constant_N_m_per_A * amp_gain_A_per_V_[i] * v / params_.pulley_radius_m;
        if (t < 0.0) ++slack_events_;
        tension_N_[i] = t > 0.0 ? t : 0.0;
    }
    return true;
}

void SimulatedSpidarHardware::integrate(double h) {
    const HandParams& hp = params_.hand;
    const double m = hp.mass_kg;
    const double k = hp.stiffness_N_per_m, b = hp.damping_N_s_per_m();
    const double kr = params_.rotational_stiffness_N_m_per_rad;
    const double br = 2.0 * params_.rotational_damping_ratio * std::sqrt(kr * inertia_kg_m2_);
    SpidarSimState& s = state_;
    const Mat3 r = s.pose.orientation.toRotationMatrix();
    Vec3 f = Vec3::Zero(), tau = Vec3::Zero();
    for (std::size_t i = 0; i < tension_N_.size(); ++i) {
        const Vec3 ra = r * frame_.motors[i].grip_point_m;
        const Vec3 d = frame_.motors[i].position_m - s.pose.position_m - ra;
        const Vec3 u = d / d.norm();
        f += tension_N_[i] * u;
        tau += ra.cross(tension_N_[i] * u);
    }
    const double t1 = s.time_s + h;
    const Vec3 a0 = target_(s.time_s), a1 = target_(t1);
    const Vec3 a_dot = (a1 - a0) / h;
    f += k * (a1 - s.pose.position_m) + b * (a_dot - s.velocity_mps);
    if (orientation_target_) {
        const Quat q = orientation_target_(t1);
        if (q.coeffs().allFinite() && q.norm() > 0.0) last_orientation_target_ = q.normalized();
    }
    const Vec3 theta = quat_log_short(s.pose.orientation * last_orientation_target_.conjugate());
    tau += -kr * theta - br * s.angular_velocity_rad_s;
    s.velocity_mps += (h / m) * f;
    s.pose.position_m += h * s.velocity_mps;
    s.angular_velocity_rad_s += (h / inertia_kg_m2_) * tau;  // sphere: no gyroscopic term
    s.pose.orientation = (quat_exp(h * s.angular_velocity_rad_s) * s.pose.orientation).normalized();
    s.time_s = t1;
}

}  // namespace oph::haptics
