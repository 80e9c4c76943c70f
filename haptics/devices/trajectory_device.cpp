#include "haptics/devices/trajectory_device.hpp"
#include "haptics/devices/device_request.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

namespace oph::haptics {

namespace {

void check_positive(double x, const char* name) {
    if (!std::isfinite(x) || x <= 0.0)
        throw std::invalid_argument(std::string("make_press_trajectory: ") + name + " = " + std::to_string(x) +
                                    " must be positive and finite");
}

}  // namespace

std::string validate_trajectory(const Trajectory& t) {
    if (t.time_s.empty()) return "the trajectory is empty";
    if (t.time_s.size() != t.position_m.size())
        return std::to_string(t.time_s.size()) + " times but " + std::to_string(t.position_m.size()) + " positions";
    for (std::size_t i = 0; i < t.time_s.size(); ++i) {
        if (!std::isfinite(t.time_s[i]) || !t.position_m[i].allFinite())
            return "non-finite value at row " + std::to_string(i);
        if (i > 0 && !(t.time_s[i] > t.time_s[i - 1])) return "time does not increase at row " + std::to_string(i);
    }
    return {};
}

TrajectoryDevice::TrajectoryDevice(Trajectory trajectory, DeviceCapabilities capabilities, double velocity_step_s)
    : trajectory_(std::move(trajectory)), capabilities_(std::move(capabilities)), velocity_step_s_(velocity_step_s) {
    if (const std::string err = validate_trajectory(trajectory_); !err.empty())
        throw std::invalid_argument("TrajectoryDevice: " + err);
    if (!std::isfinite(velocity_step_s_) || velocity_step_s_ <= 0.0)
        throw std::invalid_argument("TrajectoryDevice: velocity_step_s = " + std::to_string(velocity_step_s_) +
                                    " must be positive and finite");
}

DeviceSample TrajectoryDevice::read(double time_s) {
    DeviceSample s;
    s.time_s = time_s;
    s.position_m = trajectory_.sample(time_s);
    const double h = velocity_step_s_;
    s.velocity_mps = (trajectory_.sample(time_s + h) - trajectory_.sample(time_s - h)) / (2.0 * h);
    return s;
}

void TrajectoryDevice::set_force(const Vec3& force_N) {
    last_force_N_ = force_N.allFinite() ? force_N : Vec3::Zero();
}

Trajectory make_press_trajectory(const Vec3& top_m, double depth_m, const PressTiming& timing) {
    if (!top_m.allFinite()) throw std::invalid_argument("make_press_trajectory: the top point is not finite");
    if (!std::isfinite(depth_m) || depth_m < 0.0)
        throw std::invalid_argument("make_press_trajectory: depth_m = " + std::to_string(depth_m) +
                                    " must be >= 0 and finite");
    if (!std::isfinite(timing.clearance_m) || timing.clearance_m < 0.0)
        throw std::invalid_argument("make_press_trajectory: clearance_m = " + std::to_string(timing.clearance_m) +
                                    " must be >= 0 and finite");
    check_positive(timing.approach_s, "approach_s");
    check_positive(timing.press_s, "press_s");
    check_positive(timing.hold_s, "hold_s");
    check_positive(timing.release_s, "release_s");
    check_positive(timing.sample_period_s, "sample_period_s");

    const double y_start = top_m.y() + timing.clearance_m;  // m
    const double y_top = top_m.y();
    const double y_bottom = top_m.y() - depth_m;
    struct Phase {
        double duration_s, from_y, to_y;
    };
    const Phase phases[] = {{timing.approach_s, y_start, y_top},
                            {timing.press_s, y_top, y_bottom},
                            {timing.hold_s, y_bottom, y_bottom},
                            {timing.release_s, y_bottom, y_start}};

    Trajectory t;
    std::size_t knots = 1;
    for (const Phase& p : phases) knots += static_cast<std::size_t>(std::ceil(p.duration_s / timing.sample_period_s));
    t.time_s.reserve(knots);
    t.position_m.reserve(knots);
    t.time_s.push_back(0.0);
    t.position_m.emplace_back(top_m.x(), y_start, top_m.z());
    double phase_start_s = 0.0;
    for (const Phase& p : phases) {
        // n equal intervals per phase, so every phase boundary is a knot (exact key times).
        const int n = std::max(1, static_cast<int>(std::ceil(p.duration_s / timing.sample_period_s)));
        for (int j = 1; j <= n; ++j) {
            const double s = static_cast<double>(j) / n;  // phase fraction in (0, 1]
            const double y = p.from_y + (p.to_y - p.from_y) * 0.5 * (1.0 - std::cos(std::numbers::pi * s));
            t.time_s.push_back(j == n ? phase_start_s + p.duration_s : phase_start_s + s * p.duration_s);
            t.position_m.emplace_back(top_m.x(), j == n ? p.to_y : y, top_m.z());
        }
        phase_start_s += p.duration_s;
    }
    return t;
}

}  // namespace oph::haptics


namespace oph::haptics {

std::unique_ptr<Device> make_trajectory_device(const DeviceRequest& q) {
    if (q.live())
        throw DeviceError("device 'trajectory' plays a trajectory; a live target needs 'hand' or 'spidar-sim'");
    require_playable(q);
    return std::make_unique<TrajectoryDevice>(q.trajectory, virtual_capabilities("scripted trajectory"));
}

}  // namespace oph::haptics
