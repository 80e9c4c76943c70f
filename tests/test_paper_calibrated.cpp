// paper-box-calibrated (issue 13): the configuration `experiment search` found, pinned. The
// identification gives the paper's pairs within 10 %; with the hand in the loop the
// force-based oscillation grows as k_f rises and as the stiffness falls, while the haptic
// constraint stays steady and presses the box as deep as the force-based coupling does.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "app/experiment/paper_search.hpp"
#include "app/experiment/paper_tests.hpp"

namespace oph::haptics {
namespace {

const HapticScene& calibrated() {
    static const HapticScene scene = find_haptic_scene("paper-box-calibrated");
    return scene;
}

TEST(PaperCalibrated, SceneHoldsTheSearchedConfiguration) {
    const HapticScene& s = calibrated();
    EXPECT_DOUBLE_EQ(s.coupling.force_mass_scale, kPaperMassScaleAt100Hz);
    EXPECT_EQ(s.device.kind, "spidar-sim");
    EXPECT_DOUBLE_EQ(s.objects.front().solver.dt_s, 0.01);  // the paper's step
    // the hand_* keys reach the request the device is built from
    const DeviceRequest q = device_request(s.device, Trajectory{});
    EXPECT_DOUBLE_EQ(q.hand.mass_kg, 0.02);
    EXPECT_DOUBLE_EQ(q.hand.stiffness_N_per_m, 100.0);
    EXPECT_DOUBLE_EQ(q.hand.damping_ratio, 0.07);
    // the box is the paper's: the calibration is the coupling's and the hand's, not the box's
    const HapticScene paper = find_haptic_scene("paper-box");
    EXPECT_DOUBLE_EQ(s.objects.front().mass_kg, paper.objects.front().mass_kg);
    EXPECT_DOUBLE_EQ(s.objects.front().solver.stiffness, paper.objects.front().solver.stiffness);
    EXPECT_EQ(s.objects.front().placement.particles, paper.objects.front().placement.particles);
    // and it is one of the search grid's configurations
    bool in_grid = false;
    for (const HandConfig& c : search_grid())
        in_grid |= c.dt_s == s.objects.front().solver.dt_s && c.mass_scale == s.coupling.force_mass_scale &&
                   c.hand.mass_kg == s.device.hand.mass_kg && c.hand.stiffness_N_per_m == s.device.hand.stiffness_N_per_m &&
                   c.hand.damping_ratio == s.device.hand.damping_ratio;
    EXPECT_TRUE(in_grid);
}

TEST(PaperCalibrated, IdentificationGivesThePapersPairsWithin10Percent) {
    for (std::size_t k = 0; k < kPaperKf.size(); ++k) {
        const Identification id = identify_k_c(calibrated(), kPaperKf[k], kPaperKc[k], PressSpec{});
        SCOPED_TRACE("k_f " + std::to_string(kPaperKf[k]));
        EXPECT_FALSE(id.saturated);
        EXPECT_TRUE(id.matched) << identification_note(id);
        EXPECT_NEAR(id.k_c, kPaperKc[k], kPairTolerance * kPaperKc[k]);
        // the paper's h is the particle's: the proxy goes down by about as much
        EXPECT_NEAR(id.proxy_drop_force_m, id.depth_force_m, 0.05 * id.depth_force_m);
    }
}

TEST(PaperCalibrated, ForceBasedOscillatesMoreAsKfRisesAndStiffnessFallsConstraintSteady) {
    const PaperTests t = run_paper_tests(calibrated());
    for (const auto* runs : {&t.test1_force, &t.test2_force})
        for (const PressRun& r : *runs) EXPECT_NE(r.state, PressState::Diverged) << r.spec.k_f_N_per_m << " " << r.spec.stiffness;
    for (const auto* runs : {&t.test1_force, &t.test2_force}) {
        EXPECT_LT((*runs)[0].metrics.p2p_force_N, (*runs)[1].metrics.p2p_force_N);
        EXPECT_LT((*runs)[1].metrics.p2p_force_N, (*runs)[2].metrics.p2p_force_N);
    }
    // the softest press oscillates visibly with the force-based coupling, several times
    // more than with the haptic constraint
    EXPECT_EQ(t.test2_force[2].state, PressState::Chatter);
    EXPECT_GT(t.test2_force[2].metrics.p2p_force_N, 3.0 * t.test2_constraint[2].metrics.p2p_force_N);
    for (std::size_t k = 0; k < 3; ++k)
        for (const auto& [force, constraint] : {std::pair{&t.test1_force[k], &t.test1_constraint[k]},
                                                std::pair{&t.test2_force[k], &t.test2_constraint[k]}}) {
            SCOPED_TRACE("k_f " + std::to_string(constraint->spec.k_f_N_per_m) + ", k " + std::to_string(constraint->spec.stiffness));
            EXPECT_EQ(constraint->state, PressState::Stable);
            // "steady" only counts when the constraint really presses: the same spring effect
            // as the force-based coupling (the identification's premise), a millimetre or so
            EXPECT_GT(constraint->particle_depth_m, 0.5e-3);
            EXPECT_NEAR(constraint->particle_depth_m, force->particle_depth_m, 0.25 * force->particle_depth_m);
            EXPECT_GT(constraint->mean_hold_force_N, 0.1);
        }
    const PaperVerdict v = judge({}, t);
    EXPECT_TRUE(v.test1_force_grows && v.test2_force_grows && v.test1_constraint_steady && v.test2_constraint_steady);
}

// The search's first configuration: a 20 g grip held at 30 N/m with almost no damping
// (zeta 0.05), physics at 50 Hz. Such a hand cannot hold either coupling still: both
// chatter at the softest press, so it fails the rule that the constraint stays steady.
TEST(PaperSearch, AnAlmostUndampedLightHandMakesBothCouplingsChatter) {
    const std::vector<HandConfig> grid = search_grid();
    EXPECT_EQ(grid.size(), 216u);
    const HandConfig& c = grid.front();
    ASSERT_DOUBLE_EQ(c.dt_s, 0.02);
    ASSERT_DOUBLE_EQ(c.hand.damping_ratio, 0.05);
    const SearchOutcome o = evaluate_hand_config(find_haptic_scene("paper-box"), c);
    EXPECT_EQ(o.force_state.back(), PressState::Chatter);
    EXPECT_EQ(o.constraint_state.back(), PressState::Chatter);
    EXPECT_FALSE(o.constraint_steady);
    EXPECT_FALSE(o.passes());
}

}  // namespace
}  // namespace oph::haptics
