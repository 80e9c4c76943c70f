// The live accuracy probe (app/study/accuracy_probe.hpp) and the residual it reports
// (app/study/metrics.hpp), against analytic cases: a rest shape has no residual, a uniform
// stretch has one linear in the stretch, equal settings give no error at all.
#include <gtest/gtest.h>

#include <cmath>

#include "app/study/accuracy_probe.hpp"
#include "app/study/metrics.hpp"
#include "engine/world.hpp"

namespace oph {
namespace {

World box_world() {
    Scene s = builtin_scene("paper-box");
    return make_world(s, true);
}

// Every particle moved to c + f (x̄ - c) (a uniform stretch about the rest centroid),
// orientations at rest, at rest (zero velocities).
State stretched(const Model& m, double f) {
    State s = make_rest_state(m);
    Vec3 c = Vec3::Zero();
    for (const Vec3& x : m.rest_position_m) c += x;
    c /= m.num_particles();
    for (int i = 0; i < m.num_particles(); ++i) s.position_m[i] = c + f * (m.rest_position_m[i] - c);
    return s;
}

TEST(StudyResidual, ZeroAtRestAndUnderRigidMotion) {
    const World w = box_world();
    const Model& m = w.objects[0].model;
    EXPECT_LT(study::shape_matching_residual(m, make_rest_state(m)), 1e-15);  // 2 cm box: round-off
    State s = make_rest_state(m);
    const Quat q(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()));
    for (int i = 0; i < m.num_particles(); ++i) {
        s.position_m[i] = q * m.rest_position_m[i] + Vec3(0.3, -0.1, 0.05);
        s.orientation[i] = q * m.rest_orientation[i];
    }
    reset_group_rotations(m, s);
    EXPECT_LT(study::shape_matching_residual(m, s), 1e-14);
}

TEST(StudyResidual, LinearInAUniformStretch) {
    // x = c + f (x̄ - c): every group's rotation stays identity and x_i - g_i = (f - 1) r_i,
    // so the residual is |f - 1| times a constant of the shape.
    const World w = box_world();
    const Model& m = w.objects[0].model;
    const double r1 = study::shape_matching_residual(m, stretched(m, 1.01));
    const double r2 = study::shape_matching_residual(m, stretched(m, 1.02));
    const double r4 = study::shape_matching_residual(m, stretched(m, 0.96));
    EXPECT_GT(r1, 1e-6);  // 1 % of a 2 cm box: tens of micrometres
    EXPECT_NEAR(r2 / r1, 2.0, 1e-9);
    EXPECT_NEAR(r4 / r1, 4.0, 1e-9);
}

TEST(StudyProbe, AtRestEverythingIsZero) {
    const World w = box_world();
    study::AccuracyProbe probe;
    const study::AccuracyEstimate e = probe.measure(w.objects[0]);
    EXPECT_LT(e.residual_m, 1e-12);
    EXPECT_LT(e.reference_residual_m, 1e-12);
    EXPECT_LT(e.vertex_max_mm, 1e-9);
    EXPECT_EQ(e.force_err_N, 0.0);
    EXPECT_FALSE(e.in_contact);
    EXPECT_GT(e.step_time_us, 0.0);
    EXPECT_GT(e.reference_step_time_us, e.step_time_us);  // 16 x 64 against 1 x 10 projections
}

TEST(StudyProbe, ResidualGrowsWithDeformationAndTheReferenceRecoversFurther) {
    World w = box_world();
    const Model& m = w.objects[0].model;
    study::AccuracyProbe probe;
    SolverSettings live = m.solver;
    live.iterations = 1;
    double previous = 0.0;
    for (double f : {1.01, 1.03, 1.1}) {
        const study::AccuracyEstimate e = probe.measure(m, stretched(m, f), live);
        EXPECT_GT(e.residual_m, previous) << "stretch " << f;
        // 16 substeps of 64 iterations pull the stretched box much closer to its shape
        EXPECT_LT(e.reference_residual_m, 0.5 * e.residual_m) << "stretch " << f;
        EXPECT_GT(e.vertex_rms_mm, 0.0);
        previous = e.residual_m;
    }
}

// A contact on the box's top face: the device 2 mm below the proxy.
study::ProbeContact top_contact(const Model& m, CouplingDesc::Kind kind) {
    study::ProbeContact c;
    c.coupling.kind = kind;
    int best = 0;
    double best_y = -1e300;
    for (int t = 0; t < static_cast<int>(m.rest_surface.triangles.size()); ++t) {
        const auto& tri = m.rest_surface.triangles[t];
        const Vec3 centre = (m.rest_surface.positions[tri[0]] + m.rest_surface.positions[tri[1]] +
                             m.rest_surface.positions[tri[2]]) / 3.0;
        if (centre.y() > best_y + 1e-9) {
            best_y = centre.y();
            best = t;
        }
    }
    const auto& tri = m.rest_surface.triangles[best];
    c.contact.contact = true;
    c.contact.triangle = best;
    c.contact.barycentric = Vec3::Constant(1.0 / 3.0);
    c.contact.point_m = (m.rest_surface.positions[tri[0]] + m.rest_surface.positions[tri[1]] +
                         m.rest_surface.positions[tri[2]]) / 3.0;
    c.contact.proxy_m = c.contact.point_m + Vec3(0.0, c.coupling.proxy_radius_m, 0.0);
    c.contact.device_m = c.contact.proxy_m - Vec3(0.0, 0.002, 0.0);
    c.contact.force_N = c.coupling.k_f_N_per_m * (c.contact.proxy_m - c.contact.device_m);
    return c;
}

TEST(StudyProbe, ForceErrorInContactAndNoneAtTheReferenceSettings) {
    const World w = box_world();
    const Model& m = w.objects[0].model;
    const State rest = make_rest_state(m);
    for (auto kind : {CouplingDesc::Kind::HapticConstraint, CouplingDesc::Kind::Xpbd, CouplingDesc::Kind::ForceBased}) {
        const study::ProbeContact c = top_contact(m, kind);
        study::AccuracyProbe probe;
        SolverSettings live = m.solver;
        live.iterations = 1;
        const study::AccuracyEstimate e = probe.measure(m, rest, live, c);
        EXPECT_TRUE(e.in_contact);
        // the push moves the top down, so the proxy follows and the force drops below its
        // 0.6 N start (k_f 300 N/m x 2 mm); n_s = 1 and the reference move it differently
        EXPECT_LT(e.force_N.y(), 0.6 + 1e-12) << to_string(kind);
        EXPECT_GT(e.force_err_N, 1e-6) << to_string(kind);
        EXPECT_GT(e.residual_m, 0.0) << to_string(kind);
        // live settings equal to the reference: the same deterministic step, no error
        study::ProbeSettings ps;
        ps.reference_iterations = live.iterations;
        ps.reference_substeps = live.substeps;
        study::AccuracyProbe same(ps);
        const study::AccuracyEstimate z = same.measure(m, rest, live, c);
        EXPECT_EQ(z.force_err_N, 0.0) << to_string(kind);
        EXPECT_EQ(z.vertex_max_mm, 0.0) << to_string(kind);
        EXPECT_EQ(z.residual_m, z.reference_residual_m) << to_string(kind);
    }
}

TEST(StudyProbe, BadInputIsNamed) {
    study::ProbeSettings bad;
    bad.reference_substeps = 0;
    EXPECT_THROW({ study::AccuracyProbe p(bad); }, std::invalid_argument);
    const World w = box_world();
    study::AccuracyProbe probe;
    SolverSettings live = w.objects[0].model.solver;
    live.iterations = 0;
    try {
        probe.measure(w.objects[0].model, w.objects[0].state, live);
        FAIL() << "no throw";
    } catch (const ModelError& e) {
        EXPECT_NE(std::string(e.what()).find("iterations"), std::string::npos) << e.what();
    }
    study::ProbeContact c = top_contact(w.objects[0].model, CouplingDesc::Kind::HapticConstraint);
    c.contact.triangle = 100000;
    EXPECT_THROW(probe.measure(w.objects[0], c), std::invalid_argument);
}

}  // namespace
}  // namespace oph
