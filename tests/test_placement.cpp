// Particle placement, groups and skin weights (method.md sections 1-2).
#include <gtest/gtest.h>

#include <numeric>
#include <set>

#include "tests/support/test_support.hpp"

namespace oph {
namespace {

TEST(Placement, PaperBoxHasTheLatticeOf125PointsAnd25Particles) {
    const ObjectDesc d = builtin_scene("paper-box").objects.at(0);
    EXPECT_EQ(placement_candidates(d.surface, 4).size(), 125u);  // 98 surface + 27 interior
    const Model m = build_model(d);
    EXPECT_EQ(m.num_particles(), 25);
    EXPECT_EQ(m.num_groups(), 25);
    EXPECT_NEAR(std::accumulate(m.mass_kg.begin(), m.mass_kg.end(), 0.0), 0.008, 1e-15);
}

TEST(Placement, BunnyHas80Particles) {
    const Model m = build_model(builtin_scene("bunny").objects.at(0));
    EXPECT_EQ(m.num_particles(), 80);
    EXPECT_GE(m.num_vertices(), 440);
    EXPECT_LE(m.num_vertices(), 470);
}

TEST(Placement, WindingNumberSeparatesInsideFromOutside) {
    const ObjectDesc d = builtin_scene("paper-box").objects.at(0);  // 2 cm box, y in [0, 0.02]
    EXPECT_NEAR(winding_number(d.surface, Vec3(0, 0.01, 0)), 1.0, 1e-9);
    EXPECT_NEAR(winding_number(d.surface, Vec3(0.05, 0.01, 0)), 0.0, 1e-9);
    EXPECT_NEAR(winding_number(d.surface, Vec3(0.0, 0.02, 0.0025)), 0.5, 1e-6);  // on a face
}

TEST(Placement, FarthestPointSamplingIsDeterministicAndSpread) {
    const ObjectDesc d = builtin_scene("bunny").objects.at(0);
    const auto a = farthest_point_sample(d.surface.positions, 80, 5);
    const auto b = farthest_point_sample(d.surface.positions, 80, 5);
    const auto c = farthest_point_sample(d.surface.positions, 80, 6);
    EXPECT_EQ(a, b);
    EXPECT_NE(a, c);
    EXPECT_EQ(std::set<int>(a.begin(), a.end()).size(), 80u);  // no point twice
}

TEST(Placement, GroupsWeightsAndRadiiAreConsistent) {
    const Model m = build_model(builtin_scene("bunny").objects.at(0));
    const int N = m.num_particles();
    std::vector<int> count(N, 0);
    for (int g = 0; g < m.num_groups(); ++g) {
        const int begin = m.group_offsets[g], end = m.group_offsets[g + 1];
        EXPECT_GE(end - begin, 9);
        EXPECT_EQ(m.group_members[begin], m.group_center[g]);  // a group holds its own particle
        Vec3 weighted_offset = Vec3::Zero();
        for (int k = begin; k < end; ++k) {
            ++count[m.group_members[k]];
            weighted_offset += m.member_weight_kg[k] * m.member_rest_offset_m[k];
        }
        EXPECT_LT(weighted_offset.norm(), 1e-15);  // offsets are about the weighted centre
    }
    for (int i = 0; i < N; ++i) EXPECT_DOUBLE_EQ(m.inv_group_count[i], 1.0 / count[i]);
    for (int i = 0; i < N; ++i) {
        EXPECT_GT(m.mass_kg[i], 0.0);
        EXPECT_GT(m.radii_m[i].minCoeff(), 0.0);
        EXPECT_LE(m.radii_m[i].maxCoeff(), 2.0 * m.radii_m[i].minCoeff() * (1 + 1e-12));  // [r/2, r]
        EXPECT_NEAR(m.rest_orientation[i].norm(), 1.0, 1e-12);
    }
    for (int v = 0; v < m.num_vertices(); ++v) {
        double total = 0.0;
        for (int k = m.skin_offsets[v]; k < m.skin_offsets[v + 1]; ++k) {
            EXPECT_GT(m.skin_weight[k], 0.0);
            total += m.skin_weight[k];
        }
        EXPECT_NEAR(total, 1.0, 1e-12);
    }
}

TEST(Placement, BadFieldsAreNamedWithTheirValues) {
    struct Case {
        void (*edit)(ObjectDesc&);
        const char* expected;
    };
    const Case cases[] = {
        {[](ObjectDesc& d) { d.mass_kg = 0.0; }, "box: mass_kg = 0: must be"},
        {[](ObjectDesc& d) { d.mass_kg = -1.0; }, "mass_kg = -1"},
        {[](ObjectDesc& d) { d.solver.stiffness = 1.5; }, "solver.stiffness = 1.5: must be in [0, 1]"},
        {[](ObjectDesc& d) { d.solver.iterations = 0; }, "solver.iterations = 0"},
        {[](ObjectDesc& d) { d.solver.dt_s = std::nan(""); }, "solver.dt_s = nan"},
        {[](ObjectDesc& d) { d.solver.dt_s = -0.01; }, "solver.dt_s = -0.01"},
        {[](ObjectDesc& d) { d.solver.substeps = 0; }, "solver.substeps = 0"},
        {[](ObjectDesc& d) { d.placement.particles = 126; }, "placement.particles = 126: must be in [1, 125]"},
        {[](ObjectDesc& d) { d.placement.particles = 0; }, "placement.particles = 0"},
        {[](ObjectDesc& d) { d.placement.group_size = 0; }, "placement.group_size = 0"},
        {[](ObjectDesc& d) { d.effects.planes.push_back({Vec3(0, 2, 0), 0.0, 0.0}); }, "plane: normal"},
        {[](ObjectDesc& d) { d.surface.positions[3].x() = std::nan(""); }, "surface mesh"},
    };
    for (const Case& c : cases) {
        ObjectDesc d = builtin_scene("paper-box").objects.at(0);
        c.edit(d);
        try {
            build_model(d);
            ADD_FAILURE() << "no error for " << c.expected;
        } catch (const ModelError& e) {
            EXPECT_NE(std::string(e.what()).find(c.expected), std::string::npos) << e.what();
        }
    }
}

// A mesh whose every vertex stands twice (two coincident copies of the box): asking for
// more particles than distinct points would place two on one spot, one of them owning no
// point, of mass 0 and radius 0. It is refused, naming the field.
TEST(Placement, MoreParticlesThanDistinctPointsIsAnError) {
    ObjectDesc d = builtin_scene("paper-box").objects.at(0);
    const int n = static_cast<int>(d.surface.positions.size());
    const std::vector<Vec3> copy = d.surface.positions;
    const auto triangles = d.surface.triangles;
    for (const Vec3& p : copy) d.surface.positions.push_back(p);
    for (auto t : triangles) {
        for (int k = 0; k < 3; ++k) t[k] += n;
        d.surface.triangles.push_back(t);
    }
    compute_vertex_normals(d.surface);
    d.placement.particles = 150;  // 125 distinct points (98 surface + 27 interior)
    try {
        build_model(d);
        FAIL() << "built a model with more particles than distinct points";
    } catch (const ModelError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("placement.particles = 150"), std::string::npos) << m;
        EXPECT_NE(m.find("zero mass or radius"), std::string::npos) << m;
    }
    d.placement.particles = 100;  // fewer than the distinct points: fine, every mass > 0
    const Model m = build_model(d);
    for (int i = 0; i < m.num_particles(); ++i) EXPECT_GT(m.mass_kg[i], 0.0) << i;
}

TEST(Placement, FixedRegionAnchorsTheBottomLayer) {
    const Model m = build_model(builtin_scene("paper-box").objects.at(0));
    ASSERT_FALSE(m.effects.anchors.empty());
    for (const Anchor& a : m.effects.anchors) EXPECT_LT(m.rest_position_m[a.particle].y(), 1e-4);
}

}  // namespace
}  // namespace oph
