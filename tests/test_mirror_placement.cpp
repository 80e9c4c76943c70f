// Mirror-symmetric placement (engine/mirror.hpp, PlacementSettings::mirror_axes): the paper's
// box placed with its planes x = 0 and z = 0 kept has a symmetric model in every part (particles,
// masses, ellipsoids, groups, skin), a centred press of it stays symmetric, and a mesh that is not
// symmetric, or a count no symmetric set has, is refused by field.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "engine/mirror.hpp"
#include "engine/scenes.hpp"
#include "engine/step.hpp"
#include "tests/support/test_support.hpp"

namespace oph {
namespace {

ObjectDesc mirrored_box() {
    ObjectDesc d = test::plain_object("paper-box");
    d.placement.mirror_axes = kMirrorX | kMirrorZ;
    return d;
}

Vec3 mirrored(Vec3 p, int axis) {
    p[axis] = -p[axis];  // the box is centred on x = 0 and z = 0
    return p;
}

// The index of the particle at p, or -1.
int particle_at(const Model& m, const Vec3& p) {
    for (int j = 0; j < m.num_particles(); ++j)
        if ((m.rest_position_m[j] - p).norm() < 1e-12) return j;
    return -1;
}

int vertex_at(const Model& m, const Vec3& p) {
    for (int v = 0; v < m.num_vertices(); ++v)
        if ((m.rest_surface.positions[v] - p).norm() < 1e-12) return v;
    return -1;
}

TEST(MirrorPlacement, ThePaperBoxKeepsItsTwoMirrorPlanesInEveryPartOfItsModel) {
    const Model m = build_model(mirrored_box());
    ASSERT_EQ(m.num_particles(), 25);
    for (const int axis : {0, 2}) {
        SCOPED_TRACE(axis == 0 ? "x -> -x" : "z -> -z");
        std::vector<int> image(static_cast<std::size_t>(m.num_particles()));
        for (int i = 0; i < m.num_particles(); ++i) {
            image[static_cast<std::size_t>(i)] = particle_at(m, mirrored(m.rest_position_m[i], axis));
            ASSERT_GE(image[static_cast<std::size_t>(i)], 0) << "particle " << i;
        }
        for (int i = 0; i < m.num_particles(); ++i) {
            const int j = image[static_cast<std::size_t>(i)];
            EXPECT_NEAR(m.mass_kg[i], m.mass_kg[j], 1e-18) << i;
            // the ellipsoid's world shape R diag(r²) Rᵀ, mirrored
            const Mat3 Ri = m.rest_orientation[i].toRotationMatrix(), Rj = m.rest_orientation[j].toRotationMatrix();
            Mat3 Si = Ri * m.radii_m[i].cwiseAbs2().asDiagonal() * Ri.transpose();
            const Mat3 Sj = Rj * m.radii_m[j].cwiseAbs2().asDiagonal() * Rj.transpose();
            Mat3 M = Mat3::Identity();
            M(axis, axis) = -1.0;
            Si = M * Si * M;
            EXPECT_LT((Si - Sj).norm(), 1e-15) << i;
            // group i's members map onto group j's
            std::set<int> gi, gj;
            for (int k = m.group_offsets[i]; k < m.group_offsets[i + 1]; ++k) gi.insert(image[static_cast<std::size_t>(m.group_members[k])]);
            for (int k = m.group_offsets[j]; k < m.group_offsets[j + 1]; ++k) gj.insert(m.group_members[k]);
            EXPECT_EQ(gi, gj) << "group " << i;
        }
        for (int v = 0; v < m.num_vertices(); ++v) {  // each vertex's skin, mirrored
            const int w = vertex_at(m, mirrored(m.rest_surface.positions[v], axis));
            ASSERT_GE(w, 0);
            ASSERT_EQ(m.skin_offsets[v + 1] - m.skin_offsets[v], m.skin_offsets[w + 1] - m.skin_offsets[w]) << v;
            for (int k = m.skin_offsets[v]; k < m.skin_offsets[v + 1]; ++k) {
                bool found = false;
                for (int l = m.skin_offsets[w]; l < m.skin_offsets[w + 1]; ++l)
                    found = found || (m.skin_particle[l] == image[static_cast<std::size_t>(m.skin_particle[k])] &&
                                      std::abs(m.skin_weight[l] - m.skin_weight[k]) < 1e-15);
                EXPECT_TRUE(found) << "vertex " << v;
            }
        }
    }
}

TEST(MirrorPlacement, APressOnTheAxisStaysSymmetricToRoundOff) {
    // the shipped box (its bottom held), a force straight down on the top centre's particle
    // for 30 steps: every particle stays the mirror image of its image
    ObjectDesc d = find_scene("paper-box").objects.at(0);
    d.placement.mirror_axes = kMirrorX | kMirrorZ;
    test::Sim sim(d);
    const Model& m = sim.model;
    const int top = particle_at(m, Vec3(0.0, 0.02, 0.0));
    ASSERT_GE(top, 0);
    std::vector<Vec3> force(static_cast<std::size_t>(m.num_particles()), Vec3::Zero());
    force[static_cast<std::size_t>(top)] = Vec3(0.0, -0.05, 0.0);
    StepInput in;
    in.external_force_N = force;
    for (int s = 0; s < 30; ++s) step(m, sim.state, sim.workspace, in);
    double worst = 0.0, moved = 0.0;
    for (const int axis : {0, 2})
        for (int i = 0; i < m.num_particles(); ++i) {
            const int j = particle_at(m, mirrored(m.rest_position_m[i], axis));
            worst = std::max(worst, (sim.state.position_m[i] - mirrored(sim.state.position_m[j], axis)).norm());
            moved = std::max(moved, (sim.state.position_m[i] - m.rest_position_m[i]).norm());
        }
    EXPECT_GT(moved, 1e-4);
    EXPECT_LT(worst, 1e-15);
}

TEST(MirrorPlacement, AMeshThatIsNotSymmetricOrACountNoSymmetricSetHasIsRefusedByField) {
    ObjectDesc d = mirrored_box();
    d.surface.positions[0].x() += 1e-4;  // one corner moved: no image in x = 0
    try {
        build_model(d);
        FAIL() << "accepted";
    } catch (const ModelError& e) {
        EXPECT_NE(std::string(e.what()).find("placement.mirror = xz"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("has no image in the plane"), std::string::npos) << e.what();
    }
    // four points in one orbit of four: 4 particles are that orbit, 2 are no symmetric set
    std::vector<std::vector<int>> orbits;
    const std::vector<Vec3> square{{-1, 0, -1}, {1, 0, -1}, {-1, 0, 1}, {1, 0, 1}};
    ASSERT_EQ(mirror_orbits(square, kMirrorX | kMirrorZ, 1e-9, orbits), "");
    EXPECT_EQ(orbits[0].size(), 4u);
    std::vector<int> chosen;
    EXPECT_EQ(mirrored_farthest_point_sample(square, orbits, 4, 0, chosen), "");
    EXPECT_EQ(chosen.size(), 4u);
    const std::string problem = mirrored_farthest_point_sample(square, orbits, 2, 0, chosen);
    EXPECT_NE(problem.find("no mirror-symmetric set of 2"), std::string::npos) << problem;
    EXPECT_TRUE(chosen.empty());
}

// The paper box's scene with `mirror` set; the mesh path is resolved from the scenes folder.
std::string box_scene(const std::string& mirror_line) {
    return "[scene]\nname = \"m\"\n[solver]\ndt_s = 0.01\niterations = 10\n[[object]]\nname = \"box\"\n"
           "mesh = \"../meshes/box.obj\"\nfit_height_m = 0.02\nmass_kg = 0.008\nparticles = 25\n"
           "interior_cells = 4\n" + mirror_line + "\n";
}

TEST(MirrorPlacement, TheSceneKeyNamesItsAxesAndRefusesOthers) {
    const std::string path = asset_dir() + "/scenes/mirror-test.toml";
    const Scene s = load_scene_text(box_scene("mirror = \"zx\""), path);
    EXPECT_EQ(s.objects.at(0).placement.mirror_axes, kMirrorX | kMirrorZ);
    EXPECT_EQ(mirror_axes_name(s.objects.at(0).placement.mirror_axes), "xz");
    for (const char* bad : {"mirror = \"xx\"", "mirror = \"w\"", "mirror = \"\""}) {
        try {
            load_scene_text(box_scene(bad), path);
            ADD_FAILURE() << bad << " accepted";
        } catch (const std::exception& e) {
            EXPECT_NE(std::string(e.what()).find("mirror"), std::string::npos) << e.what();
        }
    }
}

}  // namespace
}  // namespace oph
