// A virtual user: a hand holding the grip, modelled as a mass-spring-damper whose spring
// anchor (where the hand wants the grip to be) follows a target path, and which is pushed
// by the force the device renders. So the end-point yields to force as a real hand does,
// and a coupling can be tested closed-loop without hardware.
//
//   m x'' = k (a(t) - x) + b (a'(t) - x') + F
//
// x: grip position (m), a: target (anchor) position (m), F: rendered force (N, set_force:
// the user feels F, so the grip accelerates by F/m). The damper acts on the velocity
// relative to the target, so a target moving at constant speed is tracked without lag.
//
// The step (read() advances from the last read time to the new one): over each step F is
// held (zero-order hold: it is what set_force last asked for) and a(t) is linear between
// its values at the two ends. Under those assumptions the ODE is integrated exactly: in
// error coordinates y = x - a(t) - F/k it is the free oscillator y'' = -(k/m) y - (b/m) y',
// propagated by its closed-form matrix exponential. So there is no step-size limit and no
// numerical damping: stable at any rate (1-4 kHz, 500 Hz, a stalled tick). The only error
// is the hold of F and the linearisation of a within a step (first order in the step).
// Steps longer than kMaxSubstep_s are split; a gap longer than kMaxGap_s (a paused loop) is
// integrated as its last kMaxGap_s.
//
// Orientation: the hand holds the grip at an orientation target (set_orientation_target;
// the identity by default) exactly, a stiff wrist: a rendered torque does not turn it (the
// simulated SPIDAR-G6's hand, haptics/devices/spidar/spidar_sim.hpp, has a rotational spring).
#pragma once

#include <functional>
#include <string>

#include "engine/trajectory.hpp"
#include "haptics/devices/device.hpp"

namespace oph::haptics {

/// The hand's mechanics. validate() says what is wrong with a set.
struct HandParams {
    double mass_kg = 0.1;              ///< grip + hand effective mass m (kg), > 0
    double stiffness_N_per_m = 300.0;  ///< hand stiffness k (N/m), > 0
    double damping_ratio = 0.9;        ///< zeta = b / (2 sqrt(k m)), >= 0; 1 = critical

    double damping_N_s_per_m() const;      ///< b = 2 zeta sqrt(k m) (N s/m): 9.86 by default
    double natural_frequency_rad_s() const;  ///< omega = sqrt(k / m): 54.8 rad/s (8.7 Hz)
};

/// Empty when `p` is usable, else a message naming the field, its value and unit.
std::string validate(const HandParams& p);

class SimulatedHand final : public Device {
public:
    using Target = std::function<Vec3(double time_s)>;  ///< anchor position (m) at time t (s)

    static constexpr double kMaxSubstep_s = 0.01;  ///< longer steps are split (s)
    static constexpr double kMaxGap_s = 1.0;       ///< longer gaps integrate only their end (s)

    /// The anchor plays `target` (validated as by validate_trajectory). Throws
    /// std::invalid_argument for a bad trajectory or bad params.
    SimulatedHand(Trajectory target, const HandParams& params, DeviceCapabilities capabilities);
    /// The anchor follows target(t); it must not allocate, lock or log (it runs in the loop).
    SimulatedHand(Target target, const HandParams& params, DeviceCapabilities capabilities);

    const DeviceCapabilities& capabilities() const override { return capabilities_; }
    /// Integrates from the last read to time_s (see the header comment) and returns the
    /// grip. The first read (unless reset() placed the grip) starts at rest on the target.
    /// A time at or before the last read does not integrate. Allocation-free.
    DeviceSample read(double time_s) override;
    /// The force (N) acting on the grip from now on; a non-finite force counts as zero.
    void set_force(const Vec3& force_N) override;

    /// Places the grip at position_m with velocity_mps at time_s; the next read integrates
    /// from there.
    void reset(double time_s, const Vec3& position_m, const Vec3& velocity_mps = Vec3::Zero());

    Vec3 target(double time_s) const { return target_fn_ ? target_fn_(time_s) : target_traj_.sample(time_s); }
    /// The grip's orientation from now on is orientation(t) (normalised; a non-finite or zero
    /// one reads as the last good one). It runs in the loop: it must not allocate, lock or log.
    void set_orientation_target(std::function<Quat(double time_s)> orientation);
    const HandParams& params() const { return params_; }
    const Vec3& position_m() const { return x_m_; }
    const Vec3& velocity_mps() const { return v_mps_; }
    const Vec3& force_N() const { return force_N_; }

private:
    void advance(double dt_s, double t_end_s);

    Trajectory target_traj_;  ///< used when target_fn_ is empty
    Target target_fn_;
    std::function<Quat(double)> orientation_fn_;  ///< empty: the identity
    Quat orientation_ = Quat::Identity();         ///< the last good orientation target
    HandParams params_;
    DeviceCapabilities capabilities_;
    bool started_ = false;
    double time_s_ = 0.0;              ///< time of the state below (s)
    Vec3 x_m_ = Vec3::Zero();          ///< grip position (m)
    Vec3 v_mps_ = Vec3::Zero();        ///< grip velocity (m/s)
    Vec3 anchor_m_ = Vec3::Zero();     ///< target at time_s_ (m)
    Vec3 force_N_ = Vec3::Zero();      ///< held force (N)
};

}  // namespace oph::haptics
