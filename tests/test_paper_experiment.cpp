// The paper's result, pinned: the haptic constraint stays stable where the force-based
// coupling oscillates (method.md section 6), and the hard cases of haptic rendering.
#include <gtest/gtest.h>

#include "haptics/paper_experiment.hpp"
#include "haptics/session.hpp"

namespace oph::haptics {
namespace {

PressRun press(CouplingDesc::Kind kind, double k_f, double k_c, double stiffness) {
    PressSpec s;
    s.coupling = kind;
    s.k_f_N_per_m = k_f;
    s.k_c = k_c;
    s.stiffness = stiffness;
    return run_press(find_scene("paper-box"), s);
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

TEST(PaperResult, LargeBunnyPressNeverFallsThrough) {
    Scene scene = find_scene("bunny");
    PressSpec s;
    s.coupling = CouplingDesc::Kind::HapticConstraint;
    s.depth_m = 0.03;  // the device 3 cm inside an 8 cm bunny
    s.k_c = 0.5;
    const PressRun r = run_press(scene, s);
    EXPECT_EQ(r.metrics.pop_through, 0);
    // never below the surface by more than ε (skin 1e-5 m) plus the surface's own motion
    // within one physics step
    EXPECT_LT(r.metrics.max_penetration_m, 5e-4);
    EXPECT_GT(r.surface_depth_m, 0.005) << "a large deformation";
}

}  // namespace
}  // namespace oph::haptics
