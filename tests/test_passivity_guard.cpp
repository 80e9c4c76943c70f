// The passivity controller at the user's port (Hannaford & Ryu 2002) and the physics guard:
// analytic cases for the controller, and the guard undoing a step that went non-finite or
// diverged, both switchable off (the paper experiment runs without them).
#include <gtest/gtest.h>

#include <limits>

#include "engine/scenes.hpp"
#include "haptics/devices/device_request.hpp"
#include "haptics/devices/trajectory_device.hpp"
#include "haptics/session/passivity.hpp"
#include "haptics/session/session.hpp"
#include "tests/support/test_support.hpp"

namespace oph::haptics {
namespace {

// A device moved at constant speed through a 1-D environment F = s k x (s = +1: an "active
// spring" pushing the hand along its motion, which creates ½ k x² of energy; s = -1: a plain
// spring). Returns the energy the user put in, sum of -F·Δx, after `ticks` ticks at 1 kHz.
struct PortRun {
    double energy_in_J = 0.0;
    long active = 0;
    double max_damping = 0.0;
};
PortRun push_through(double sign, bool controller, int ticks, double k = 500.0, double v = 0.05) {
    PassivitySettings ps;
    ps.enabled = controller;
    PassivityController pc(ps);
    const double h = 1e-3;
    Vec3 x = Vec3::Zero(), f = Vec3::Zero();
    PortRun r;
    for (int n = 1; n <= ticks; ++n) {
        const Vec3 moved(v * h, 0.0, 0.0);
        r.energy_in_J -= f.dot(moved);  // what the force applied over the last tick did
        x += moved;
        f = sign * k * x + pc.update(f, moved, h, true);
        r.max_damping = std::max(r.max_damping, pc.damping_Ns_per_m());
    }
    r.active = pc.active_ticks();
    return r;
}

TEST(Passivity, AnActiveEnvironmentIsHeldPassive) {
    // without the controller the active spring gives the hand ½ k x² (discretely k h² v² n(n-1)/2)
    // (a spring weak enough for the capped damper: k x <= 50 N s/m * v all the way)
    const int n = 200;
    const double k = 100.0, v = 0.05, h = 1e-3;
    const PortRun off = push_through(+1.0, false, n, k, v);
    EXPECT_NEAR(off.energy_in_J, -0.5 * k * (v * h) * (v * h) * n * (n - 1), 1e-12);
    EXPECT_EQ(off.active, 0);
    // with it, each tick's deficit is dissipated over the next: the energy in stays above what
    // two ticks of the spring can create at the end, 2 k x v h
    const PortRun on = push_through(+1.0, true, n, k, v);
    EXPECT_GT(on.active, n / 2);
    EXPECT_GE(on.energy_in_J, -2.0 * k * (v * n * h) * v * h - 1e-12);
    EXPECT_LT(on.energy_in_J, 0.01 * off.energy_in_J * -1.0 + 1e-12);
}

TEST(Passivity, APlainSpringBeingPressedNeedsNoControl) {
    const PortRun r = push_through(-1.0, true, 200);
    EXPECT_EQ(r.active, 0);
    EXPECT_GT(r.energy_in_J, 0.0);
}

TEST(Passivity, TheDamperIsCappedAndResetsOutOfContact) {
    PassivitySettings ps;
    ps.max_damping_Ns_per_m = 2.0;
    PassivityController pc(ps);
    const Vec3 moved(1e-4, 0.0, 0.0);  // 0.1 m/s
    // 1 N along the motion for one tick: -1e-4 J; alpha = 1e-4 / (1e-3 * 0.01) = 10 > 2
    const Vec3 f = pc.update(Vec3(1.0, 0.0, 0.0), moved, 1e-3, true);
    EXPECT_DOUBLE_EQ(pc.damping_Ns_per_m(), 2.0);
    EXPECT_DOUBLE_EQ(f.x(), -0.2);
    EXPECT_LT(pc.energy_J(), 0.0);
    // out of contact: nothing, and the observer starts again
    EXPECT_EQ(pc.update(Vec3(1.0, 0.0, 0.0), moved, 1e-3, false), Vec3::Zero());
    EXPECT_EQ(pc.energy_J(), 0.0);
    // at rest: no velocity to damp, whatever the deficit
    pc.update(Vec3(1.0, 0.0, 0.0), moved, 1e-3, true);
    EXPECT_EQ(pc.update(Vec3::Zero(), Vec3::Zero(), 1e-3, true), Vec3::Zero());
}

// The guard: a step that leaves the touched object non-finite (a NaN planted in one particle)
// or deformed beyond its size is undone, counted, and the run goes on finite and at rest.
TEST(PhysicsGuard, ANonFiniteOrDivergedStepIsUndoneAtRestAndCounted) {
    World world = make_world(find_scene("paper-box"), true);
    TrajectoryDevice device(make_press_trajectory(top_of(world.objects.front().model)), virtual_capabilities("press"));
    SessionSettings ss;
    ss.coupling.kind = CouplingDesc::Kind::HapticConstraint;
    HapticSession session(world, device, ss);
    for (int k = 0; k < 20; ++k) EXPECT_FALSE(session.physics_step().restored);
    const int top = test::top_particle(session.object().model);  // free: the box's bottom is held
    const State before = session.object().state;
    session.object().state.position_m[top].x() = std::numeric_limits<double>::quiet_NaN();
    EXPECT_TRUE(session.physics_step().restored);
    EXPECT_EQ(session.guard_restores(), 1);
    EXPECT_TRUE(all_finite(session.object().state));
    for (std::size_t i = 0; i < before.position_m.size(); ++i) {
        EXPECT_EQ(session.object().state.position_m[i], before.position_m[i]);
        EXPECT_EQ(session.object().state.velocity_mps[i], Vec3::Zero());
    }
    // the top particle thrown two object sizes from the rest of the box (a fall would not count)
    const double L = session.object().model.characteristic_length_m;
    session.object().state.position_m[top].y() += 2.0 * kGuardDeformation_sizes * L;
    EXPECT_TRUE(session.physics_step().restored);
    EXPECT_EQ(session.guard_restores(), 2);
    for (int k = 0; k < 20; ++k) EXPECT_FALSE(session.physics_step().restored);
    EXPECT_TRUE(all_finite(session.object().state));
}

TEST(PhysicsGuard, SwitchedOffTheNaNSpreads) {
    World world = make_world(find_scene("paper-box"), true);
    TrajectoryDevice device(make_press_trajectory(top_of(world.objects.front().model)), virtual_capabilities("press"));
    SessionSettings ss;
    ss.physics_guard = false;
    HapticSession session(world, device, ss);
    session.object().state.position_m[3].x() = std::numeric_limits<double>::quiet_NaN();
    EXPECT_FALSE(session.physics_step().restored);
    EXPECT_FALSE(all_finite(session.object().state));
    EXPECT_EQ(session.guard_restores(), 0);
}

TEST(PhysicsGuard, MaxDeformationIgnoresRigidMotion) {
    World world = make_world(find_scene("bunny"), false);
    WorldObject& o = world.objects.front();
    EXPECT_NEAR(max_deformation(o.model, o.state), 0.0, 1e-12);
    const Quat q(Eigen::AngleAxisd(2.5, Vec3(0.3, 0.9, -0.2).normalized()));
    for (std::size_t i = 0; i < o.state.position_m.size(); ++i)
        o.state.position_m[i] = q * o.model.rest_position_m[i] + Vec3(1.0, -2.0, 3.0);
    EXPECT_NEAR(max_deformation(o.model, o.state), 0.0, 1e-9);
    o.state.position_m[7] += Vec3(0.0, 0.01, 0.0);  // one particle 1 cm off: about 1 cm
    EXPECT_NEAR(max_deformation(o.model, o.state), 0.01, 0.002);
}

}  // namespace
}  // namespace oph::haptics
