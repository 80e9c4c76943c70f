// The two virtual devices: the trajectory player (with the built-in "press") and the
// simulated hand (a mass-spring-damper checked against its closed-form response).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "haptics/devices/simulated_hand.hpp"
#include "haptics/devices/trajectory_device.hpp"

namespace oph::haptics {
namespace {

DeviceCapabilities caps(const char* name = "test") {
    DeviceCapabilities c;
    c.name = name;
    c.workspace_m.lo = Vec3::Constant(-0.2);
    c.workspace_m.hi = Vec3::Constant(0.2);
    c.max_force_N = 12.0;
    return c;
}

// ---------------------------------------------------------------- TrajectoryDevice ----

TEST(TrajectoryDevice, PlaysTheInterpolationAndItsDerivative) {
    Trajectory t;
    t.time_s = {0.0, 1.0, 2.0};
    t.position_m = {Vec3(0, 0, 0), Vec3(1, 2, 3), Vec3(1, 2, 3)};
    TrajectoryDevice d(t, caps("scripted"));
    EXPECT_EQ(d.capabilities().name, "scripted");
    EXPECT_EQ(d.capabilities().max_force_N, 12.0);
    const DeviceSample a = d.read(0.5);
    EXPECT_EQ(a.time_s, 0.5);
    EXPECT_TRUE(a.valid);
    EXPECT_LT((a.position_m - Vec3(0.5, 1.0, 1.5)).norm(), 1e-12);
    EXPECT_LT((a.velocity_mps - Vec3(1, 2, 3)).norm(), 1e-9);
    EXPECT_LT(d.read(1.5).velocity_mps.norm(), 1e-12);  // held segment
    EXPECT_LT((d.read(-1.0).position_m - Vec3(0, 0, 0)).norm(), 1e-12);  // held at the ends
    EXPECT_LT(d.read(-1.0).velocity_mps.norm(), 1e-12);
    EXPECT_LT((d.read(9.0).position_m - Vec3(1, 2, 3)).norm(), 1e-12);
    // at a knot the central difference averages the two slopes
    EXPECT_LT((d.read(1.0).velocity_mps - Vec3(0.5, 1.0, 1.5)).norm(), 1e-9);
}

TEST(TrajectoryDevice, StoresTheForceAndGuardsNaN) {
    Trajectory t;
    t.time_s = {0.0, 1.0};
    t.position_m = {Vec3::Zero(), Vec3::Zero()};
    TrajectoryDevice d(t, caps());
    d.set_force(Vec3(1, -2, 3));
    EXPECT_EQ(d.last_force_N(), Vec3(1, -2, 3));
    d.set_force(Vec3(std::nan(""), 0, 0));
    EXPECT_EQ(d.last_force_N(), Vec3::Zero());
}

TEST(TrajectoryDevice, RejectsUnplayableTrajectories) {
    Trajectory empty;
    EXPECT_THROW(TrajectoryDevice(empty, caps()), std::invalid_argument);
    Trajectory back;
    back.time_s = {0.0, 1.0, 1.0};
    back.position_m = {Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
    EXPECT_THROW(TrajectoryDevice(back, caps()), std::invalid_argument);
    Trajectory mismatch;
    mismatch.time_s = {0.0, 1.0};
    mismatch.position_m = {Vec3::Zero()};
    EXPECT_THROW(TrajectoryDevice(mismatch, caps()), std::invalid_argument);
    Trajectory nan;
    nan.time_s = {0.0, 1.0};
    nan.position_m = {Vec3::Zero(), Vec3(std::nan(""), 0, 0)};
    EXPECT_NE(validate_trajectory(nan).find("non-finite"), std::string::npos);
    Trajectory ok;
    ok.time_s = {0.0, 1.0};
    ok.position_m = {Vec3::Zero(), Vec3::Zero()};
    EXPECT_THROW(TrajectoryDevice(ok, caps(), 0.0), std::invalid_argument);
}

TEST(TrajectoryDevice, PressPassesThroughItsKeyPoints) {
    const Vec3 top(0.01, 0.05, -0.02);
    const Trajectory p = make_press_trajectory(top, 0.005);  // defaults: 0.5, 1, 1, 1 s; 1 cm
    EXPECT_NEAR(p.duration_s(), 3.5, 1e-12);
    EXPECT_EQ(p.time_s.front(), 0.0);
    auto y = [&](double t) { return p.sample(t).y(); };
    EXPECT_NEAR(y(0.0), 0.060, 1e-12);   // 1 cm above the top
    EXPECT_NEAR(y(0.5), 0.050, 1e-12);   // at the top after the approach
    EXPECT_NEAR(y(1.0), 0.0475, 1e-12);  // half way down the press (cosine midpoint)
    EXPECT_NEAR(y(1.5), 0.045, 1e-12);   // bottom: y_top - 5 mm
    EXPECT_NEAR(y(2.0), 0.045, 1e-12);   // holding
    EXPECT_NEAR(y(2.5), 0.045, 1e-12);   // end of the hold
    EXPECT_NEAR(y(3.0), 0.0525, 1e-12);  // half way back
    EXPECT_NEAR(y(3.5), 0.060, 1e-12);   // back at the start
    double lowest = 1.0;
    for (std::size_t i = 0; i < p.time_s.size(); ++i) {
        lowest = std::min(lowest, p.position_m[i].y());
        EXPECT_EQ(p.position_m[i].x(), top.x());
        EXPECT_EQ(p.position_m[i].z(), top.z());
    }
    EXPECT_NEAR(lowest, 0.045, 1e-15);  // never deeper than asked

    PressTiming custom;
    custom.approach_s = 0.2;
    custom.press_s = 0.3;
    custom.hold_s = 0.4;
    custom.release_s = 0.1;
    custom.clearance_m = 0.02;
    const Trajectory q = make_press_trajectory(Vec3::Zero(), 0.003, custom);
    EXPECT_NEAR(q.duration_s(), 1.0, 1e-12);
    EXPECT_NEAR(q.sample(0.0).y(), 0.02, 1e-12);
    EXPECT_NEAR(q.sample(0.2).y(), 0.0, 1e-12);
    EXPECT_NEAR(q.sample(0.5).y(), -0.003, 1e-12);
    EXPECT_NEAR(q.sample(0.9).y(), -0.003, 1e-12);
    EXPECT_NEAR(q.sample(1.0).y(), 0.02, 1e-12);
}

TEST(TrajectoryDevice, PressVelocityIsContinuous) {
    const Trajectory p = make_press_trajectory(Vec3(0, 0.05, 0), 0.005);
    TrajectoryDevice d(p, caps());
    double max_jump = 0.0, max_speed = 0.0;
    Vec3 prev = d.read(0.0).velocity_mps;
    for (double t = 0.0; t <= 3.6; t += 1e-4) {
        const Vec3 v = d.read(t).velocity_mps;
        max_jump = std::max(max_jump, (v - prev).norm());
        max_speed = std::max(max_speed, v.norm());
        prev = v;
    }
    // peak speed of a cosine ramp: distance * pi / (2 duration); the approach: 1 cm in 0.5 s
    EXPECT_NEAR(max_speed, 0.01 * std::numbers::pi / (2 * 0.5), 0.01 * 0.0314);
    // a linear ramp would jump by its full speed (0.02 m/s here) at every phase boundary;
    // the cosine ramp changes by at most its peak acceleration x 1 ms knots (2e-4 m/s)
    EXPECT_LT(max_jump, 3e-4);
    // at rest at every phase boundary and at the ends
    for (double t : {0.0, 0.5, 1.5, 2.5, 3.5})
        EXPECT_LT(d.read(t).velocity_mps.norm(), 1e-3) << "t = " << t;
    // moving down during the press, up during the release
    EXPECT_LT(d.read(1.0).velocity_mps.y(), -0.007);
    EXPECT_GT(d.read(3.0).velocity_mps.y(), 0.02);
}

TEST(TrajectoryDevice, PressRejectsBadArguments) {
    EXPECT_THROW(make_press_trajectory(Vec3::Zero(), -0.001), std::invalid_argument);
    EXPECT_THROW(make_press_trajectory(Vec3(std::nan(""), 0, 0), 0.005), std::invalid_argument);
    PressTiming t;
    t.hold_s = 0.0;
    EXPECT_THROW(make_press_trajectory(Vec3::Zero(), 0.005, t), std::invalid_argument);
    t = {};
    t.sample_period_s = -1.0;
    EXPECT_THROW(make_press_trajectory(Vec3::Zero(), 0.005, t), std::invalid_argument);
}

// ------------------------------------------------------------------- SimulatedHand ----

/// Closed-form free response y(t) of m y'' + b y' + k y = 0 with y(0) = y0, y'(0) = 0.
double free_response(const HandParams& p, double y0, double t) {
    const double w = p.natural_frequency_rad_s(), z = p.damping_ratio, s = z * w;
    if (std::abs(z - 1.0) < 1e-12) return y0 * std::exp(-w * t) * (1.0 + w * t);
    if (z < 1.0) {
        const double wd = w * std::sqrt(1.0 - z * z);
        return y0 * std::exp(-s * t) * (std::cos(wd * t) + s / wd * std::sin(wd * t));
    }
    const double q = w * std::sqrt(z * z - 1.0), r1 = -s + q, r2 = -s - q;
    return y0 * (r2 * std::exp(r1 * t) - r1 * std::exp(r2 * t)) / (r2 - r1);
}

TEST(SimulatedHand, ValidatesItsParameters) {
    HandParams p;
    EXPECT_EQ(validate(p), "");
    EXPECT_NEAR(p.damping_N_s_per_m(), 2 * 0.9 * std::sqrt(30.0), 1e-12);
    EXPECT_NEAR(p.natural_frequency_rad_s(), std::sqrt(3000.0), 1e-12);
    p.mass_kg = 0.0;
    EXPECT_NE(validate(p).find("mass_kg"), std::string::npos);
    p = {};
    p.stiffness_N_per_m = std::nan("");
    EXPECT_NE(validate(p).find("stiffness_N_per_m"), std::string::npos);
    p = {};
    p.damping_ratio = -0.1;
    EXPECT_NE(validate(p).find("damping_ratio"), std::string::npos);
    EXPECT_THROW(SimulatedHand([](double) { return Vec3::Zero(); }, p, caps()), std::invalid_argument);
    EXPECT_THROW(SimulatedHand(SimulatedHand::Target{}, HandParams{}, caps()), std::invalid_argument);
    EXPECT_THROW(SimulatedHand(Trajectory{}, HandParams{}, caps()), std::invalid_argument);
}

TEST(SimulatedHand, StepResponseMatchesTheClosedForm) {
    // The integrator is exact for the linear ODE (F held, target static), so the only error
    // is rounding: 1e-12 m on a 1 cm step after hundreds of steps. A first-order integrator
    // (semi-implicit Euler at 1 kHz) would be off by ~1e-5 m here.
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> jitter(0.5e-3, 1.5e-3);  // irregular ticks (s)
    for (double zeta : {0.9, 0.3, 1.0, 2.0}) {
        HandParams p;
        p.damping_ratio = zeta;
        const Vec3 target(0.02, -0.01, 0.03);
        SimulatedHand hand([&](double) { return target; }, p, caps());
        const Vec3 dir(0.3, -0.8, 0.5);
        hand.reset(0.0, target + 0.01 * dir);
        double t = 0.0;
        double worst = 0.0;
        while (t < 0.3) {
            t += jitter(rng);
            const DeviceSample s = hand.read(t);
            const Vec3 expect = target + free_response(p, 0.01, t) * dir;
            worst = std::max(worst, (s.position_m - expect).norm());
        }
        EXPECT_LT(worst, 1e-12) << "zeta = " << zeta;
    }
    // and the velocity of the default hand at a few times, by differentiating the closed form
    HandParams p;
    SimulatedHand hand([](double) { return Vec3::Zero(); }, p, caps());
    hand.reset(0.0, Vec3(0, 0.01, 0));
    for (double t : {0.01, 0.05, 0.1}) {
        for (double u = t - 0.01 + 1e-3; u <= t + 1e-12; u += 1e-3) hand.read(u);
        const DeviceSample s = hand.read(t);
        const double h = 1e-6;
        const double v = (free_response(p, 0.01, t + h) - free_response(p, 0.01, t - h)) / (2 * h);
        EXPECT_NEAR(s.velocity_mps.y(), v, 1e-7) << "t = " << t;
        EXPECT_NEAR(s.position_m.y(), free_response(p, 0.01, t), 1e-12) << "t = " << t;
    }
}

TEST(SimulatedHand, ConstantForceSettlesAtTargetPlusForceOverStiffness) {
    const Vec3 target(0.1, 0.2, 0.3);
    SimulatedHand hand([&](double) { return target; }, HandParams{}, caps());
    const Vec3 F(1.0, -3.0, 0.5);  // N
    hand.read(0.0);                // starts at rest on the target
    EXPECT_LT((hand.position_m() - target).norm(), 1e-15);
    for (int k = 1; k <= 3000; ++k) {
        hand.set_force(F);
        hand.read(k * 1e-3);
    }
    // 3 s = 148 time constants 1/(zeta w): settled to rounding
    EXPECT_LT((hand.position_m() - (target + F / 300.0)).norm(), 1e-12);
    EXPECT_LT(hand.velocity_mps().norm(), 1e-10);
    EXPECT_NEAR(hand.position_m().y() - target.y(), -0.01, 1e-12);  // 3 N on 300 N/m = 1 cm
}

TEST(SimulatedHand, TracksAMovingTargetWithoutLag) {
    // the damper acts on the velocity relative to the target: no steady lag on a ramp
    SimulatedHand hand([](double t) { return Vec3(0.02 * t, 0, 0); }, HandParams{}, caps());
    hand.read(0.0);
    for (int k = 1; k <= 2000; ++k) hand.read(k * 1e-3);
    EXPECT_LT(std::abs(hand.position_m().x() - 0.04), 1e-9);
    EXPECT_NEAR(hand.velocity_mps().x(), 0.02, 1e-9);
}

TEST(SimulatedHand, FollowsThePressTrajectory) {
    const Trajectory press = make_press_trajectory(Vec3(0, 0.05, 0), 0.005);
    SimulatedHand hand(press, HandParams{}, caps());
    for (int k = 0; k <= 2500; ++k) hand.read(k * 1e-3);
    EXPECT_NEAR(hand.position_m().y(), 0.045, 1e-6);  // settled at the bottom by the end of the hold
    for (int k = 2501; k <= 4500; ++k) hand.read(k * 1e-3);
    EXPECT_NEAR(hand.position_m().y(), 0.060, 1e-6);  // back at the start
}

/// A stiff one-sided wall at y = 0 rendered as F = k_w max(0, -y) (up), clamped to 20 N; the
/// hand's target is 1 cm inside. Returns the largest |y| and the final state.
struct WallRun {
    double max_abs_y = 0.0;
    double final_y = 0.0;
    double final_speed = 0.0;
    bool finite = true;
};
WallRun press_on_wall(double rate_Hz, double k_wall) {
    SimulatedHand hand([](double) { return Vec3(0, -0.01, 0); }, HandParams{}, caps());
    hand.reset(0.0, Vec3(0, 0.01, 0));
    WallRun r;
    const int n = static_cast<int>(3.0 * rate_Hz);
    for (int k = 1; k <= n; ++k) {
        const DeviceSample s = hand.read(k / rate_Hz);
        const double y = s.position_m.y();
        r.finite = r.finite && s.position_m.allFinite();
        r.max_abs_y = std::max(r.max_abs_y, std::abs(y));
        hand.set_force(clamp_force(Vec3(0, k_wall * std::max(0.0, -y), 0), 20.0));
        r.final_y = y;
        r.final_speed = s.velocity_mps.norm();
    }
    return r;
}

TEST(SimulatedHand, StaysStableAgainstAStiffWallAt4kHzAnd500Hz) {
    const double k_wall = 2000.0;  // N/m, the default device's largest stable stiffness
    const double y_eq = 300.0 * -0.01 / (300.0 + k_wall);  // force balance: -1.304 mm
    for (double rate : {4000.0, 1000.0, 500.0}) {
        const WallRun r = press_on_wall(rate, k_wall);
        EXPECT_TRUE(r.finite) << rate << " Hz";
        EXPECT_LT(r.max_abs_y, 0.0101) << rate << " Hz";  // never beyond the start or the target
        EXPECT_NEAR(r.final_y, y_eq, 1e-7) << rate << " Hz";
        EXPECT_LT(r.final_speed, 1e-5) << rate << " Hz";
    }
}

TEST(SimulatedHand, ReadIsRobustToOddTimes) {
    SimulatedHand hand([](double) { return Vec3(0, 0.1, 0); }, HandParams{}, caps());
    const DeviceSample a = hand.read(5.0);  // first read: at rest on the target
    EXPECT_LT((a.position_m - Vec3(0, 0.1, 0)).norm(), 1e-15);
    hand.set_force(Vec3(0, 30.0, 0));
    hand.read(5.001);
    const Vec3 x = hand.position_m();
    hand.read(4.0);  // backwards: no integration
    EXPECT_EQ(hand.position_m(), x);
    hand.read(5.001);  // same time: no integration
    EXPECT_EQ(hand.position_m(), x);
    hand.read(500.0);  // a long pause: finite and settled under the held 30 N
    EXPECT_TRUE(hand.position_m().allFinite());
    EXPECT_NEAR(hand.position_m().y(), 0.2, 1e-9);
    hand.set_force(Vec3(std::nan(""), 0, 0));
    EXPECT_EQ(hand.force_N(), Vec3::Zero());
    EXPECT_TRUE(hand.read(501.0).position_m.allFinite());
}

}  // namespace
}  // namespace oph::haptics

namespace oph::haptics {
namespace {

// The simulated hand holds the grip at its orientation target exactly (a stiff wrist); a
// non-finite or zero target reads as the last good one; without one, the identity.
TEST(SimulatedHand, HoldsTheGripAtItsOrientationTarget) {
    SimulatedHand plain([](double) { return Vec3::Zero(); }, HandParams{}, caps());
    EXPECT_TRUE(plain.read(0.0).orientation.isApprox(Quat::Identity(), 0.0));
    Quat target(Eigen::AngleAxisd(0.4, Vec3(1.0, 2.0, 3.0).normalized()));
    Quat unnormalised = target;
    unnormalised.coeffs() *= 3.0;
    Quat given = unnormalised;
    SimulatedHand hand([](double) { return Vec3::Zero(); }, HandParams{}, caps());
    hand.set_orientation_target([&](double) { return given; });
    EXPECT_LT(hand.read(0.001).orientation.angularDistance(target), 1e-15);
    EXPECT_NEAR(hand.read(0.002).orientation.norm(), 1.0, 1e-15);
    given = Quat(std::nan(""), 0.0, 0.0, 0.0);
    EXPECT_LT(hand.read(0.003).orientation.angularDistance(target), 1e-15) << "NaN: the last good one";
    given.coeffs().setZero();
    EXPECT_LT(hand.read(0.004).orientation.angularDistance(target), 1e-15) << "zero: the last good one";
}

}  // namespace
}  // namespace oph::haptics
