#include "haptics/devices/simulated_hand.hpp"
#include "haptics/devices/device_request.hpp"

#include <cmath>
#include <stdexcept>
#include <utility>

#include "haptics/devices/trajectory_device.hpp"

namespace oph::haptics {

namespace {

std::string bad(const char* field, double value, const char* rule) {
    return std::string("HandParams: ") + field + " = " + std::to_string(value) + " " + rule;
}

/// The state-transition matrix Phi(h) = exp(A h) of y'' = -w^2 y - 2 zeta w y', with
/// A = [[0, 1], [-w^2, -2 sigma]], sigma = zeta w. Writing A = -sigma I + N, N^2 = mu2 I with
/// mu2 = w^2 (zeta^2 - 1), so exp(A h) = exp(-sigma h) (C I + S N), C = cosh(mu h),
/// S = sinh(mu h) / mu (cos / sin for mu2 < 0). Near critical damping the series avoid the
/// 0/0. One formula for under-, critically and over-damped hands.
struct Transition {
    double yy, yv, vy, vv;  ///< [y, v](h) = [[yy, yv], [vy, vv]] [y, v](0)
};

Transition transition(double w, double zeta, double h) {
    const double sigma = zeta * w;
    const double z = w * w * (zeta * zeta - 1.0) * h * h;  // (mu h)^2, either sign
    double C, S;
    if (std::abs(z) < 1e-4) {
        // Taylor series of cosh(sqrt z) and sinh(sqrt z)/sqrt z; next terms ~ z^4/8! < 1e-20.
        C = 1.0 + z * (1.0 / 2.0 + z * (1.0 / 24.0 + z / 720.0));
        S = h * (1.0 + z * (1.0 / 6.0 + z * (1.0 / 120.0 + z / 5040.0)));
    } else if (z > 0.0) {
        const double r = std::sqrt(z);
        C = std::cosh(r);
        S = h * std::sinh(r) / r;
    } else {
        const double r = std::sqrt(-z);
        C = std::cos(r);
        S = h * std::sin(r) / r;
    }
    const double e = std::exp(-sigma * h);
    return {e * (C + S * sigma), e * S, -e * S * w * w, e * (C - S * sigma)};
}

}  // namespace

double HandParams::damping_N_s_per_m() const { return 2.0 * damping_ratio * std::sqrt(stiffness_N_per_m * mass_kg); }
double HandParams::natural_frequency_rad_s() const { return std::sqrt(stiffness_N_per_m / mass_kg); }

std::string validate(const HandParams& p) {
    if (!std::isfinite(p.mass_kg) || p.mass_kg <= 0.0) return bad("mass_kg", p.mass_kg, "kg must be positive and finite");
    if (!std::isfinite(p.stiffness_N_per_m) || p.stiffness_N_per_m <= 0.0)
        return bad("stiffness_N_per_m", p.stiffness_N_per_m, "N/m must be positive and finite");
    if (!std::isfinite(p.damping_ratio) || p.damping_ratio < 0.0)
        return bad("damping_ratio", p.damping_ratio, "(b / 2 sqrt(k m)) must be >= 0 and finite");
    return {};
}

SimulatedHand::SimulatedHand(Trajectory target, const HandParams& params, DeviceCapabilities capabilities)
    : target_traj_(std::move(target)), params_(params), capabilities_(std::move(capabilities)) {
    if (const std::string err = validate_trajectory(target_traj_); !err.empty())
        throw std::invalid_argument("SimulatedHand: target trajectory: " + err);
    if (const std::string err = validate(params_); !err.empty()) throw std::invalid_argument("SimulatedHand: " + err);
}

SimulatedHand::SimulatedHand(Target target, const HandParams& params, DeviceCapabilities capabilities)
    : target_fn_(std::move(target)), params_(params), capabilities_(std::move(capabilities)) {
    if (!target_fn_) throw std::invalid_argument("SimulatedHand: the target function is empty");
    if (const std::string err = validate(params_); !err.empty()) throw std::invalid_argument("SimulatedHand: " + err);
}

void SimulatedHand::reset(double time_s, const Vec3& position_m, const Vec3& velocity_mps) {
    started_ = true;
    time_s_ = time_s;
    x_m_ = position_m;
    v_mps_ = velocity_mps;
    anchor_m_ = target(time_s);
}

void SimulatedHand::set_force(const Vec3& force_N) { force_N_ = force_N.allFinite() ? force_N : Vec3::Zero(); }

void SimulatedHand::advance(double h, double t_end_s) {
    // Exact step of length h (s) with F held and the anchor linear from anchor_m_ (at
    // t_end_s - h) to a1 (at t_end_s); see the header.
    const Vec3 a1 = target(t_end_s);
    const Vec3 anchor_velocity = (a1 - anchor_m_) / h;                    // m/s
    const Vec3 offset = force_N_ / params_.stiffness_N_per_m;             // F/k (m)
    const Vec3 y0 = x_m_ - anchor_m_ - offset;                            // m
    const Vec3 yd0 = v_mps_ - anchor_velocity;                            // m/s
    const Transition T = transition(params_.natural_frequency_rad_s(), params_.damping_ratio, h);
    x_m_ = (T.yy * y0 + T.yv * yd0) + a1 + offset;
    v_mps_ = (T.vy * y0 + T.vv * yd0) + anchor_velocity;
    anchor_m_ = a1;
    time_s_ = t_end_s;
}

DeviceSample SimulatedHand::read(double time_s) {
    if (!started_) {
        reset(time_s, target(time_s));
    } else if (time_s > time_s_) {
        if (time_s - time_s_ > kMaxGap_s) {  // a paused loop: keep the state, skip the gap
            time_s_ = time_s - kMaxGap_s;
            anchor_m_ = target(time_s_);
        }
        const double total = time_s - time_s_;
        const int n = static_cast<int>(std::ceil(total / kMaxSubstep_s));
        const double t0 = time_s_;
        for (int i = 1; i <= n; ++i) {
            const double t_i = i == n ? time_s : t0 + total * static_cast<double>(i) / n;
            advance(t_i - time_s_, t_i);
        }
    }
    if (orientation_fn_) {
        const Quat q = orientation_fn_(time_s);
        if (q.coeffs().allFinite() && q.norm() > 0.0) orientation_ = q.normalized();
    }
    DeviceSample s;
    s.time_s = time_s;
    s.position_m = x_m_;
    s.velocity_mps = v_mps_;
    s.orientation = orientation_;
    return s;
}

void SimulatedHand::set_orientation_target(std::function<Quat(double)> orientation) {
    orientation_fn_ = std::move(orientation);
}

}  // namespace oph::haptics


namespace oph::haptics {

std::unique_ptr<Device> make_hand_device(const DeviceRequest& q) {
    require_playable(q);
    auto hand = q.live() ? std::make_unique<SimulatedHand>(q.target, q.hand, virtual_capabilities("simulated hand"))
                         : std::make_unique<SimulatedHand>(q.trajectory, q.hand, virtual_capabilities("simulated hand"));
    if (q.orientation_target) hand->set_orientation_target(q.orientation_target);
    return hand;
}

}  // namespace oph::haptics
