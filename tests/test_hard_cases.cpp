// Hard cases stay finite and bounded (the second of the project's three demands).
#include <gtest/gtest.h>

#include "tests/support/test_support.hpp"

namespace oph {
namespace {

using test::plain_object;
using test::Sim;

// Gravity plus a ground plane just under the object's lowest ellipsoid.
ObjectDesc dropped(ObjectDesc d) {
    d.effects.accelerations.push_back({});
    const Aabb b = bounds(d.surface.positions);
    d.effects.planes.push_back({Vec3::UnitY(), b.lo.y() - 0.3 * b.diagonal(), 0.5});
    return d;
}

struct Outcome {
    bool finite = true;
    double max_excursion = 0.0;  ///< max distance outside the rest box, over size
    double min_plane_gap = 0.0;  ///< min (n.x - offset) over size; >= -small
};

Outcome run_checked(const ObjectDesc& d, double seconds) {
    Sim sim(d);
    const Aabb rest = bounds(sim.model.rest_position_m);
    const double L = sim.model.characteristic_length_m;
    const int steps = static_cast<int>(std::ceil(seconds / d.solver.dt_s));
    Outcome o;
    o.min_plane_gap = 1e300;
    for (int s = 0; s < steps; ++s) {
        step(sim.model, sim.state, sim.workspace);
        if (!all_finite(sim.state)) {
            o.finite = false;
            return o;
        }
        for (const Vec3& x : sim.state.position_m) {
            const Vec3 out = (x - rest.hi).cwiseMax(rest.lo - x).cwiseMax(0.0);
            o.max_excursion = std::max(o.max_excursion, out.norm() / L);
            for (const PlaneCollider& p : sim.model.effects.planes)
                o.min_plane_gap = std::min(o.min_plane_gap, (p.normal.dot(x) - p.offset_m) / L);
        }
    }
    blend(sim.model, sim.state, sim.surface);
    for (const Vec3& v : sim.surface.positions_m) o.finite = o.finite && v.allFinite();
    for (const Vec3& n : sim.surface.normals) o.finite = o.finite && std::abs(n.norm() - 1.0) < 1e-9;
    return o;
}

void expect_sane(const ObjectDesc& d, double seconds) {
    const Outcome o = run_checked(d, seconds);
    EXPECT_TRUE(o.finite);
    EXPECT_LT(o.max_excursion, 2.0) << "particles left the neighbourhood of the object";
    EXPECT_GT(o.min_plane_gap, -1e-9) << "a particle centre went through the ground";
}

TEST(HardCases, StiffnessZeroAndOne) {
    for (double k : {0.0, 1.0}) {
        ObjectDesc d = dropped(plain_object("bunny"));
        d.solver.stiffness = k;
        SCOPED_TRACE(k);
        expect_sane(d, 2.0);
    }
}

TEST(HardCases, OneAndFiveHundredIterations) {
    for (int n : {1, 500}) {
        ObjectDesc d = dropped(plain_object("paper-box"));
        d.solver.iterations = n;
        SCOPED_TRACE(n);
        expect_sane(d, 1.0);
    }
}

TEST(HardCases, TinyAndHugeTimeSteps) {
    for (double dt : {1e-4, 0.05}) {
        ObjectDesc d = dropped(plain_object("paper-box"));
        d.solver.dt_s = dt;
        SCOPED_TRACE(dt);
        expect_sane(d, dt < 1e-3 ? 0.2 : 3.0);
    }
}

TEST(HardCases, OneParticle) {
    ObjectDesc d = dropped(plain_object("paper-box"));
    d.placement.particles = 1;
    expect_sane(d, 1.0);
    // one particle is one rigid ellipsoid: the surface keeps its shape exactly
    d.effects = {};
    Sim sim(d);
    sim.state.angular_velocity[0] = Vec3(1.0, 2.0, 0.5);
    sim.run(100);
    blend(sim.model, sim.state, sim.surface);
    const test::RigidFit f = test::rigid_fit(sim.model.rest_surface.positions, sim.surface.positions_m,
                                             std::vector<double>(sim.model.num_vertices(), 1.0));
    EXPECT_LT(f.rms_residual, 1e-12);
}

TEST(HardCases, AllParticlesCoplanar) {
    // a flat 4 cm sheet: every candidate, hence every particle, lies in y = 0
    TriMesh sheet;
    const int n = 8;
    for (int i = 0; i <= n; ++i)
        for (int j = 0; j <= n; ++j) sheet.positions.emplace_back(0.04 * i / n, 0.0, 0.04 * j / n);
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            const int a = i * (n + 1) + j, b = a + 1, c = a + n + 1, e = c + 1;
            sheet.triangles.push_back({a, b, e});
            sheet.triangles.push_back({a, e, c});
        }
    compute_vertex_normals(sheet);
    ObjectDesc d;
    d.name = "sheet";
    d.surface = sheet;
    d.mass_kg = 0.01;
    d.placement.particles = 30;
    d.solver.stiffness = 0.8;
    d.effects.accelerations.push_back({});
    d.fixed_regions.push_back({Vec3::UnitX(), 0.006});  // a clamped edge: a cantilever
    const Outcome o = run_checked(d, 2.0);
    EXPECT_TRUE(o.finite);
    EXPECT_LT(o.max_excursion, 1.5);
}

TEST(HardCases, CrushedFlatAndReleased) {
    ObjectDesc d = plain_object("bunny");
    d.solver.stiffness = 0.5;
    Sim sim(d);
    const Vec3 c = test::center_of_mass(sim.model, sim.state.position_m);
    for (Vec3& x : sim.state.position_m) x.y() = c.y();  // every particle in one plane
    const double e0 = test::shape_error(sim.model, sim.state);
    for (int s = 0; s < 300; ++s) {
        sim.run(1);
        ASSERT_TRUE(all_finite(sim.state)) << "step " << s;
    }
    EXPECT_LT(test::shape_error(sim.model, sim.state), 0.2 * e0) << "it must re-inflate";
    EXPECT_LT(max_displacement(sim.model, sim.state), 2.0 * sim.model.characteristic_length_m);
}

TEST(HardCases, InvertedObjectIsRestored) {
    // mirror every particle through the centre plane: every group is inverted (det A < 0)
    ObjectDesc d = plain_object("paper-box");
    Sim sim(d);
    const Vec3 c = test::center_of_mass(sim.model, sim.state.position_m);
    for (Vec3& x : sim.state.position_m) x.x() = 2.0 * c.x() - x.x();
    for (int s = 0; s < 500; ++s) sim.run(1);
    ASSERT_TRUE(all_finite(sim.state));
    EXPECT_LT(test::shape_error(sim.model, sim.state), 0.05 * sim.model.characteristic_length_m);
}

}  // namespace
}  // namespace oph
