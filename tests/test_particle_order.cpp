// The particles' numbering along the Z curve (engine/particle_order.hpp): the order itself,
// the relabelling's bookkeeping, and that a relabelled model is the same object.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <numeric>
#include <random>

#include "engine/mirror.hpp"
#include "engine/particle_order.hpp"
#include "tests/support/test_support.hpp"

namespace oph {
namespace {

TEST(ParticleOrder, TheZCurveVisitsACubesCornersXFirstThenYThenZ) {
    // corner (x, y, z) of the unit cube is the Z curve's (x + 2 y + 4 z)-th; given shuffled
    std::vector<Vec3> corners;
    const int shuffled[8] = {5, 2, 7, 0, 3, 6, 1, 4};
    for (int c : shuffled) corners.emplace_back(c & 1, (c >> 1) & 1, (c >> 2) & 1);
    const std::vector<int> order = z_order(corners);
    ASSERT_EQ(order.size(), 8u);
    for (int k = 0; k < 8; ++k) EXPECT_EQ(shuffled[order[k]], k) << k;
}

TEST(ParticleOrder, TheCurveRefinesWithinACellAndEqualPointsKeepTheirIndexOrder) {
    // a flat set (z = 0: that axis adds no bit), x and y over [0, 1]. The curve's first level
    // puts (0.25, 0.2), (0.4, 0) and the repeated (0.4, 0) in the (x < 0.5, y < 0.5) cell,
    // then (0.6, 0), (0, 1), (1, 1). Within that cell the second level splits x at cell
    // 2^19: 0.25 lands in cell floor(0.25 (2^21 - 1)) = 2^19 - 1, just below the split, and
    // 0.4 above it, so (0.25, 0.2) comes first (both y below their split).
    const std::vector<Vec3> p = {Vec3(0.6, 0.0, 0.0), Vec3(0.4, 0.0, 0.0), Vec3(0.25, 0.2, 0.0), Vec3(0.4, 0.0, 0.0),
                                 Vec3(0.0, 1.0, 0.0), Vec3(1.0, 1.0, 0.0)};
    EXPECT_EQ(z_order(p), (std::vector<int>{2, 1, 3, 0, 4, 5}));
    EXPECT_TRUE(z_order({}).empty());
    EXPECT_EQ(z_order({Vec3(1, 2, 3)}), std::vector<int>{0});
}

TEST(ParticleOrder, AMirrorOrbitStaysTogetherInIndexOrder) {
    // symmetric in x = 0: orbits {0, 3} and {1, 2}; the orbit holding (-1, 0, 0) comes first
    const std::vector<Vec3> p = {Vec3(0.5, 1.0, 0.0), Vec3(1.0, 0.0, 0.0), Vec3(-1.0, 0.0, 0.0), Vec3(-0.5, 1.0, 0.0)};
    std::vector<std::vector<int>> orbits;
    ASSERT_EQ(mirror_orbits(p, kMirrorX, 1e-9, orbits), "");
    EXPECT_EQ(z_order_of_orbits(p, orbits), (std::vector<int>{1, 2, 0, 3}));
    // plain Z order would split the second orbit: (-0.5, 1) and (0.5, 1) straddle x = 0
    EXPECT_EQ(z_order(p), (std::vector<int>{2, 1, 3, 0}));
    EXPECT_THROW(z_order_of_orbits(p, {{0}, {1}}), std::invalid_argument);  // 2 orbits, 4 points
    // no partition: point 3 names 0, whose orbit does not name 3
    EXPECT_THROW(z_order_of_orbits(p, {{0}, {1, 2}, {2, 1}, {3, 0}}), std::invalid_argument);
}

std::vector<int> shuffled_indices(int n, unsigned seed) {
    std::vector<int> order(static_cast<std::size_t>(n));
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), std::mt19937(seed));
    return order;
}

std::vector<int> inverse(const std::vector<int>& order) {
    std::vector<int> inv(order.size());
    for (std::size_t k = 0; k < order.size(); ++k) inv[static_cast<std::size_t>(order[k])] = static_cast<int>(k);
    return inv;
}

TEST(ParticleOrder, RelabellingByAnOrderThenByItsInverseGivesTheSameModelBack) {
    ObjectDesc d = builtin_scene("bunny").objects.at(0);  // base held: anchors to rename too
    const Model m = build_model(d);
    ASSERT_FALSE(m.effects.anchors.empty());
    for (int g = 0; g < m.num_groups(); ++g) ASSERT_EQ(m.group_center[g], g);  // group g: particle g's
    Model r = m;
    const std::vector<int> order = shuffled_indices(m.num_particles(), 7);
    relabel_particles(r, order);
    // particle k is the old order[k], and so is group k (groups follow their centres)
    for (int k = 0; k < r.num_particles(); ++k) {
        EXPECT_EQ(r.rest_position_m[k], m.rest_position_m[order[k]]);
        EXPECT_EQ(r.group_center[k], k);
        EXPECT_EQ(r.group_mass_kg[k], m.group_mass_kg[order[k]]);
    }
    relabel_particles(r, inverse(order));
    EXPECT_EQ(r.rest_position_m, m.rest_position_m);
    EXPECT_EQ(r.mass_kg, m.mass_kg);
    EXPECT_EQ(r.radii_m, m.radii_m);
    EXPECT_EQ(r.inv_group_count, m.inv_group_count);
    EXPECT_EQ(r.group_offsets, m.group_offsets);
    EXPECT_EQ(r.group_members, m.group_members);
    EXPECT_EQ(r.member_rest_offset_m, m.member_rest_offset_m);
    EXPECT_EQ(r.group_center, m.group_center);
    EXPECT_EQ(r.skin_particle, m.skin_particle);
    ASSERT_EQ(r.effects.anchors.size(), m.effects.anchors.size());
    for (std::size_t a = 0; a < m.effects.anchors.size(); ++a)
        EXPECT_EQ(r.effects.anchors[a].particle, m.effects.anchors[a].particle);
}

TEST(ParticleOrder, ARelabelledModelDeformsAsTheSameObject) {
    // the bunny, base held, a fixed push on its top particle for 100 steps: the relabelled
    // model's particles end where the original's do (their goal sums add in another order:
    // round-off only), and its blended surface, whose vertices keep their order, too
    const Model m = build_model(builtin_scene("bunny").objects.at(0));
    Model r = m;
    const std::vector<int> order = shuffled_indices(m.num_particles(), 11);
    relabel_particles(r, order);
    const std::vector<int> new_of = inverse(order);
    State sm = make_rest_state(m), sr = make_rest_state(r);
    Workspace wm, wr;
    wm.resize_for(m);
    wr.resize_for(r);
    std::vector<Vec3> fm(static_cast<std::size_t>(m.num_particles()), Vec3::Zero()), fr = fm;
    const int top = test::top_particle(m);
    fm[top] = Vec3(0.05, -0.2, 0.0);  // N
    fr[new_of[top]] = fm[top];
    StepInput im, ir;
    im.external_force_N = fm;
    ir.external_force_N = fr;
    for (int s = 0; s < 100; ++s) {
        step(m, sm, wm, im);
        step(r, sr, wr, ir);
    }
    double moved = 0.0, differs = 0.0;
    for (int i = 0; i < m.num_particles(); ++i) {
        moved = std::max(moved, (sm.position_m[i] - m.rest_position_m[i]).norm());
        differs = std::max(differs, (sr.position_m[new_of[i]] - sm.position_m[i]).norm());
    }
    EXPECT_GT(moved, 1e-3);                           // m: the push deformed it by millimetres
    EXPECT_LT(differs, 1e-12 * m.characteristic_length_m);
    Surface um = make_surface(m), ur = make_surface(r);
    blend(m, sm, um);
    blend(r, sr, ur);
    double surface_differs = 0.0;
    for (int v = 0; v < m.num_vertices(); ++v)
        surface_differs = std::max(surface_differs, (um.positions_m[v] - ur.positions_m[v]).norm());
    EXPECT_LT(surface_differs, 1e-12 * m.characteristic_length_m);
}

/// The share of the groups' members numbered within `near` of their group's centre.
double share_near_centre(const Model& m, int near) {
    int close = 0;
    for (int g = 0; g < m.num_groups(); ++g)
        for (int k = m.group_offsets[g]; k < m.group_offsets[g + 1]; ++k)
            close += std::abs(m.group_members[k] - m.group_center[g]) <= near ? 1 : 0;
    return static_cast<double>(close) / static_cast<double>(m.group_members.size());
}

TEST(ParticleOrder, ABuiltModelNumbersEachGroupsMembersClose) {
    // the bunny-full scene's 1,000 particles: most of a group's members are numbered within 32
    // of its centre (their positions within 768 bytes of its), against 17 % in a random order
    // (the centre itself among them)
    const Model m = build_model(builtin_scene("bunny-full").objects.at(0));
    Model shuffled = m;
    relabel_particles(shuffled, shuffled_indices(m.num_particles(), 5));
    const double ordered = share_near_centre(m, 32), random = share_near_centre(shuffled, 32);
    std::printf("members within 32 of their centre: %.1f %% (shuffled: %.1f %%)\n", 100.0 * ordered, 100.0 * random);
    EXPECT_GT(ordered, 0.6);
    EXPECT_LT(random, 0.25);  // the measure tells the orders apart
}

TEST(ParticleOrder, AnOrderThatIsNoPermutationOrAnIndexThatIsNoParticleIsRefusedAndChangesNothing) {
    const Model m = build_model(builtin_scene("paper-box").objects.at(0));
    const int n = m.num_particles();
    Model r = m;
    std::vector<int> order = shuffled_indices(n, 3);
    order[1] = order[0];  // a repeat
    EXPECT_THROW(relabel_particles(r, order), std::invalid_argument);
    EXPECT_THROW(relabel_particles(r, std::vector<int>(static_cast<std::size_t>(n - 1), 0)), std::invalid_argument);
    r.effects.anchors.push_back({n + 4, Vec3::Zero()});
    try {
        relabel_particles(r, shuffled_indices(n, 3));
        ADD_FAILURE() << "an anchor on particle n + 4 was renamed";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("anchor.particle = " + std::to_string(n + 4)), std::string::npos) << e.what();
    }
    EXPECT_EQ(r.rest_position_m, m.rest_position_m);  // untouched by the refused calls
    EXPECT_EQ(r.group_members, m.group_members);
}

}  // namespace
}  // namespace oph
