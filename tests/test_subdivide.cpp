// Midpoint subdivision (engine/subdivide.hpp) and the scene field that asks for it. The
// invariants of an exact 1-to-4 split of a closed, consistently oriented mesh: the shape
// (area and enclosed volume) is unchanged, V' = V + E and F' = 4 F, the Euler
// characteristic is kept, every edge is still shared by exactly two triangles, and each new
// vertex lies at the midpoint of the edge it split.
#include <gtest/gtest.h>

#include <map>
#include <utility>

#include "engine/mesh.hpp"
#include "engine/scenes.hpp"
#include "engine/subdivide.hpp"

namespace oph {
namespace {

double area(const TriMesh& m) {
    double a = 0.0;
    for (const auto& t : m.triangles)
        a += 0.5 * (m.positions[t[1]] - m.positions[t[0]]).cross(m.positions[t[2]] - m.positions[t[0]]).norm();
    return a;
}

/// Signed enclosed volume (divergence theorem): positive for outward counter-clockwise faces.
double volume(const TriMesh& m) {
    double v = 0.0;
    for (const auto& t : m.triangles) v += m.positions[t[0]].dot(m.positions[t[1]].cross(m.positions[t[2]])) / 6.0;
    return v;
}

/// Each undirected edge and how many triangles use it.
std::map<std::pair<int, int>, int> edges(const TriMesh& m) {
    std::map<std::pair<int, int>, int> e;
    for (const auto& t : m.triangles)
        for (int k = 0; k < 3; ++k) {
            const int a = t[k], b = t[(k + 1) % 3];
            ++e[{std::min(a, b), std::max(a, b)}];
        }
    return e;
}

/// A closed tetrahedron with its faces counter-clockwise seen from outside.
TriMesh tetrahedron() {
    TriMesh m;
    m.positions = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
    m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
    return m;
}

TEST(Subdivide, OneLevelSplitsEveryTriangleInFourAndKeepsTheShape) {
    const TriMesh m = tetrahedron();
    const TriMesh s = subdivide_midpoint(m, 1);
    const auto e = edges(m);
    EXPECT_EQ(s.positions.size(), m.positions.size() + e.size());  // V + E
    EXPECT_EQ(s.triangles.size(), 4 * m.triangles.size());
    EXPECT_NEAR(area(s), area(m), 1e-15);
    EXPECT_NEAR(volume(s), volume(m), 1e-15);
    EXPECT_GT(volume(s), 0.0) << "orientation kept";
    const auto es = edges(s);
    EXPECT_EQ(static_cast<long>(s.positions.size()) - static_cast<long>(es.size()) + static_cast<long>(s.triangles.size()), 2)
        << "Euler characteristic of a sphere";
    for (const auto& [edge, uses] : es) EXPECT_EQ(uses, 2) << edge.first << "-" << edge.second << ": not closed";
    // the new vertices are the edges' midpoints, original vertices keep their indices
    for (std::size_t v = 0; v < m.positions.size(); ++v) EXPECT_EQ(s.positions[v], m.positions[v]);
    for (std::size_t v = m.positions.size(); v < s.positions.size(); ++v) {
        bool is_midpoint = false;
        for (const auto& [edge, uses] : e)
            is_midpoint = is_midpoint || (s.positions[v] - 0.5 * (m.positions[edge.first] + m.positions[edge.second])).norm() < 1e-15;
        EXPECT_TRUE(is_midpoint) << v;
    }
    ASSERT_EQ(s.normals.size(), s.positions.size());
    EXPECT_NEAR(s.normals[0].norm(), 1.0, 1e-12);
}

TEST(Subdivide, LevelsCompoundAndZeroChangesNothing) {
    const TriMesh m = tetrahedron();
    const TriMesh three = subdivide_midpoint(m, 3);
    EXPECT_EQ(three.triangles.size(), 64 * m.triangles.size());
    // V = 2 + F / 2 for a closed triangulated sphere
    EXPECT_EQ(three.positions.size(), 2 + three.triangles.size() / 2);
    EXPECT_NEAR(volume(three), volume(m), 1e-14);
    const TriMesh zero = subdivide_midpoint(m, 0);
    EXPECT_EQ(zero.positions, m.positions);
    EXPECT_EQ(zero.triangles, m.triangles);
}

TEST(Subdivide, ATriangleNamingAMissingVertexIsDropped) {
    TriMesh m = tetrahedron();
    m.triangles.push_back({0, 1, 9});
    m.triangles.push_back({-1, 1, 2});
    const TriMesh s = subdivide_midpoint(m, 1);
    EXPECT_EQ(s.triangles.size(), 16u);
    EXPECT_NEAR(volume(s), volume(tetrahedron()), 1e-15);
}

std::string error_of(const std::string& text) {
    try {
        load_scene_text(text, "/tmp/s.toml");
    } catch (const std::exception& e) {
        return e.what();
    }
    return "";
}

// The scene field: the mesh subdivided before it is posed; out-of-range levels and a result
// too large are refused naming the field and the value.
TEST(Subdivide, TheSceneFieldSubdividesTheMeshOrRefusesWithTheFieldNamed) {
    const std::string mesh = "mesh = \"" + asset_dir() + "/meshes/bunny-458.obj\"\n";
    const Scene plain = load_scene_text("[[object]]\n" + mesh, "/tmp/s.toml");
    const Scene twice = load_scene_text("[[object]]\n" + mesh + "subdivide = 2\n", "/tmp/s.toml");
    EXPECT_EQ(twice.objects.at(0).surface.triangles.size(), 16 * plain.objects.at(0).surface.triangles.size());
    EXPECT_NEAR(bounds(twice.objects.at(0).surface.positions).diagonal(), bounds(plain.objects.at(0).surface.positions).diagonal(),
                1e-12);
    const std::string big = error_of("[[object]]\n" + mesh + "subdivide = 5\n");
    EXPECT_NE(big.find("object[0].subdivide"), std::string::npos) << big;
    EXPECT_NE(big.find("5"), std::string::npos) << big;
    const std::string negative = error_of("[[object]]\n" + mesh + "subdivide = -1\n");
    EXPECT_NE(negative.find("object[0].subdivide"), std::string::npos) << negative;
    const std::string huge = error_of("[[object]]\nmesh = \"" + asset_dir() + "/meshes/bunny.obj\"\nsubdivide = 4\n");
    EXPECT_NE(huge.find("at most 500,000"), std::string::npos) << huge;
}

// The shipped large model is the one the benchmark report promises: at least 50,000 vertices.
TEST(Subdivide, TheDenseBunnyHasAtLeastFiftyThousandVertices) {
    const Scene s = find_scene("bunny-dense");
    EXPECT_GE(s.objects.at(0).surface.positions.size(), 50000u);
    EXPECT_EQ(s.objects.at(0).placement.particles, 10000);
}

}  // namespace
}  // namespace oph
