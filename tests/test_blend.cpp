// Blending the surface (method.md section 2).
#include <gtest/gtest.h>

#include "tests/support/test_support.hpp"

namespace oph {
namespace {

TEST(Blend, RestStateReproducesTheRestMesh) {
    test::Sim sim(test::plain_object("bunny"));
    blend(sim.model, sim.state, sim.surface);
    for (int v = 0; v < sim.model.num_vertices(); ++v) {
        EXPECT_LT((sim.surface.positions_m[v] - sim.model.rest_surface.positions[v]).norm(), 1e-15);
        EXPECT_LT((sim.surface.normals[v] - sim.model.rest_surface.normals[v]).norm(), 1e-12);
    }
}

TEST(Blend, FollowsEachParticlesRotationAroundItsCentre) {
    // one particle turned by 90 degrees: a vertex bound only to it turns about it
    ObjectDesc d = test::plain_object("paper-box");
    d.placement.skin_influences = 1;
    test::Sim sim(d);
    const Quat turn(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitY()));
    sim.state.orientation[0] = turn * sim.state.orientation[0];
    sim.state.position_m[0] += Vec3(0.001, 0.0, 0.0);
    blend(sim.model, sim.state, sim.surface);
    int bound = 0;
    for (int v = 0; v < sim.model.num_vertices(); ++v) {
        if (sim.model.skin_particle[sim.model.skin_offsets[v]] != 0) continue;
        ++bound;
        const Vec3 expect = sim.state.position_m[0] +
                            turn * (sim.model.rest_surface.positions[v] - sim.model.rest_position_m[0]);
        EXPECT_LT((sim.surface.positions_m[v] - expect).norm(), 1e-15);
    }
    EXPECT_GT(bound, 0);
}

TEST(Blend, AllocatesNothingAfterSizing) {
    test::Sim sim(test::plain_object("bunny"));
    const Vec3* p = sim.surface.positions_m.data();
    const Vec3* n = sim.surface.normals.data();
    test::squash_y(sim.model, sim.state, 0.8);
    blend(sim.model, sim.state, sim.surface);
    EXPECT_EQ(p, sim.surface.positions_m.data());
    EXPECT_EQ(n, sim.surface.normals.data());
}

}  // namespace
}  // namespace oph
