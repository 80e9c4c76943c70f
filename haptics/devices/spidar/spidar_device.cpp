#include "haptics/devices/spidar/spidar_device.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "haptics/devices/spidar/spidar_sim.hpp"

namespace oph::haptics {

// ---- tick-time histogram ----------------------------------------------------------------------

void TickTimeHistogram::add(double us) {
    const double b = us / kBin_us;
    const int i = (std::isfinite(b) && b >= 0.0) ? static_cast<int>(std::min(b, static_cast<double>(kBins))) : kBins;
    ++bins_[static_cast<std::size_t>(i)];
    ++count_;
}

double TickTimeHistogram::quantile(double p) const {
    if (count_ == 0) return 0.0;
    const double want = std::clamp(p, 0.0, 1.0) * static_cast<double>(count_);
    std::uint64_t cum = 0;
    for (int i = 0; i <= kBins; ++i) {
        cum += bins_[static_cast<std::size_t>(i)];
        if (static_cast<double>(cum) >= want && cum > 0) return (i + 1) * kBin_us;
    }
    return (kBins + 1) * kBin_us;
}

void TickTimeHistogram::clear() {
    bins_.fill(0);
    count_ = 0;
}

bool any_safety_event(const SpidarDiagnostics& d) {
    return d.nan_guard_events + d.force_clamped_ticks + d.rate_limited_ticks + d.slack_events + d.dropped_replies +
                   d.resyncs + d.reconnects + d.pose_non_finite >
               0 ||
           d.needs_calibration;
}

// ---- the device ---------------------------------------------------------------------------------

namespace {

using clock_type = std::chrono::steady_clock;

double micros_since(clock_type::time_point t0) {
    return std::chrono::duration<double, std::micro>(clock_type::now() - t0).count();
}

// Validates what the device is built from (before anything is computed from it).
SpidarFrame checked(SpidarFrame frame, const SpidarDeviceSettings& s) {
    if (const std::string e = validate(frame); !e.empty()) throw std::invalid_argument("SPIDAR frame: " + e);
    if (const std::string e = validate(s.pose); !e.empty()) throw std::invalid_argument("SPIDAR pose solver: " + e);
    if (const std::string e = validate(s.tension); !e.empty()) throw std::invalid_argument("SPIDAR tensions: " + e);
    return frame;
}

// The safety settings with the force clamp no larger than the frame can render everywhere
// around the centre.
SafetySettings safety_for(const SpidarFrame& frame, SafetySettings s, const TensionSettings& ts) {
    s.max_force_N = std::min(s.max_force_N, SpidarDevice::centre_force_capacity_N(frame, ts));
    return s;
}

}  // namespace

double SpidarDevice::centre_force_capacity_N(const SpidarFrame& frame, const TensionSettings& ts) {
    StructureMatrix w;
    structure_matrix(frame, SpidarPose{}, w);
    const double radius = grip_radius_m(frame);
    double capacity = frame.tension_max_N * kSpidarMotors;
    for (int axis = 0; axis < 6; ++axis) {
        Vec3 dir = Vec3::Zero();
        dir[axis / 2] = axis % 2 == 0 ? 1.0 : -1.0;
        double lo = 0.0, hi = frame.tension_max_N * kSpidarMotors;
        for (int k = 0; k < 40; ++k) {
            const double mid = 0.5 * (lo + hi);
            const Tensions start = Tensions::Constant(frame.tension_min_N);
            const TensionResult r =
                solve_tensions(w, mid * dir, Vec3::Zero(), frame.tension_min_N, frame.tension_max_N, start, ts, radius);
            (r.feasible ? lo : hi) = mid;
        }
        capacity = std::min(capacity, lo);
    }
    return capacity;
}

SpidarDevice::SpidarDevice(SpidarFrame frame, std::unique_ptr<SpidarIo> io, const SpidarDeviceSettings& settings)
    : frame_(checked(std::move(frame), settings)),
      io_(std::move(io)),
      settings_(settings),
      safety_(safety_for(frame_, settings.safety, settings.tension)) {
    if (!io_) throw std::invalid_argument("SPIDAR device: no hardware (SpidarIo) given");
    if (io_->motor_count() != kSpidarMotors)
        throw std::invalid_argument("SPIDAR device: the hardware '" + io_->describe() + "' drives " +
                                    std::to_string(io_->motor_count()) + " motors, a SPIDAR-G6 needs 8");
    sim_ = dynamic_cast<SimulatedSpidarHardware*>(io_.get());
    grip_radius_m_ = grip_radius_m(frame_);
    // calibration: one exchange at minimum tension, grip at the centre (method.md section 7)
    tensions_.setConstant(frame_.tension_min_N);
    volts_of(tensions_, volts_);
    if (sim_) sim_->set_exchange_time(0.0);
    // outside the 1 kHz loop, so a reply lost to a busy machine is retried; a board that
    // never answers is an error naming it
    constexpr int kCalibrationTries = 10;
    bool replied = false;
    for (int k = 0; k < kCalibrationTries && !replied; ++k) replied = io_->exchange(volts_, counts_);
    if (!replied)
        throw std::invalid_argument("SPIDAR device: no reply from '" + io_->describe() + "' in " +
                                    std::to_string(kCalibrationTries) + " calibration exchanges");
    calibration_ = calibrate(frame_, counts_);
    reconnects_seen_ = io_->stats().reconnects;
    const Aabb box = frame_.box_m();
    capabilities_.name = io_->describe();
    capabilities_.workspace_m.lo = settings_.centre_m + 0.5 * box.lo;  // the strings' good region
    capabilities_.workspace_m.hi = settings_.centre_m + 0.5 * box.hi;
    capabilities_.max_force_N = safety_.settings().max_force_N;
    capabilities_.max_stiffness_N_per_m = 2000.0;
    capabilities_.has_orientation = true;
    capabilities_.max_torque_Nm = safety_.settings().max_torque_Nm;
    last_position_m_ = settings_.centre_m;
}

bool SpidarDevice::recalibrate(double time_s) {
    if (!last_fresh_) return false;
    calibration_ = calibrate(frame_, counts_);  // the grip is at the centre now
    reconnects_seen_ = io_->stats().reconnects;
    pose_ = SpidarPose{};
    last_position_m_ = settings_.centre_m;
    last_time_s_ = time_s;
    diag_.needs_calibration = false;
    ++diag_.recalibrations;
    safety_.enable(time_s);  // the soft start again
    return true;
}

void SpidarDevice::volts_of(const Tensions& t, std::array<double, kSpidarMotors>& out) const {
    for (int i = 0; i < kSpidarMotors; ++i) {
        const double v = t[i] * frame_.motors[static_cast<std::size_t>(i)].volts_per_newton;
        const double lim = frame_.max_volts(i);
        out[static_cast<std::size_t>(i)] = std::clamp(v, -lim, lim);
    }
}

DeviceSample SpidarDevice::read(double t) {
    if (!read_once_) safety_.enable(t);  // forces on with the soft start from the first read
    if (sim_) sim_->set_exchange_time(t);  // the simulated frame runs on the loop's clock
    const auto t_exchange = clock_type::now();
    const bool fresh = io_->exchange(volts_, counts_);
    diag_.exchange_us = micros_since(t_exchange);
    exchange_times_.add(diag_.exchange_us);
    const auto t0 = clock_type::now();  // the pose's time starts here
    if (!fresh) ++diag_.dropped_reads;
    last_fresh_ = fresh;
    if (io_->stats().reconnects != reconnects_seen_) {
        // the board may have restarted its counters: the calibration no longer holds
        reconnects_seen_ = io_->stats().reconnects;
        if (!diag_.needs_calibration) uncalibrated_since_s_ = t;
        diag_.needs_calibration = true;
    }
    lengths_from_counts(frame_, calibration_, counts_, lengths_);
    const SpidarPose before = pose_;
    diag_.pose = solve_pose(frame_, lengths_, pose_, settings_.pose);
    if (!diag_.pose.finite) {
        pose_ = before;  // never a NaN pose: keep the last one
        ++diag_.pose_non_finite;
    }
    if (!diag_.pose.converged) ++diag_.pose_not_converged;
    structure_matrix(frame_, pose_, w_);
    if (sim_) {
        const SpidarPose& truth = sim_->snapshot().pose;
        diag_.has_truth = true;
        diag_.pose_error_m = (pose_.position_m - truth.position_m).norm();
        diag_.pose_error_rad = truth.orientation.angularDistance(pose_.orientation);
        diag_.max_pose_error_m = std::max(diag_.max_pose_error_m, diag_.pose_error_m);
        diag_.max_pose_error_rad = std::max(diag_.max_pose_error_rad, diag_.pose_error_rad);
    }
    DeviceSample s;
    s.time_s = t;
    s.position_m = settings_.centre_m + pose_.position_m;
    s.orientation = pose_.orientation;
    s.velocity_mps = (read_once_ && t > last_time_s_) ? Vec3((s.position_m - last_position_m_) / (t - last_time_s_))
                                                      : Vec3::Zero();
    s.valid = fresh && diag_.pose.finite && !diag_.needs_calibration;
    last_position_m_ = s.position_m;
    last_time_s_ = t;
    time_s_ = t;
    read_once_ = true;
    read_us_ = micros_since(t0);
    return s;
}

void SpidarDevice::set_wrench(const Vec3& force_N, const Vec3& torque_Nm) {
    const auto t0 = clock_type::now();
    // uncalibrated: the output ramps to zero over kRecalibrationRamp_s, then stays off
    const double gain = diag_.needs_calibration
                            ? std::clamp(1.0 - (time_s_ - uncalibrated_since_s_) / kRecalibrationRamp_s, 0.0, 1.0)
                            : 1.0;
    safety_.filter(time_s_, force_N, torque_Nm, gain, diag_.requested_force_N, diag_.requested_torque_Nm);
    diag_.tension = solve_tensions(w_, diag_.requested_force_N, diag_.requested_torque_Nm, frame_.tension_min_N,
                                   frame_.tension_max_N, tensions_, settings_.tension, grip_radius_m_);
    tensions_ = diag_.tension.tension_N;
    // off: every string at the minimum tension, as at calibration (the pose is not trusted)
    if (diag_.needs_calibration && gain == 0.0) tensions_.setConstant(frame_.tension_min_N);
    volts_of(tensions_, volts_);
    diag_.volts = volts_;
    if (!diag_.tension.feasible) ++diag_.infeasible;
    if (!diag_.tension.converged) ++diag_.tension_not_converged;
    const SafetyStatus& ss = safety_.status();
    diag_.nan_guard_events = ss.non_finite;
    diag_.force_clamped_ticks = ss.clamped;
    diag_.rate_limited_ticks = ss.rate_limited;
    diag_.slack_events = sim_ ? sim_->slack_events() : 0;
    const SpidarIoStats& io = io_->stats();
    diag_.dropped_replies = io.dropped_replies;
    diag_.resyncs = io.resyncs;
    diag_.reconnects = io.reconnects;
    diag_.max_force_error_N = std::max(diag_.max_force_error_N, diag_.tension.force_error_N);
    diag_.max_torque_error_Nm = std::max(diag_.max_torque_error_Nm, diag_.tension.torque_error_Nm);
    ++diag_.ticks;
    diag_.tick_compute_us = read_us_ + micros_since(t0);
    tick_times_.add(diag_.tick_compute_us);
    published_.write(diag_);  // plain data into a preallocated slot: no allocation
}

}  // namespace oph::haptics
