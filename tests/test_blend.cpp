// Blending the surface (method.md section 2).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "engine/group_kernel.hpp"
#include "engine/world.hpp"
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

// Without normals the blend leaves them as they were and says so; the positions are the
// same bits; with normals again they are those of the blended triangles (area-weighted).
TEST(Blend, NormalsOnlyWhenAskedAndMarkedWhenNot) {
    test::Sim sim(test::plain_object("bunny"));
    for (int i = 0; i < sim.model.num_particles(); ++i) sim.state.position_m[i].y() *= 0.7;  // squashed
    Surface with = make_surface(sim.model), without = make_surface(sim.model);
    blend(sim.model, sim.state, with);
    blend(sim.model, sim.state, without, false);
    EXPECT_TRUE(with.normals_current);
    EXPECT_FALSE(without.normals_current);
    EXPECT_EQ(without.positions_m, with.positions_m);
    EXPECT_EQ(without.normals, sim.model.rest_surface.normals) << "left as they were";
    std::vector<Vec3> want;
    compute_vertex_normals(with.positions_m, sim.model.rest_surface.triangles, want);
    EXPECT_EQ(with.normals, want);
    EXPECT_NE(with.normals, sim.model.rest_surface.normals) << "the squash turned them";
    blend(sim.model, sim.state, without, true);
    EXPECT_TRUE(without.normals_current);
    EXPECT_EQ(without.normals, want);
}

// blend_world: a world that draws no normals skips them; asked for them later, an object
// asleep since (nothing moved) is blended again, so its normals are never stale when read.
TEST(Blend, WorldBlendsNormalsOnlyWhenNeededAndCatchesUpWhenAsked) {
    World w = make_world(find_scene("bunny"), true);
    WorldObject& o = w.objects.at(0);
    for (Vec3& p : o.state.position_m) p.y() *= 0.7;
    o.surface_stale = true;
    w.needs_normals = false;
    EXPECT_EQ(blend_world(w), 1);
    EXPECT_FALSE(o.surface.normals_current);
    EXPECT_EQ(blend_world(w), 0) << "nothing moved, nothing asked";
    w.needs_normals = true;
    EXPECT_EQ(blend_world(w), 1) << "normals asked and not there: blended again";
    EXPECT_TRUE(o.surface.normals_current);
    std::vector<Vec3> want;
    compute_vertex_normals(o.surface.positions_m, o.model.rest_surface.triangles, want);
    EXPECT_EQ(o.surface.normals, want);
    EXPECT_EQ(blend_world(w), 0);
}

// Every SIMD path blends from the model's skin layout to the very bits of the plain loop
// v = Σ_k w_k (x_j + R_j o_k), each row of R_j o_k summed left to right, written out here;
// and within 1e-15 m of Eigen's own product (whose order of terms differs by row): random
// orientations and displacements, full and padded batches (bunny: 458 vertices, 8-lane
// batches with a short last one; paper-box; the full bunny with 1,839).
TEST(Blend, EveryPathGivesThePlainLoopsBits) {
    for (const char* scene : {"bunny", "paper-box", "bunny-full"}) {
        test::Sim sim(test::plain_object(scene));
        std::mt19937 rng(5);
        std::uniform_real_distribution<double> u(-1.0, 1.0);
        for (int j = 0; j < sim.model.num_particles(); ++j) {
            sim.state.orientation[j] = Quat(u(rng), u(rng), u(rng), u(rng)).normalized();
            sim.state.position_m[j] += 0.003 * Vec3(u(rng), u(rng), u(rng));
        }
        const Model& m = sim.model;
        std::vector<Vec3> want(static_cast<std::size_t>(m.num_vertices()));
        for (int v = 0; v < m.num_vertices(); ++v) {
            Vec3 p = Vec3::Zero(), eigen = Vec3::Zero();
            for (int k = m.skin_offsets[v]; k < m.skin_offsets[v + 1]; ++k) {
                const int j = m.skin_particle[k];
                const Mat3 R = sim.state.orientation[j].toRotationMatrix();
                const Vec3& o = m.skin_offset_body_m[k];
                for (int i = 0; i < 3; ++i)
                    p[i] = p[i] + m.skin_weight[k] * (sim.state.position_m[j][i] +
                                                      ((R(i, 0) * o[0] + R(i, 1) * o[1]) + R(i, 2) * o[2]));
                eigen += m.skin_weight[k] * (sim.state.position_m[j] + R * o);
            }
            want[static_cast<std::size_t>(v)] = p;
            ASSERT_LT((p - eigen).norm(), 1e-15) << scene << " vertex " << v;
        }
        int paths = 0;
        for (SimdPath path : kSimdPaths) {
            if (!simd_path_supported(path)) continue;
            ++paths;
            Surface s = make_surface(m, path);
            blend(m, sim.state, s);
            for (int v = 0; v < m.num_vertices(); ++v)
                for (int d = 0; d < 3; ++d)
                    ASSERT_EQ(s.positions_m[v][d], want[v][d])
                        << scene << " path " << simd_path_name(path) << " vertex " << v << " axis " << d;
        }
        EXPECT_GE(paths, 1);
        // a model without a layout of its skin's sizes takes the plain loop, still right
        Model bare = m;
        bare.skin_layout = SkinLayout{};
        Surface s = make_surface(bare);
        blend(bare, sim.state, s);
        EXPECT_EQ(s.positions_m, want) << scene;
        // a skin edited in place and laid out again blends as its plain loop does
        Model edited = m;
        edited.skin_weight[0] *= 0.5;
        edited.skin_offset_body_m[1] *= 1.25;
        lay_out_skin(edited);
        Surface laid = make_surface(edited), plain = make_surface(edited);
        blend(edited, sim.state, laid);
        edited.skin_layout = SkinLayout{};
        blend(edited, sim.state, plain);
        EXPECT_EQ(laid.positions_m, plain.positions_m) << scene;
        EXPECT_NE(laid.positions_m, want) << scene << ": the edit moved a vertex";
    }
}

// The normals' normalisation on every path equals normalize_or_up bit for bit, the hard
// cases included: a zero sum, an infinite or NaN one, one whose square overflows (length
// inf: up), a subnormal one; and odd counts (a short last block).
TEST(Blend, EveryPathNormalizesAsTheScalarLoop) {
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> u(-2.0, 2.0);
    std::vector<Vec3> base;
    for (int i = 0; i < 37; ++i) base.emplace_back(u(rng), u(rng), u(rng));
    const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
    base.insert(base.begin() + 3, {Vec3::Zero(), Vec3(inf, 0, 0), Vec3(0, nan, 1), Vec3(1e300, 1e300, 0),
                                   Vec3(4.9e-324, 0, 0), Vec3(0, 0, -3e-160)});
    std::vector<Vec3> want = base;
    normalize_or_up(want);
    EXPECT_EQ(want[3], Vec3(0, 1, 0));
    EXPECT_EQ(want[5], Vec3(0, 1, 0));  // NaN: never spread
    EXPECT_NEAR(want[0].norm(), 1.0, 1e-15);
    for (SimdPath path : kSimdPaths) {
        if (!simd_path_supported(path)) continue;
        for (int n : {43, 8, 7, 1}) {
            std::vector<Vec3> got(base.begin(), base.begin() + n);
            group_kernel(path).normalize(n, got.data()->data());
            for (int i = 0; i < n; ++i)
                for (int d = 0; d < 3; ++d) {
                    const double g = got[i][d], w = want[i][d];
                    ASSERT_TRUE(g == w && std::signbit(g) == std::signbit(w))
                        << simd_path_name(path) << " n " << n << " vector " << i << " axis " << d << ": " << g << " vs " << w;
                }
        }
    }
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
