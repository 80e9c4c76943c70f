// The haptic constraint (P1-P19) and its XPBD form against analytic cases.
#include <gtest/gtest.h>

#include "haptics/coupling/haptic_constraint.hpp"
#include "tests/support/test_support.hpp"

namespace oph::haptics {
namespace {

// A one-particle box: the contact at the particle's own vertex has no lever arm. (Not
// mirrored: the one symmetric place for a lone particle is on the box's axis, inside it.)
ObjectDesc one_particle_desc() {
    ObjectDesc d = test::plain_object("paper-box");
    d.placement.particles = 1;
    d.placement.mirror_axes = 0;
    return d;
}

test::Sim one_particle() {
    const ObjectDesc d = one_particle_desc();
    return test::Sim(d);
}

// Finds a rest triangle and corner whose vertex coincides with particle 0.
std::pair<int, Vec3> triangle_at_particle(const Model& m, int p) {
    for (int t = 0; t < static_cast<int>(m.rest_surface.triangles.size()); ++t)
        for (int c = 0; c < 3; ++c)
            if ((m.rest_surface.positions[m.rest_surface.triangles[t][c]] - m.rest_position_m[p]).norm() < 1e-12) {
                Vec3 bary = Vec3::Zero();
                bary[c] = 1.0;
                return {t, bary};
            }
    return {-1, Vec3::Zero()};
}

TEST(HapticConstraint, SingleVertexReproducesP1) {
    test::Sim sim = one_particle();
    const auto [tri, bary] = triangle_at_particle(sim.model, 0);
    ASSERT_GE(tri, 0);
    CouplingConstraint c;
    c.active = true;
    c.binding = bind_contact(sim.model, tri, bary);
    ASSERT_EQ(c.binding.count, 1);
    EXPECT_NEAR(c.binding.offset_body_m[0].norm(), 0.0, 1e-15);
    c.proxy_offset_m = Vec3(0, 0.001, 0);             // proxy 1 mm above the contact
    const Vec3 p0 = sim.workspace.predicted.position_m[0];
    const Vec3 l = p0 + c.proxy_offset_m;
    c.device_m = l + Vec3(0.0003, -0.004, 0.0);        // u, inside
    c.k_c = 0.3;
    project_haptic_constraint(sim.model, sim.workspace.predicted, c, 1);  // n_s = 1: k' = k_c
    const Vec3 expected = p0 + 0.3 * (c.device_m - l);      // P1: g = p + k_c (u - l)
    EXPECT_LT((sim.workspace.predicted.position_m[0] - expected).norm(), 1e-16);
    EXPECT_LT(sim.workspace.predicted.orientation[0].angularDistance(sim.state.orientation[0]), 1e-15);
}

TEST(HapticConstraint, EachBoundParticlesContactPointMovesByItsShareAlongN) {
    test::Sim sim(test::plain_object("bunny"));
    const int tri = 100;
    const Vec3 bary(0.2, 0.5, 0.3);
    CouplingConstraint c;
    c.active = true;
    c.binding = bind_contact(sim.model, tri, bary);
    ASSERT_GE(c.binding.count, 2);
    double total = 0.0;
    for (int k = 0; k < c.binding.count; ++k) total += c.binding.weight[k];
    EXPECT_NEAR(total, 1.0, 1e-14);
    // the bound point at rest is the rest surface point
    const auto& t = sim.model.rest_surface.triangles[tri];
    Vec3 rest = Vec3::Zero();
    for (int i = 0; i < 3; ++i) rest += bary[i] * sim.model.rest_surface.positions[t[i]];
    EXPECT_LT((bound_point(c.binding, sim.workspace.predicted) - rest).norm(), 1e-15);

    const Vec3 normal = (sim.model.rest_surface.positions[t[1]] - sim.model.rest_surface.positions[t[0]])
                            .cross(sim.model.rest_surface.positions[t[2]] - sim.model.rest_surface.positions[t[0]])
                            .normalized();
    c.proxy_offset_m = 0.001 * normal;
    c.device_m = rest + c.proxy_offset_m - 0.003 * normal + 0.001 * normal.unitOrthogonal();
    c.k_c = 0.5;
    const int n_s = 4;
    const double k = 1.0 - std::pow(0.5, 1.0 / n_s);
    const Vec3 l = rest + c.proxy_offset_m;
    const double d = (c.device_m - l).norm();
    const Vec3 n = (c.device_m - l) / d;
    const Predicted before = sim.workspace.predicted;
    project_haptic_constraint(sim.model, sim.workspace.predicted, c, n_s);
    for (int j = 0; j < c.binding.count; ++j) {
        const int p = c.binding.particle[j];
        const Vec3 r = before.orientation[p] * c.binding.offset_body_m[j];  // lever arm
        const Vec3 dx = sim.workspace.predicted.position_m[p] - before.position_m[p];
        const Quat dq = sim.workspace.predicted.orientation[p] * before.orientation[p].conjugate();
        const Vec3 a = quat_log_short(dq);
        // small-motion contact displacement t + a × r equals k w_p d along n ...
        const Vec3 moved = dx + a.cross(r);
        EXPECT_NEAR(moved.dot(n), k * c.binding.weight[j] * d, 1e-9 * d) << "particle " << p;
        // ... and the split follows P16/P17 with the ellipsoid's inertia
        const double m = sim.model.mass_kg[p];
        const Mat3 R = before.orientation[p].toRotationMatrix();
        const Mat3 I = R * sim.model.body_inertia_kgm2[p].asDiagonal() * R.transpose();
        const Vec3 rxn = r.cross(n);
        const double m_eff = 1.0 / (1.0 / m + rxn.dot(I.inverse() * rxn));
        EXPECT_LT((dx - k * c.binding.weight[j] * d * m_eff / m * n).norm(), 1e-12 * d);
        EXPECT_LT((a - k * c.binding.weight[j] * d * m_eff * (I.inverse() * rxn)).norm(), 1e-9 * d / r.norm());
        EXPECT_GT(r.norm(), 1e-4) << "the test needs a real lever arm";
    }
}

TEST(HapticConstraint, NoPushWhenTheDeviceIsOutside) {
    test::Sim sim = one_particle();
    const auto [tri, bary] = triangle_at_particle(sim.model, 0);
    CouplingConstraint c;
    c.active = true;
    c.binding = bind_contact(sim.model, tri, bary);
    c.proxy_offset_m = Vec3(0, 0.001, 0);
    c.device_m = sim.workspace.predicted.position_m[0] + Vec3(0, 0.01, 0);  // above the proxy
    const Vec3 p0 = sim.workspace.predicted.position_m[0];
    project_haptic_constraint(sim.model, sim.workspace.predicted, c, 1);
    EXPECT_EQ(sim.workspace.predicted.position_m[0], p0);
    c.device_m = sim.workspace.predicted.position_m[0] + c.proxy_offset_m;  // exactly at the proxy: d = 0
    project_haptic_constraint(sim.model, sim.workspace.predicted, c, 1);
    EXPECT_TRUE(sim.workspace.predicted.position_m[0].allFinite());
    EXPECT_EQ(sim.workspace.predicted.position_m[0], p0);
}

TEST(HapticConstraint, XpbdConvergesToTheSpringWithComplianceOneOverKf) {
    // one free particle, no shape matching effect on it (k = 0), pushed by XPBD: over
    // many iterations the multiplier reaches the spring solution λ = k_f h² d_final, at
    // every step h and spring k_f (the compliance is physical: 1/k_f in m/N)
    ObjectDesc d = one_particle_desc();
    d.solver.stiffness = 0.0;
    for (const double h : {0.01, 0.004, 0.001})
        for (const double k_f : {100.0, 300.0, 3000.0}) {
            test::Sim sim(d);
            const auto [tri, bary] = triangle_at_particle(sim.model, 0);
            CouplingConstraint c;
            c.kind = CouplingConstraint::Kind::Xpbd;
            c.active = true;
            c.binding = bind_contact(sim.model, tri, bary);
            c.proxy_offset_m = Vec3(0, 0.001, 0);
            c.device_m = sim.workspace.predicted.position_m[0] + c.proxy_offset_m - Vec3(0, 0.002, 0);  // 2 mm in
            c.k_f_N_per_m = k_f;
            c.dt_s = h;
            const double m = sim.model.mass_kg[0];
            for (int it = 0; it < 400; ++it) project_xpbd_coupling(sim.model, sim.workspace.predicted, c);
            // equilibrium of m Δx / h² = k_f (D - Δx): Δx = D k_f h² / (m + k_f h²)
            const double D = 0.002, kh2 = k_f * h * h;
            const double expected = D * kh2 / (m + kh2);
            SCOPED_TRACE(testing::Message() << "h " << h << " s, k_f " << k_f << " N/m");
            EXPECT_NEAR(-(sim.workspace.predicted.position_m[0].y() - sim.state.position_m[0].y()), expected,
                        1e-9 + 1e-6 * expected);
        }
}

}  // namespace
}  // namespace oph::haptics
