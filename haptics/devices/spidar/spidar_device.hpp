// The SPIDAR-G6 as a haptics::Device (method.md section 7; spidar-uart.md section 6 order):
//   read(t):      one exchange with the hardware (sends the last tick's commands, returns the
//                 counts) -> lengths -> pose (damped Gauss-Newton, warm-started);
//   set_force(F): the safety filter (force_safety.hpp) -> tensions for the wrench (F, tau) at
//                 this tick's pose (bounded least squares) -> clamped motor volts, stored for
//                 the next exchange. So the output lags one tick, as on the hardware.
// The hardware is a SpidarIo: the simulated frame (spidar_sim.hpp) or the UART boards.
// Positions are reported in scene coordinates: the frame's centre sits at centre_m.
//
// A reconnect of the hardware (SpidarIoStats::reconnects grows: an unplugged, maybe
// power-cycled board restarts its counters) voids the calibration: the output ramps to zero
// over kRecalibrationRamp_s, the strings stay at minimum tension, samples are invalid and
// diagnostics().needs_calibration is set until recalibrate() (grip at the centre) re-arms
// the soft start.
#pragma once

#include <array>
#include <memory>

#include "haptics/devices/device.hpp"
#include "haptics/devices/force_safety.hpp"
#include "haptics/devices/spidar/spidar_io.hpp"
#include "haptics/devices/spidar/spidar_pose.hpp"
#include "haptics/devices/spidar/spidar_tension.hpp"
#include "haptics/rt/triple_buffer.hpp"

namespace oph::haptics {

class SimulatedSpidarHardware;

struct SpidarDeviceSettings {
    Vec3 centre_m = Vec3::Zero();     ///< scene position of the frame centre (m)
    PoseSolverSettings pose;
    TensionSettings tension;
    SafetySettings safety;            ///< max_force_N / max_torque_Nm 0 = from the frame
};

/// A histogram of tick compute times: 0.1 us bins up to 1 ms (plus one overflow bin), so a
/// p99 can be read without storing every tick or allocating in the loop.
class TickTimeHistogram {
public:
    static constexpr int kBins = 10000;
    static constexpr double kBin_us = 0.1;
    void add(double us);
    /// The p-quantile (us): the upper edge of the bin where the cumulative count reaches p.
    double quantile(double p) const;
    std::uint64_t count() const { return count_; }
    void clear();

private:
    std::array<std::uint32_t, kBins + 1> bins_{};
    std::uint64_t count_ = 0;
};

/// Per-tick diagnostics (plain data; the last tick's values and maxima over the run).
struct SpidarDiagnostics {
    std::uint64_t ticks = 0;
    PoseSolveResult pose;                 ///< the last pose solve
    TensionResult tension;                ///< the last tension solve
    Vec3 requested_force_N = Vec3::Zero();  ///< after the safety filter
    Vec3 requested_torque_Nm = Vec3::Zero();
    std::array<double, kSpidarMotors> volts{};  ///< the last commands (V)
    double tick_compute_us = 0.0;         ///< last tick's pose + tensions time (us), no exchange
    double exchange_us = 0.0;             ///< last exchange with the hardware (us)
    // against the simulated grip (only when the hardware is simulated)
    bool has_truth = false;
    double pose_error_m = 0.0;            ///< |p_solved - p_true| at the exchange's snapshot
    double pose_error_rad = 0.0;          ///< angle of R_true^T R_solved
    double max_pose_error_m = 0.0;
    double max_pose_error_rad = 0.0;
    double max_force_error_N = 0.0;       ///< max |D t - f| over the run
    double max_torque_error_Nm = 0.0;
    std::uint64_t pose_not_converged = 0; ///< ticks whose pose solve did not converge
    std::uint64_t pose_non_finite = 0;    ///< ticks whose pose solve hit a non-finite step
    std::uint64_t infeasible = 0;         ///< ticks whose wrench could not be realised
    std::uint64_t tension_not_converged = 0;
    std::uint64_t dropped_reads = 0;      ///< exchanges whose reply was lost
    // the safety events, counted since the device was built (copied every tick)
    std::uint64_t nan_guard_events = 0;   ///< non-finite requests replaced by the held output
    std::uint64_t force_clamped_ticks = 0;  ///< ticks whose force or torque was clamped
    std::uint64_t rate_limited_ticks = 0; ///< ticks whose change of force was limited
    std::uint64_t slack_events = 0;       ///< simulated hardware: commands that asked a string to push
    std::uint64_t dropped_replies = 0;    ///< the hardware's lost or short replies (SpidarIoStats)
    std::uint64_t resyncs = 0;            ///< times its reader skipped bytes to find a header
    std::uint64_t reconnects = 0;         ///< times its port was reopened
    /// The hardware reconnected since the last calibration: forces are off until recalibrate().
    bool needs_calibration = false;
    std::uint64_t recalibrations = 0;     ///< successful recalibrate() calls
};

/// Whether anything the user should hear about happened: a NaN guard, a clamp, a rate limit,
/// a slack string, a lost reply, a resync, a reconnect, a pose that was not finite, or a
/// calibration that no longer holds.
bool any_safety_event(const SpidarDiagnostics& d);

class SpidarDevice final : public Device {
public:
    /// Calibrates at once: one exchange at minimum tension with the grip at the frame centre
    /// (the user holds it there; the simulated grip starts there). Throws std::invalid_argument
    /// for a frame or settings that do not validate, or hardware with another motor count.
    SpidarDevice(SpidarFrame frame, std::unique_ptr<SpidarIo> io, const SpidarDeviceSettings& settings = {});

    const DeviceCapabilities& capabilities() const override { return capabilities_; }
    /// Exchange, then the pose; position in scene coordinates, velocity by finite difference.
    /// Allocation-free.
    DeviceSample read(double time_s) override;
    /// The wrench (F, 0) about the grip centre. Allocation-free.
    void set_force(const Vec3& force_N) override { set_wrench(force_N, Vec3::Zero()); }
    /// Safety, tensions, volts for the next exchange. Allocation-free.
    void set_wrench(const Vec3& force_N, const Vec3& torque_Nm) override;

    /// Forces on with a soft start from time t (the first read enables them by default).
    void enable_forces(double time_s) { safety_.enable(time_s); }
    void disable_forces() { safety_.disable(); }
    /// Re-zeroes the calibration at the last exchange's counts (the user holds the grip at the
    /// frame centre), clears needs_calibration and restarts the soft start at time t (s). On
    /// the thread that runs the device, between a read and the next. False (nothing changed)
    /// when the last exchange brought no reply. Allocation-free.
    bool recalibrate(double time_s);

    /// After a reconnect the output falls linearly to zero over this time (s).
    static constexpr double kRecalibrationRamp_s = 0.010;

    /// The diagnostics, on the thread that runs the device (or after it stopped).
    const SpidarDiagnostics& diagnostics() const { return diag_; }
    /// The latest tick's diagnostics for one observer thread (a UI) while the device runs on
    /// another: published every tick through a lock-free triple buffer.
    SpidarDiagnostics latest_diagnostics() { return published_.read(); }
    /// Pose + tensions per tick (us), without the exchange with the hardware.
    const TickTimeHistogram& tick_times() const { return tick_times_; }
    /// The exchange with the hardware per tick (us): the simulated frame's step or the UART's
    /// write and reply wait.
    const TickTimeHistogram& exchange_times() const { return exchange_times_; }
    const SafetyStatus& safety_status() const { return safety_.status(); }
    const SpidarFrame& frame() const { return frame_; }
    const SpidarPose& pose() const { return pose_; }
    const SpidarIo& io() const { return *io_; }
    /// The simulated hardware, when that is what this device drives (else nullptr).
    const SimulatedSpidarHardware* simulated() const { return sim_; }
    /// The volts (V) of the tensions t, each clamped to the frame's limit.
    void volts_of(const Tensions& t, std::array<double, kSpidarMotors>& out) const;

    /// The largest force (N) realisable at the centre pose along all six axis directions,
    /// found by bisection with the tension solver (the capabilities' max_force_N).
    static double centre_force_capacity_N(const SpidarFrame& frame, const TensionSettings& settings);

private:
    SpidarFrame frame_;
    std::unique_ptr<SpidarIo> io_;
    SimulatedSpidarHardware* sim_ = nullptr;
    SpidarDeviceSettings settings_;
    DeviceCapabilities capabilities_;
    ForceSafety safety_;
    SpidarCalibration calibration_;
    double grip_radius_m_ = 0.0;
    SpidarPose pose_;
    SpidarLengths lengths_{};
    SpidarCounts counts_{};
    std::array<double, kSpidarMotors> volts_{};
    Tensions tensions_ = Tensions::Zero();
    StructureMatrix w_ = StructureMatrix::Zero();
    Vec3 last_position_m_ = Vec3::Zero();
    double last_time_s_ = 0.0;
    bool read_once_ = false;
    bool last_fresh_ = false;               ///< the last exchange brought a reply
    std::uint64_t reconnects_seen_ = 0;     ///< io stats().reconnects at the last calibration
    double uncalibrated_since_s_ = 0.0;     ///< when needs_calibration was set (s)
    double read_us_ = 0.0;
    double time_s_ = 0.0;
    SpidarDiagnostics diag_;
    TripleBuffer<SpidarDiagnostics> published_;
    TickTimeHistogram tick_times_;
    TickTimeHistogram exchange_times_;
};

}  // namespace oph::haptics
