// Simulated SPIDAR-G6 hardware (implements SpidarIo): what a real frame does with motor
// commands, for CI, demos and users without a device.
//
// Motors: volts V_i -> amplifier current I_i = g V_i (A), torque k_t I_i (N m) on a pulley of
// radius r, string tension T_i = k_t I_i / r (N). The amplifier gain g = r / (k_t v_i), v_i the
// frame's signed volts per newton, so the frame's V/N is honoured exactly. A command that would
// make T_i negative cannot push through a string: the string goes slack (T_i = 0, counted).
// Strings: inextensible, wound by the motors, so each length is |m_i - (p + R a_i)|.
// Encoders: count_i = start_i + round((l_i - l_i(centre)) / metres_per_count_i) (signed,
// quantised), returned unwrapped.
// Grip: mass m and inertia I (a sphere's, I = 2/5 m r^2 by default), held by a hand: a spring-
// damper towards a target position (haptics/devices/simulated_hand.hpp's HandParams, the mass there is
// the grip's plus the hand's) and a rotational one towards a target orientation Q(t) (the
// identity unless set_orientation_target() gives one):
//   m p'' = sum_i T_i u_i + k (a(t) - p) + b (a'(t) - p')
//   I w'  = sum_i (R a_i) x T_i u_i - k_r theta - b_r w   (theta: the rotation vector of R Q^T)
// integrated by semi-implicit Euler in sub-steps of at most 1 / (rate_Hz substeps) (so a
// stalled loop's long gap is integrated as finely; no gravity: the hand carries the grip's
// weight).
// Timing: an exchange first lets the previous commands act up to its time (one period,
// 1 / rate_Hz, or up to the time given by set_exchange_time()), then replies with the counts
// of that moment (the board's header-time snapshot); its own commands act until the next.
#pragma once

#include <functional>
#include <string>

#include "haptics/devices/simulated_hand.hpp"
#include "haptics/devices/spidar/spidar_io.hpp"
#include "haptics/devices/spidar/spidar_pose.hpp"

namespace oph::haptics {

/// The most periods one exchange of the simulated hardware integrates after a stall.
inline constexpr int kMaxCatchUpPeriods = 4;

struct SpidarSimParams {
    double torque_constant_N_m_per_A = 0.0209;  ///< k_t (N m/A), > 0 (a small DC motor's)
    double pulley_radius_m = 0.006;             ///< r (m), > 0
    HandParams hand;                            ///< translational hand (mass: grip + hand)
    double grip_radius_m = 0.02;                ///< for the default inertia (m)
    double inertia_kg_m2 = 0.0;                 ///< I (kg m^2); 0 = 2/5 m r^2 (sphere), > 0 otherwise
    double rotational_stiffness_N_m_per_rad = 0.5;  ///< k_r (N m/rad), > 0
    double rotational_damping_ratio = 0.9;      ///< zeta_r, >= 0
    double rate_Hz = 1000.0;                    ///< exchanges per second (100 .. 20000)
    int substeps = 10;                          ///< integration sub-steps per period (1 .. 1000)
    SpidarCounts start_counts{1000, -2000, 3000, -4000, 5000, -6000, 7000, -8000};  ///< at the centre
};
/// Empty when usable, else the field, value and range.
std::string validate(const SpidarSimParams& p);

/// Plain-data state of the simulated grip.
struct SpidarSimState {
    SpidarPose pose;                    ///< grip pose (frame coords)
    Vec3 velocity_mps = Vec3::Zero();
    Vec3 angular_velocity_rad_s = Vec3::Zero();
    double time_s = 0.0;
};

class SimulatedSpidarHardware final : public SpidarIo {
public:
    using Target = std::function<Vec3(double time_s)>;  ///< hand target (frame coords, m)

    /// Throws std::invalid_argument for a frame or params that do not validate. The grip starts
    /// at rest at the frame centre (the calibration pose) at time 0.
    SimulatedSpidarHardware(SpidarFrame frame, const SpidarSimParams& params, Target target);

    int motor_count() const override { return kSpidarMotors; }
    /// Advances under the previous commands, returns the counts there, stores `motor_volts`.
    /// Allocation-free (the target must be too).
    bool exchange(std::span<const double> motor_volts, std::span<std::int32_t> counts) override;
    const SpidarIoStats& stats() const override { return stats_; }
    std::string describe() const override;

    /// The hand turns the grip towards orientation(t) (frame axes) from now on; a non-finite
    /// or zero one reads as the last good one. It runs in the loop: no allocation, lock or log.
    void set_orientation_target(std::function<Quat(double time_s)> orientation) {
        orientation_target_ = std::move(orientation);
    }
    /// The next exchange advances to time t (s) instead of by one period (not at all when t is
    /// not later than the current time).
    void set_exchange_time(double time_s) { exchange_time_s_ = time_s; }
    /// The state whose counts the last exchange returned (for the pose-error diagnostics).
    const SpidarSimState& snapshot() const { return snapshot_; }
    const SpidarSimState& state() const { return state_; }
    /// The tensions (N) the last exchange's commands produced.
    const SpidarLengths& tensions_N() const { return tension_N_; }
    /// Commands that asked a string to push (slack), counted per motor-tick.
    std::uint64_t slack_events() const { return slack_events_; }
    const SpidarFrame& frame() const { return frame_; }
    const SpidarSimParams& params() const { return params_; }
    /// The encoder counts the hardware shows at `pose` (quantised).
    SpidarCounts counts_at(const SpidarPose& pose) const;

private:
    void integrate(double dt_s);

    SpidarFrame frame_;
    SpidarSimParams params_;
    Target target_;
    std::function<Quat(double)> orientation_target_;  ///< empty: the identity
    Quat last_orientation_target_ = Quat::Identity();
    SpidarLengths centre_length_m_{};
    SpidarLengths tension_N_{};
    double amp_gain_A_per_V_[kSpidarMotors]{};
    double inertia_kg_m2_ = 0.0;
    SpidarSimState state_;
    SpidarSimState snapshot_;
    double exchange_time_s_ = -1.0;
    SpidarIoStats stats_;
    std::uint64_t slack_events_ = 0;
};

}  // namespace oph::haptics
