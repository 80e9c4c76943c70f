// The paper's result, pinned: the haptic constraint stays stable where the force-based
// coupling oscillates (method.md section 6), and the hard cases of haptic rendering.
//
// "Stable" is only worth something when the box is really pressed: a coupling that never
// pushes (k_c = 0, or its push switched off) is perfectly steady too, and so is one that
// renders no force. So every constraint press is first checked against numbers derived from
// the scripted press, not from the code's output: the surface under the proxy goes down by
// at least what one particle tied to its rest would (method.md 6.1) and less than the device,
// the touched particle goes down with it, and the force is the virtual coupling's spring
// stretched over the gap the box leaves.
#include <gtest/gtest.h>

#include <cmath>

#include "app/experiment/paper_experiment.hpp"
#include "engine/world.hpp"
#include "haptics/session/session.hpp"

namespace oph::haptics {
namespace {

PressRun press(CouplingDesc::Kind kind, double k_f, double k_c, double stiffness) {
    PressSpec s;
    s.coupling = kind;
    s.k_f_N_per_m = k_f;
    s.k_c = k_c;
    s.stiffness = stiffness;
    return run_press(find_haptic_scene("paper-box"), s);
}

/// method.md 6.1: one particle pulled toward its rest by a = 1 - (1 - k)^(1/n_s) and pushed
/// toward the device by b = k_c' = 1 - (1 - k_c)^(1/n_s) in every projection settles at
/// y/D = b / (a + b - ab) of the gap D. A particle of the box is held back less than that
/// (its groups' goals follow it down), so the box goes at least as deep.
double one_particle_fraction(double k, double k_c, int n_s) {
    const double a = 1.0 - std::pow(1.0 - k, 1.0 / n_s);
    const double b = 1.0 - std::pow(1.0 - k_c, 1.0 / n_s);
    return b / (a + b - a * b);
}

struct HoldMeans {
    double force_N = 0.0;          // F_user along +y
    double particle_drop_m = 0.0;  // the touched particle below its height before contact
};

// Means over the second half of the hold (where run_press measures surface_depth_m).
HoldMeans hold_means(const PressRun& r) {
    HoldMeans m;
    const double rest_particle_y = r.records.front().particle_m.y();
    int n = 0;
    for (const TickRecord& t : r.records)
        if (t.time_s >= 0.5 * (r.hold_start_s + r.hold_end_s) && t.time_s <= r.hold_end_s) {
            m.force_N += t.force_N.y();
            m.particle_drop_m += rest_particle_y - t.particle_m.y();
            ++n;
        }
    if (n > 0) {
        m.force_N /= n;
        m.particle_drop_m /= n;
    }
    return m;
}

/// The haptic-constraint press really pressed the box. Returns the mean hold force (N).
double expect_presses_the_box(const PressRun& r) {
    const HapticScene scene = find_haptic_scene("paper-box");
    // the gap D: the device ends depth_m below the top, the proxy's centre rests r_p above it
    // (a tool's grip: its reach below the grip)
    const double D = r.spec.depth_m + r.spec.tool.reach_below_grip_m(scene.coupling.proxy_radius_m);
    const int n_s = scene.objects.front().solver.iterations;
    // (the one-particle floor is the 3-DOF sphere's: a tool across the top shares its push
    // among several particles, each held back by the box, so only a tenth of D is asked)
    const double floor_m = r.spec.tool.three_dof() ? D * one_particle_fraction(r.spec.stiffness, r.spec.k_c, n_s) : 0.1 * D;
    const double h = r.surface_depth_m;
    EXPECT_GT(h, floor_m) << "the surface under the proxy must go down (D = " << D << " m)";
    EXPECT_LT(h, D) << "the constraint pushes only while the device is beyond the proxy";
    const HoldMeans m = hold_means(r);
    EXPECT_NEAR(m.particle_drop_m, h, 0.2 * h) << "the box itself must move, not only the proxy";
    // F_user = k_f (l - u): the spring stretched over the gap the box leaves, D - h (the
    // device and proxy are at rest in the hold, so the damper adds nothing)
    const double spring_N = r.spec.k_f_N_per_m * (D - h);
    EXPECT_NEAR(m.force_N, spring_N, 0.05 * spring_N);
    // meaningfully non-zero: a tenth of a newton (the weight of 10 g), felt through the device
    EXPECT_GT(m.force_N, 0.1);
    return m.force_N;
}

// On the real 8 g box under a scripted press, the force-based coupling's loop gain (17-50)
// is far beyond divergence: the run leaves the frame and is labelled diverged (its p2p is
// no oscillation), while the haptic constraint presses the box and stays stable.
TEST(PaperResult, ForceBasedDivergesOnTheRealBoxWhereTheConstraintStaysStable) {
    for (const auto& [k_f, stiffness] : {std::pair{300.0, 0.5}, std::pair{300.0, 0.3}}) {
        const PressRun f = press(CouplingDesc::Kind::ForceBased, k_f, 0.225, stiffness);
        const PressRun c = press(CouplingDesc::Kind::HapticConstraint, k_f, 0.225, stiffness);
        SCOPED_TRACE(stiffness);
        // the comparison counts only when both couplings really act on the user
        expect_presses_the_box(c);
        EXPECT_GT(f.metrics.max_force_N, 0.1) << "the force-based run must render a force";
        EXPECT_EQ(f.state, PressState::Diverged);
        EXPECT_TRUE(f.left_frame || f.metrics.pop_through > 0);
        EXPECT_TRUE(std::isnan(f.oscillation_p2p_N()));
        EXPECT_EQ(c.state, PressState::Stable);
        EXPECT_FALSE(c.left_frame);
        EXPECT_EQ(c.metrics.pop_through, 0);
    }
}

TEST(PaperResult, HapticConstraintSettlesAndStaysPassive) {
    const PressRun c = press(CouplingDesc::Kind::HapticConstraint, 300.0, 0.225, 0.5);
    expect_presses_the_box(c);  // settled and passive because it pushes, not because it does nothing
    EXPECT_LT(c.metrics.settle_time_s, 0.3);
    // over a press-hold-release cycle the user port gives back no more than it received:
    // a small fraction of the work done pressing (F ~ 1 N over ~5 mm ~ 5 mJ)
    EXPECT_LT(c.metrics.passivity_J, 1e-4);
    EXPECT_EQ(c.metrics.pop_through, 0);
    EXPECT_LT(c.metrics.max_penetration_m, 1e-4);
}

// The paper's procedure with a 6-DOF tool (experiment paper --tool capsule): the capsule,
// flat across the box's top, presses the box as the sphere does, by the numbers above with
// the grip resting its reach (the radius, 3 mm) above the top, holds steady by the paper's
// criterion, and stays out of the surface. The unsymmetric box tips it a little: a torque is
// felt, well inside the clamp.
TEST(PaperResult, ACapsulePressesTheBoxByTheSameNumbersAndHoldsSteady) {
    PressSpec s;
    s.coupling = CouplingDesc::Kind::HapticConstraint;
    s.k_f_N_per_m = 300.0;
    s.k_c = 0.225;
    s.tool = builtin_capsule();
    const PressRun c = run_press(find_haptic_scene("paper-box"), s);
    const double force_N = expect_presses_the_box(c);
    EXPECT_EQ(c.state, PressState::Stable) << "p2p " << c.metrics.p2p_force_N << " N";
    EXPECT_EQ(c.metrics.pop_through, 0);
    EXPECT_LT(c.metrics.max_penetration_m, 2e-4);
    EXPECT_GT(c.metrics.max_torque_Nm, 1e-4);
    EXPECT_LT(c.metrics.max_torque_Nm, 0.05);
    EXPECT_GT(force_N, press(CouplingDesc::Kind::HapticConstraint, 300.0, 0.225, 0.5).mean_hold_force_N)
        << "a capsule across the top bends more of the box than a 1 mm sphere: it is felt stiffer";
}

TEST(PaperResult, HapticConstraintSettlesWithinAThirdOfASecondOfContact) {
    // a quick press: the device goes from touching the top to 5 mm deep in 50 ms, so the
    // time from contact is the coupling's settling, not the device's motion
    PressSpec s;
    s.coupling = CouplingDesc::Kind::HapticConstraint;
    s.k_f_N_per_m = 300.0;
    s.k_c = 0.225;
    s.timing.press_s = 0.05;
    const PressRun r = run_press(find_haptic_scene("paper-box"), s);
    expect_presses_the_box(r);
    double contact_s = -1.0;
    for (const TickRecord& t : r.records)
        if (t.contact) {
            contact_s = t.time_s;
            break;
        }
    ASSERT_GE(contact_s, 0.0) << "the press must touch";
    // the settled force: the mean over the last 0.2 s of the hold
    double sum = 0.0;
    int n = 0;
    for (const TickRecord& t : r.records)
        if (t.time_s > r.hold_end_s - 0.2 && t.time_s <= r.hold_end_s) {
            sum += t.force_N.y();
            ++n;
        }
    ASSERT_GT(n, 100);
    const double settled = sum / n;
    ASSERT_GT(std::abs(settled), 0.05) << "a real press";
    // the last time within the hold the force is more than 5 % off its settled value
    double last_off_s = contact_s;
    for (const TickRecord& t : r.records)
        if (t.time_s >= contact_s && t.time_s <= r.hold_end_s && std::abs(t.force_N.y() - settled) > 0.05 * std::abs(settled))
            last_off_s = t.time_s;
    EXPECT_LT(last_off_s - contact_s, 0.3) << "settled force " << settled << " N";
}

// A large press of the bunny where it faces up (its top is an ear tip: pressed 3 cm there
// the proxy slides off it and loses the surface for the whole hold, the paper's known
// limitation). At the highest point whose normal is within 11 degrees of +y, the device goes
// 15 mm into the 8 cm bunny with k_c = 1: the proxy must keep the contact through the whole
// hold without sliding off, never sink below its skin, the force must push the user back at
// every tick, and the bunny itself must go down most of the 15 mm (k_c = 0 moves nothing).
TEST(PaperResult, LargeBunnyPressKeepsTheSurface) {
    const HapticScene scene = find_haptic_scene("bunny");
    const World world = make_haptic_world(scene, true);
    const TriMesh& rest = world.objects.front().model.rest_surface;
    int flat = -1;
    for (int i = 0; i < static_cast<int>(rest.positions.size()); ++i)
        if (rest.normals[i].y() > 0.98 && (flat < 0 || rest.positions[i].y() > rest.positions[flat].y())) flat = i;
    ASSERT_GE(flat, 0);
    PressSpec s;
    s.coupling = CouplingDesc::Kind::HapticConstraint;
    s.depth_m = 0.015;
    s.k_c = 1.0;
    s.press_point_m = rest.positions[flat];
    const PressRun r = run_press(scene, s);
    EXPECT_EQ(r.metrics.pop_through, 0);
    // never below the surface by more than its skin ε (1e-5 m)
    EXPECT_LT(r.metrics.max_penetration_m, 1e-5);
    const double rest_particle_y = r.records.front().particle_m.y();
    int hold = 0, in_contact = 0;
    double min_force_N = 1e300, drop_m = 0.0, slide_m = 0.0;
    for (const TickRecord& t : r.records)
        if (t.time_s >= r.hold_start_s && t.time_s <= r.hold_end_s) {
            ++hold;
            in_contact += t.contact;
            min_force_N = std::min(min_force_N, t.force_N.y());
            drop_m += rest_particle_y - t.particle_m.y();
            slide_m = std::max(slide_m, std::hypot(t.proxy_m.x() - s.press_point_m->x(), t.proxy_m.z() - s.press_point_m->z()));
        }
    ASSERT_GT(hold, 100);
    EXPECT_EQ(in_contact, hold) << "the proxy lost the surface during the hold";
    EXPECT_GT(min_force_N, 0.0) << "the device is below the proxy: the force pushes up";
    EXPECT_LT(slide_m, 1e-3) << "the proxy slid off the pressed spot";
    EXPECT_GT(drop_m / hold, 0.6 * s.depth_m) << "a large deformation of the bunny itself";
    EXPECT_LT(r.surface_depth_m, s.depth_m + scene.coupling.proxy_radius_m);
}

}  // namespace
}  // namespace oph::haptics
