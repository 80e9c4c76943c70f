// The identification of method.md section 6 rests on static equilibria of a held press
// (haptics::equilibrium_press). These tests pin what makes those depths meaningful: the
// fixed point does not depend on the relaxation used to reach it, the force-based coupling
// meets the box with the PBD stiffness m k / ((1 - k) dt^2) (linear in the mass), and the
// paper's three (k_f, k_c) pairs are consistent with one linear object.
#include <gtest/gtest.h>

#include <cmath>

#include "app/experiment/paper_experiment.hpp"

namespace oph::haptics {
namespace {

PressSpec spec(CouplingDesc::Kind kind, double k_f, double k_c) {
    PressSpec s;
    s.coupling = kind;
    s.k_f_N_per_m = k_f;
    s.k_c = k_c;
    return s;
}

Equilibrium settle(const HapticScene& scene, const PressSpec& s, double relaxation) {
    EquilibriumSettings es;
    es.relaxation = relaxation;
    return equilibrium_press(scene, s, es);
}

TEST(Identification, EquilibriumDoesNotDependOnRelaxation) {
    const HapticScene box = find_haptic_scene("paper-box");
    const PressSpec f = spec(CouplingDesc::Kind::ForceBased, 300.0, 0.0);
    const Equilibrium f1 = settle(box, f, 0.02), f2 = settle(box, f, 0.05);
    ASSERT_TRUE(f1.converged && f2.converged);
    EXPECT_NEAR(f1.depth_m, f2.depth_m, 2e-6);
    EXPECT_LT(f2.iterations, f1.iterations) << "a larger step must get there sooner";

    const PressSpec c = spec(CouplingDesc::Kind::HapticConstraint, 300.0, 0.225);
    const Equilibrium c1 = settle(box, c, 0.02), c2 = settle(box, c, 1.0);
    ASSERT_TRUE(c1.converged && c2.converged);
    EXPECT_NEAR(c1.depth_m, c2.depth_m, 2e-6);
    // a real press: millimetres deep, a force of the order k_f x (gap)
    EXPECT_GT(c1.depth_m, 1e-3);
    EXPECT_GT(c1.force_N, 0.1);
}

TEST(Identification, ForceBasedMeetsTheBoxWithPbdStiffnessLinearInMass) {
    // PBD under a constant force F: x = (1 - k) F dt^2 / (m k), so K = F / x scales with the
    // mass the force-based prediction uses: the coupling's mass scale s, or the box's mass.
    // At s = 25 and 100 (K ~ 55 and 220 N/m against k_f = 300 N/m) the depth is well
    // conditioned; the real 8 g box (K ~ 2 N/m) is pressed almost to the device's depth.
    HapticScene box = find_haptic_scene("paper-box");
    const PressSpec f = spec(CouplingDesc::Kind::ForceBased, 300.0, 0.0);
    const auto stiffness_at = [&](const HapticScene& scene) {
        const Equilibrium e = settle(scene, f, 0.02);
        EXPECT_TRUE(e.converged);
        return e.force_N / e.depth_m;
    };
    const double k_real = stiffness_at(box);
    box.coupling.force_mass_scale = 25.0;
    const double k_25 = stiffness_at(box);
    box.coupling.force_mass_scale = 100.0;
    const double k_100 = stiffness_at(box);
    EXPECT_NEAR(k_100 / k_25, 4.0, 0.2);
    EXPECT_NEAR(k_25 / k_real, 25.0, 2.5);
    // four times the box's mass at s = 25 is the same static object as s = 100
    box.coupling.force_mass_scale = 25.0;
    for (ObjectDesc& o : box.objects) o.mass_kg *= 4.0;
    EXPECT_NEAR(stiffness_at(box) / k_100, 1.0, 0.02);
    // m k_eff / ((1 - k_eff) dt^2) with k_eff <= k = 0.5, dt = 0.01 s and m the pressed
    // particle's 0.58 g: between a tenth of and all of m k / ((1 - k) dt^2) = 5.8 N/m
    EXPECT_GT(k_real, 0.1 * 0.576e-3 * 1e4);
    EXPECT_LT(k_real, 0.576e-3 * 1e4);
}

TEST(Identification, LightBoxNeedsTheFullConstraint) {
    const HapticScene box = find_haptic_scene("paper-box");
    const Identification id = identify_k_c(box, 300.0, 0.225, PressSpec{});
    // k_f = 300 N/m against K of a few N/m: the box is pressed as deep as the constraint
    // goes at k_c = 1, so k_c = 1 (saturated) or within 1 % of it; never the paper's 0.225
    EXPECT_GT(id.depth_force_m, 0.999 * id.depth_constraint_full_m);
    EXPECT_GE(id.k_c, 0.99);
    EXPECT_LE(id.k_c, 1.0);
    EXPECT_TRUE(id.saturated || std::abs(id.depth_constraint_m - id.depth_force_m) <= 0.01 * id.depth_force_m);
    // a stiffer spring presses deeper (or as deep)
    const Identification soft = identify_k_c(box, 100.0, 0.075, PressSpec{});
    EXPECT_LE(soft.depth_force_m, id.depth_force_m + 1e-7);
    // at k_f = 100 N/m, h_f lies below h_c(1): h_c is continuous in k_c' from 0 up to h_c(1),
    // so some k_c' reaches h_f, and the bisection must find it. It lies beyond k_c = 0.99
    // (k_c' > 0.37), where a bisection on k_c itself stalls short.
    ASSERT_FALSE(soft.saturated);
    EXPECT_LT(soft.depth_force_m, soft.depth_constraint_full_m);
    EXPECT_NEAR(soft.depth_constraint_m, soft.depth_force_m, 1e-3 * soft.depth_force_m);
    const int n_s = box.objects.front().solver.iterations;
    EXPECT_NEAR(soft.k_c_per_iteration, 1.0 - std::pow(1.0 - soft.k_c, 1.0 / n_s), 1e-6);
    EXPECT_GT(soft.k_c_per_iteration, 0.37);
    EXPECT_LT(soft.k_c_per_iteration, 1.0);
}

// The matched path, bisection arms both ways: with the box made as heavy as the paper's
// pair (k_f = 300 N/m, k_c = 0.225) implies, the force-based coupling meets the stiffness
// K_paper = k_f (h_c(1) / h_c(0.225) - 1), which the PBD box presents linearly in mass
// (above), so the identification must land on the paper's k_c. The constraint's depth
// does not depend on the mass at all (a positional push), so the prediction is clean.
TEST(Identification, HeavyBoxIdentifiesThePapersKc) {
    HapticScene box = find_haptic_scene("paper-box");
    const Equilibrium light = equilibrium_press(box, spec(CouplingDesc::Kind::ForceBased, 300.0, 0.0));
    const Equilibrium paper = equilibrium_press(box, spec(CouplingDesc::Kind::HapticConstraint, 300.0, 0.225));
    const Equilibrium full = equilibrium_press(box, spec(CouplingDesc::Kind::HapticConstraint, 300.0, 1.0));
    ASSERT_TRUE(light.converged && paper.converged);
    const double K_light = light.force_N / light.depth_m;
    const double K_paper = 300.0 * (full.depth_m / paper.depth_m - 1.0);
    ASSERT_GT(K_paper / K_light, 50.0) << "the paper's pair implies a much heavier box";
    for (ObjectDesc& o : box.objects) o.mass_kg *= K_paper / K_light;
    const Identification id = identify_k_c(box, 300.0, 0.225, PressSpec{});
    EXPECT_FALSE(id.saturated);
    EXPECT_TRUE(id.converged);
    EXPECT_TRUE(id.matched);
    EXPECT_NEAR(id.depth_constraint_m, id.depth_force_m, kIdentificationMatchTolerance * id.depth_force_m);
    EXPECT_NEAR(id.k_c, 0.225, 0.1 * 0.225);
    EXPECT_NEAR(id.k_c_per_iteration, 1.0 - std::pow(1.0 - id.k_c, 1.0 / box.objects.front().solver.iterations), 1e-12);
    EXPECT_EQ(identification_note(id), "matched");
}

// The note says each thing only when it is true. The old report printed "k_c -> 1: h_c does
// not settle above k_c = 0.99" whenever anything had not converged, also for a k_c of 0.3.
TEST(IdentificationNote, SaysOnlyWhatIsTrue) {
    Identification id;
    id.k_f_N_per_m = 100.0;
    id.k_c = 0.3;
    id.depth_force_m = 3.0e-3;
    id.depth_constraint_m = 3.01e-3;
    id.force_converged = id.full_converged = id.constraint_converged = id.converged = true;
    id.matched = true;
    EXPECT_EQ(identification_note(id), "matched");

    // the same match, the force-based equilibrium still moving: no "matched", no "k_c -> 1",
    // no "saturated"; what did not settle, by how much
    Identification unsettled = id;
    unsettled.force_converged = unsettled.converged = unsettled.matched = false;
    unsettled.force_spread_m = 0.25e-6;
    EXPECT_EQ(identification_note(unsettled), "h_c = h_f within 1 %; not converged: h_f still moves by 0.25 um");

    Identification off = id;
    off.depth_constraint_m = 2.9e-3;
    off.matched = false;
    EXPECT_EQ(identification_note(off), "not matched: h_c - h_f = -0.100 mm");

    Identification saturated = id;
    saturated.saturated = true;
    saturated.matched = false;
    saturated.k_c = 1.0;
    EXPECT_EQ(identification_note(saturated), "saturated at k_c = 1: h_f >= h_c(1)");
    saturated.full_converged = saturated.constraint_converged = saturated.converged = false;
    saturated.full_spread_m = saturated.constraint_spread_m = 0.1e-6;
    EXPECT_EQ(identification_note(saturated), "saturated at k_c = 1: h_f >= h_c(1); not converged: h_c(1) still moves by 0.1 um");

    // h_c(1) only decides saturation: unsettled, it is no part of a non-saturated note
    Identification both = off;
    both.full_converged = false;
    both.full_spread_m = 1e-6;
    EXPECT_EQ(identification_note(both), "not matched: h_c - h_f = -0.100 mm");
    both.force_converged = both.constraint_converged = both.converged = false;
    both.force_spread_m = 2e-6;
    both.constraint_spread_m = 3e-6;
    EXPECT_EQ(identification_note(both),
              "not matched: h_c - h_f = -0.100 mm; not converged: h_f still moves by 2 um, h_c still moves by 3 um");
}

TEST(Identification, PaperPairsImplyOneLinearObject) {
    // h = h_full k_f / (k_f + K) for a linear object: the K each published pair implies must
    // agree (our constraint's depth grows with k_c as the paper's linearised k_c' predicts)
    const HapticScene box = find_haptic_scene("paper-box");
    double k_min = 1e300, k_max = 0.0;
    for (const auto& [k_f, k_c] : {std::pair{100.0, 0.075}, std::pair{200.0, 0.15}, std::pair{300.0, 0.225}}) {
        PressSpec c = spec(CouplingDesc::Kind::HapticConstraint, k_f, k_c);
        const Equilibrium e = equilibrium_press(box, c);
        c.k_c = 1.0;
        const Equilibrium full = equilibrium_press(box, c);
        ASSERT_TRUE(e.converged);
        const double K = k_f * (full.depth_m / e.depth_m - 1.0);
        k_min = std::min(k_min, K);
        k_max = std::max(k_max, K);
    }
    EXPECT_GT(k_min, 100.0);
    EXPECT_LT(k_max / k_min, 1.25) << "implied K from " << k_min << " to " << k_max << " N/m";
}

}  // namespace
}  // namespace oph::haptics
