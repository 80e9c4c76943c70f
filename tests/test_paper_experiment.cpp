// The paper's result, pinned: the haptic constraint stays stable where the force-based
// coupling oscillates (method.md section 6), and the hard cases of haptic rendering.
#include <gtest/gtest.h>

#include <cmath>

#include "app/experiment/paper_experiment.hpp"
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

TEST(PaperResult, ForceBasedOscillatesFiveTimesMoreAtHighSpringAndSoftModel) {
    for (const auto& [k_f, stiffness] : {std::pair{300.0, 0.5}, std::pair{300.0, 0.3}}) {
        const PressRun f = press(CouplingDesc::Kind::ForceBased, k_f, 0.225, stiffness);
        const PressRun c = press(CouplingDesc::Kind::HapticConstraint, k_f, 0.225, stiffness);
        SCOPED_TRACE(stiffness);
        EXPECT_GE(f.metrics.p2p_force_N, 5.0 * c.metrics.p2p_force_N)
            << "force-based p2p " << f.metrics.p2p_force_N << " N, constraint " << c.metrics.p2p_force_N << " N";
        EXPECT_GT(c.metrics.max_force_N, 0.05) << "the constraint run must really press";
    }
}

TEST(PaperResult, HapticConstraintSettlesAndStaysPassive) {
    const PressRun c = press(CouplingDesc::Kind::HapticConstraint, 300.0, 0.225, 0.5);
    EXPECT_LT(c.metrics.settle_time_s, 0.3);
    // over a press-hold-release cycle the user port gives back no more than it received:
    // a small fraction of the work done pressing (F ~ 1 N over ~5 mm ~ 5 mJ)
    EXPECT_LT(c.metrics.passivity_J, 1e-4);
    EXPECT_EQ(c.metrics.pop_through, 0);
    EXPECT_LT(c.metrics.max_penetration_m, 1e-4);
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

TEST(PaperResult, LargeBunnyPressNeverFallsThrough) {
    HapticScene scene = find_haptic_scene("bunny");
    PressSpec s;
    s.coupling = CouplingDesc::Kind::HapticConstraint;
    s.depth_m = 0.03;  // the device 3 cm inside an 8 cm bunny
    s.k_c = 0.5;
    const PressRun r = run_press(scene, s);
    EXPECT_EQ(r.metrics.pop_through, 0);
    // never below the surface by more than its skin ε (1e-5 m); measured about half of it
    EXPECT_LT(r.metrics.max_penetration_m, 1e-5);
    EXPECT_GT(r.surface_depth_m, 0.005) << "a large deformation";
}

}  // namespace
}  // namespace oph::haptics
