// Issue 13's sensitivity study and the knobs behind it: the force-based coupling's mass
// scale s, the single-particle model of method.md 6.1 that predicts the identified k_c,
// the loop gain that says where the scripted force-based press diverges, and the honest
// labels of a press (a diverged run quotes no p2p force).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "app/experiment/paper_sensitivity.hpp"
#include "haptics/proxy/contact_binding.hpp"

namespace oph::haptics {
namespace {

HapticScene box_at(double mass_scale, double dt_s) { return sensitivity_scene(find_haptic_scene("paper-box"), mass_scale, dt_s); }

// The model's k_c from the K the force-based coupling meets, within 15 % of the bisection's
// wherever the identification is not saturated. The rows are chosen unsaturated (asserted):
// a haptic constraint that pushes nothing never reaches h_f and saturates every row.
TEST(SensitivityModel, PredictsTheIdentifiedKcWithin15Percent) {
    const HapticScene base = find_haptic_scene("paper-box");
    // (three of the study's unsaturated rows, for time: each is three identifications; the
    // comparison is on the per-iteration k_c', which stays informative where k_c nears 1)
    for (const auto& [s, dt] : {std::pair{25.0, 0.01}, std::pair{190.0, 0.01}, std::pair{3.0, 0.001}}) {
        const SensitivityRow row = sensitivity_row(base, s, dt, PressSpec{});
        for (const Identification& id : row.ids) {
            SCOPED_TRACE("s " + std::to_string(s) + ", dt " + std::to_string(dt) + ", k_f " + std::to_string(id.k_f_N_per_m));
            ASSERT_FALSE(id.saturated);
            EXPECT_NEAR(id.depth_constraint_m, id.depth_force_m, kIdentificationMatchTolerance * id.depth_force_m)
                << identification_note(id);
            const int n_s = base.objects.front().solver.iterations;
            const double predicted_per_iteration = 1.0 - std::pow(1.0 - id.k_c_predicted, 1.0 / n_s);
            EXPECT_NEAR(predicted_per_iteration, id.k_c_per_iteration, 0.15 * id.k_c_per_iteration);
            EXPECT_NEAR(id.k_c_predicted, id.k_c, 0.15 * id.k_c);
            EXPECT_GT(id.k_c, 0.0);
        }
        // the proportional law of the paper: k_c' / (1 - k_c') ~ k_f, so k_c grows with k_f
        EXPECT_LT(row.ids[0].k_c, row.ids[1].k_c);
        EXPECT_LT(row.ids[1].k_c, row.ids[2].k_c);
    }
}

TEST(SensitivityModel, EffectiveStiffnessInvertsThePbdStiffness) {
    // K = k m / ((1 - k) dt^2): k = 0.5, m = 1 g, dt = 10 ms gives 10 N/m, and back
    EXPECT_NEAR(effective_stiffness(10.0, 1e-3, 0.01), 0.5, 1e-12);
    // one particle of k = 0.5, n_s = 10, asked for the k_c that matches k_f = K: b / (1 - b)
    // = a = 1 - 0.5^0.1 = 0.066967, b = 0.062764, k_c = 1 - (1 - b)^10 = 0.477014 (by hand)
    EXPECT_NEAR(predicted_k_c(10.0, 10.0, 0.5, 10), 0.4770140, 1e-6);
    // a spring ten times the object's: b / (1 - b) = 10 a, b = 0.401079, k_c = 0.994061
    EXPECT_NEAR(predicted_k_c(100.0, 10.0, 0.5, 10), 0.9940613, 1e-6);
    EXPECT_TRUE(std::isnan(predicted_k_c(10.0, 0.0, 0.5, 10)));
    EXPECT_TRUE(std::isnan(effective_stiffness(-1.0, 1e-3, 0.01)));
}

// K met by the force-based coupling is linear in s (and 1/dt^2): the static PBD stiffness.
TEST(Sensitivity, StaticStiffnessScalesWithMassOverDtSquared) {
    PressSpec f;
    f.coupling = CouplingDesc::Kind::ForceBased;
    f.k_f_N_per_m = 300.0;
    const auto K = [&](double s, double dt) {
        const Equilibrium e = equilibrium_press(box_at(s, dt), f);
        EXPECT_TRUE(e.converged);
        return e.force_N / e.depth_m;
    };
    const double k25 = K(25.0, 0.01);
    EXPECT_NEAR(K(190.0, 0.01) / k25, 190.0 / 25.0, 0.05 * 190.0 / 25.0);
    // 25 at 10 ms is 0.25 at 1 ms: (dt ratio)^2 = 100
    EXPECT_NEAR(K(0.25, 0.001) / k25, 1.0, 0.05);
}

TEST(Sensitivity, ForceMassScaleDividesTheForceOnTheBoundParticles) {
    HapticScene scene = find_haptic_scene("paper-box");
    const World world = make_haptic_world(scene, true);
    const Model& model = world.objects.front().model;
    ContactMessage m;
    m.contact = true;
    m.triangle = 0;
    m.barycentric = Vec3(0.2, 0.3, 0.5);
    m.force_N = Vec3(0.0, 2.0, 0.0);
    CouplingDesc desc;
    desc.kind = CouplingDesc::Kind::ForceBased;
    for (double s : {1.0, 8.0}) {
        desc.force_mass_scale = s;
        auto coupling = make_force_based_coupling(model);
        StepInput in;
        coupling->prepare(model, desc, m, in);
        ASSERT_EQ(in.external_force_N.size(), static_cast<std::size_t>(model.num_particles()));
        const ContactBinding b = bind_contact(model, m.triangle, m.barycentric);
        Vec3 total = Vec3::Zero();
        for (const Vec3& f : in.external_force_N) total += f;
        // the reaction -F, shared by the binding's weights (summing to 1), divided by s
        EXPECT_LT((total + m.force_N / s).norm(), 1e-12) << "s = " << s;
        for (int k = 0; k < b.count; ++k)
            EXPECT_LT((in.external_force_N[static_cast<std::size_t>(b.particle[k])] + b.weight[k] * m.force_N / s).norm(), 1e-12);
    }
}

// Beyond the linear divergence gain the scripted force-based press leaves the frame: it is
// labelled diverged and quotes no p2p force; far below it, it is stable.
TEST(Sensitivity, LoopGainSaysWhereTheScriptedForcePressDiverges) {
    const HapticScene light = box_at(1.0, 0.01), heavy = box_at(190.0, 0.01);
    const World world = make_haptic_world(light, true);
    const WorldObject& o = world.objects.front();
    const Vec3 top = top_of(o.model);
    const double g_light = loop_gain(300.0, 0.01, force_effective_mass_kg(o, top, 1.0));
    const double g_heavy = loop_gain(300.0, 0.01, force_effective_mass_kg(o, top, 190.0));
    // the pressed point's binding: 0.985 on a 0.576 g particle, so m_eff ~ 0.59 g
    EXPECT_NEAR(force_effective_mass_kg(o, top, 1.0), 0.59e-3, 0.03e-3);
    EXPECT_GT(g_light, 2.0 * divergence_gain(0.5));
    EXPECT_LT(g_heavy, 1.0);
    EXPECT_DOUBLE_EQ(divergence_gain(0.5), 5.0);
    PressSpec f;
    f.coupling = CouplingDesc::Kind::ForceBased;
    f.k_f_N_per_m = 300.0;
    const PressRun wild = run_press(light, f), calm = run_press(heavy, f);
    EXPECT_EQ(wild.state, PressState::Diverged);
    EXPECT_TRUE(std::isnan(wild.oscillation_p2p_N()));
    EXPECT_EQ(calm.state, PressState::Stable);
    EXPECT_FALSE(calm.left_frame);
    EXPECT_LT(calm.metrics.p2p_force_N, 0.01 * calm.mean_hold_force_N);
    // the heavy box is really pressed: its particle goes down by F / K, about a millimetre
    EXPECT_GT(calm.particle_depth_m, 1e-3);
    EXPECT_LT(calm.particle_depth_m, 5e-3);
}

}  // namespace
}  // namespace oph::haptics
