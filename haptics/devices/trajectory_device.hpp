// A scripted device: plays an oph::Trajectory (time-stamped positions, engine/trajectory.hpp)
// as the end-point, ignoring the force it is asked to render (a trajectory is a perfectly
// stiff hand). Used by tests, benchmarks and headless runs; "press" is the built-in motion.
#pragma once

#include <string>

#include "engine/trajectory.hpp"
#include "haptics/devices/device.hpp"

namespace oph::haptics {

/// Empty when `t` can be played (non-empty, as many positions as times, times strictly
/// increasing, all values finite), else what is wrong with it.
std::string validate_trajectory(const Trajectory& t);

class TrajectoryDevice final : public Device {
public:
    /// Throws std::invalid_argument when `trajectory` is empty, its arrays differ in length,
    /// its times do not strictly increase or a value is not finite, or when velocity_step_s
    /// is not positive. velocity_step_s (s) is the half-width h of the central difference
    /// v(t) = (p(t + h) - p(t - h)) / 2h of the interpolated path.
    TrajectoryDevice(Trajectory trajectory, DeviceCapabilities capabilities, double velocity_step_s = 0.5e-3);

    const DeviceCapabilities& capabilities() const override { return capabilities_; }
    /// Position sample(t) (held at the ends), velocity by central difference (zero once the
    /// path is held). Time is the trajectory's own clock. Allocation-free.
    DeviceSample read(double time_s) override;
    /// Stored (last_force_N()) and otherwise ignored; a non-finite force is stored as zero.
    void set_force(const Vec3& force_N) override;

    const Trajectory& trajectory() const { return trajectory_; }
    const Vec3& last_force_N() const { return last_force_N_; }

private:
    Trajectory trajectory_;
    DeviceCapabilities capabilities_;
    double velocity_step_s_;
    Vec3 last_force_N_ = Vec3::Zero();
};

/// Phase durations (s) and shape of the built-in "press" motion.
struct PressTiming {
    double approach_s = 0.5;         ///< from the start (clearance above the top) down to the top
    double press_s = 1.0;            ///< from the top down to depth below it
    double hold_s = 1.0;             ///< held at depth
    double release_s = 1.0;          ///< from depth back up to the start
    double clearance_m = 0.01;       ///< height of the start above the top (m)
    double sample_period_s = 1e-3;   ///< spacing of the trajectory's knots (s)
};

/// The "press" motion over an object whose top point is top_m (its y is the top's height):
/// starts clearance_m above the top at t = 0, descends to the top, presses to
/// y_top - depth_m, holds, and returns to the start. Each phase is a cosine ramp
/// y = a + (b - a)(1 - cos(pi s)) / 2, s = phase time / phase duration, so the velocity is
/// continuous and zero at every phase boundary. x and z stay those of top_m.
/// Key times: approach_s (at the top), approach_s + press_s (bottom), + hold_s (end of hold),
/// + release_s (back at the start). Throws std::invalid_argument for a non-finite top, a
/// negative or non-finite depth or clearance, or a duration or sample period that is not
/// positive and finite.
Trajectory make_press_trajectory(const Vec3& top_m, double depth_m = 5e-3, const PressTiming& timing = {});

}  // namespace oph::haptics
