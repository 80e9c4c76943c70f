// Tests of engine/mesh.hpp: loading (OBJ, STL, PLY, glTF), welding, normals, volume, OBJ
// output, error messages, and the committed assets.
#include <gtest/gtest.h>

#include <atomic>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "engine/mesh.hpp"

namespace {

using oph::Vec3;
namespace fs = std::filesystem;

// ---- helpers ------------------------------------------------------------------------------

// A fresh directory under the system temp dir, removed with everything in it afterwards.
class TempDir {
public:
    TempDir() {
        static std::atomic<int> counter{0};
        std::random_device rd;
        const std::string name = "oph_mesh_test_" + std::to_string(rd()) + "_" + std::to_string(counter++);
        path_ = fs::temp_directory_path() / name;
        fs::create_directories(path_);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path_, ec);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;

    std::string file(const std::string& name) const { return (path_ / name).string(); }

    std::string write(const std::string& name, const std::string& text) const {
        const std::string p = file(name);
        std::ofstream out(p, std::ios::binary);
        out << text;
        return p;
    }

private:
    fs::path path_;
};

// The four corners of each cube face, counter-clockwise seen from outside, each starting at
// an "even" corner (x + y + z even). Splitting every quad along q0-q2 puts all six diagonals
// on the inscribed tetrahedron of even corners, so every corner sees its three faces with
// equal area weights and its area-weighted normal is exactly (+-1, +-1, +-1) / sqrt(3).
// Corner index = x + 2y + 4z.
std::vector<std::array<int, 4>> cube_quads() {
    std::vector<std::array<int, 4>> quads;
    for (int a = 0; a < 3; ++a) {
        const int u = (a + 1) % 3;
        const int v = (a + 2) % 3;
        for (int side = 0; side < 2; ++side) {
            auto corner = [&](int cu, int cv) {
                int c[3];
                c[a] = side;
                c[u] = cu;
                c[v] = cv;
                return c[0] + 2 * c[1] + 4 * c[2];
            };
            // (0,0) (1,0) (1,1) (0,1) turns counter-clockwise about e_u x e_v = e_a.
            std::array<int, 4> q{corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)};
            if (side == 0) std::swap(q[1], q[3]);  // the -e_a face: reverse
            auto even = [](int c) { return ((c & 1) + ((c >> 1) & 1) + ((c >> 2) & 1)) % 2 == 0; };
            while (!even(q[0])) std::rotate(q.begin(), q.begin() + 1, q.end());
            quads.push_back(q);
        }
    }
    return quads;
}

Vec3 cube_corner(int c, double side) {
    return side * Vec3(c & 1, (c >> 1) & 1, (c >> 2) & 1);
}

// An axis-aligned cube [0, side]^3 with 8 shared vertices and 12 outward triangles.
oph::TriMesh make_cube(double side = 1.0) {
    oph::TriMesh m;
    for (int c = 0; c < 8; ++c) m.positions.push_back(cube_corner(c, side));
    for (const auto& q : cube_quads()) {
        m.triangles.push_back({q[0], q[1], q[2]});
        m.triangles.push_back({q[0], q[2], q[3]});
    }
    return m;
}

// The same cube with three vertices of its own per triangle (like STL).
oph::TriMesh make_soup_cube(double side) {
    const oph::TriMesh shared = make_cube(side);
    oph::TriMesh soup;
    for (const auto& t : shared.triangles) {
        const int base = static_cast<int>(soup.positions.size());
        for (int k : t) soup.positions.push_back(shared.positions[static_cast<std::size_t>(k)]);
        soup.triangles.push_back({base, base + 1, base + 2});
    }
    return soup;
}

std::string ascii_stl(const oph::TriMesh& soup) {
    std::ostringstream s;
    s.precision(9);
    s << "solid cube\n";
    for (const auto& t : soup.triangles) {
        const Vec3& a = soup.positions[static_cast<std::size_t>(t[0])];
        const Vec3& b = soup.positions[static_cast<std::size_t>(t[1])];
        const Vec3& c = soup.positions[static_cast<std::size_t>(t[2])];
        const Vec3 n = (b - a).cross(c - a).normalized();
        s << "  facet normal " << n.x() << ' ' << n.y() << ' ' << n.z() << "\n    outer loop\n";
        for (const Vec3* p : {&a, &b, &c}) s << "      vertex " << p->x() << ' ' << p->y() << ' ' << p->z() << "\n";
        s << "    endloop\n  endfacet\n";
    }
    s << "endsolid cube\n";
    return s.str();
}

std::string base64(const std::vector<unsigned char>& bytes) {
    static const char* alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    for (std::size_t i = 0; i < bytes.size(); i += 3) {
        const std::size_t n = std::min<std::size_t>(3, bytes.size() - i);
        std::uint32_t word = 0;
        for (std::size_t k = 0; k < 3; ++k) word = (word << 8) | (k < n ? bytes[i + k] : 0u);
        for (std::size_t k = 0; k < 4; ++k) {
            out += k <= n ? alphabet[(word >> (18 - 6 * k)) & 63u] : '=';
        }
    }
    return out;
}

// Expected corner normal of an axis-aligned cube: the diagonal direction away from the centre.
Vec3 corner_normal(const Vec3& p, const Vec3& centre) {
    const Vec3 d = p - centre;
    return Vec3(d.x() > 0 ? 1 : -1, d.y() > 0 ? 1 : -1, d.z() > 0 ? 1 : -1) / std::sqrt(3.0);
}

std::string message_of(const std::string& path) {
    try {
        (void)oph::load_mesh(path);
    } catch (const oph::MeshError& e) {
        return e.what();
    }
    ADD_FAILURE() << "load_mesh(" << path << ") did not throw";
    return "";
}

// Edges used by exactly one triangle / by more than two.
std::pair<int, int> open_and_nonmanifold_edges(const oph::TriMesh& m) {
    std::map<std::pair<int, int>, int> count;
    for (const auto& t : m.triangles)
        for (int e = 0; e < 3; ++e) {
            const int a = t[static_cast<std::size_t>(e)], b = t[static_cast<std::size_t>((e + 1) % 3)];
            ++count[{std::min(a, b), std::max(a, b)}];
        }
    int open = 0, many = 0;
    for (const auto& [edge, n] : count) {
        open += n == 1;
        many += n > 2;
    }
    return {open, many};
}

void expect_cube_normals(const oph::TriMesh& m, double tol) {
    ASSERT_EQ(m.normals.size(), m.positions.size());
    const Vec3 centre = oph::bounds(m.positions).center();
    for (std::size_t i = 0; i < m.positions.size(); ++i) {
        const Vec3 want = corner_normal(m.positions[i], centre);
        EXPECT_NEAR((m.normals[i] - want).norm(), 0.0, tol) << "vertex " << i << " at " << m.positions[i].transpose()
                                                            << " has normal " << m.normals[i].transpose();
    }
}

// ---- loading ------------------------------------------------------------------------------

TEST(MeshLoad, CubeThroughObjRoundTrip) {
    TempDir dir;
    const std::string path = dir.file("cube.obj");
    oph::save_obj(make_cube(), path, "unit cube\nsecond header line");
    oph::MeshLoadStats stats;
    const oph::TriMesh m = oph::load_mesh(path, {}, stats);
    EXPECT_EQ(m.positions.size(), 8u);
    EXPECT_EQ(m.triangles.size(), 12u);
    EXPECT_EQ(stats.raw_triangles, 12);
    EXPECT_EQ(stats.welded_vertices, 8);
    EXPECT_EQ(stats.collapsed_triangles, 0);
    EXPECT_NEAR(oph::enclosed_volume(m), 1.0, 1e-12);
    expect_cube_normals(m, 1e-12);
    EXPECT_EQ(oph::mesh_problem(m), "");
}

TEST(MeshLoad, ScaledCubeVolumeIsSideCubed) {
    TempDir dir;
    for (double s : {0.002, 0.37, 1.0, 250.0}) {
        const std::string path = dir.file("cube_" + std::to_string(s) + ".obj");
        oph::save_obj(make_cube(s), path);
        const oph::TriMesh m = oph::load_mesh(path);
        EXPECT_EQ(m.positions.size(), 8u) << "side " << s;
        EXPECT_EQ(m.triangles.size(), 12u) << "side " << s;
        // assimp keeps coordinates as float: about 1e-7 relative.
        EXPECT_NEAR(oph::enclosed_volume(m), s * s * s, 1e-6 * s * s * s) << "side " << s;
        expect_cube_normals(m, 1e-6);
    }
}

TEST(MeshLoad, AsciiStlWeldsPerFaceVertices) {
    TempDir dir;
    const std::string path = dir.write("cube.stl", ascii_stl(make_soup_cube(1.0)));
    oph::MeshLoadStats stats;
    const oph::TriMesh m = oph::load_mesh(path, {}, stats);
    EXPECT_EQ(stats.raw_vertices, 36);
    EXPECT_EQ(stats.raw_triangles, 12);
    EXPECT_EQ(m.positions.size(), 8u);
    EXPECT_EQ(m.triangles.size(), 12u);
    EXPECT_NEAR(oph::enclosed_volume(m), 1.0, 1e-12);
    expect_cube_normals(m, 1e-12);
}

TEST(MeshLoad, AsciiPlyWithQuadsLoads) {
    TempDir dir;
    std::ostringstream ply;
    ply << "ply\nformat ascii 1.0\ncomment unit cube\nelement vertex 8\n"
           "property float x\nproperty float y\nproperty float z\n"
           "element face 6\nproperty list uchar int vertex_indices\nend_header\n";
    for (int c = 0; c < 8; ++c) {
        const Vec3 p = cube_corner(c, 2.0);
        ply << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
    }
    for (const auto& q : cube_quads()) ply << "4 " << q[0] << ' ' << q[1] << ' ' << q[2] << ' ' << q[3] << '\n';
    const std::string path = dir.write("cube.ply", ply.str());
    const oph::TriMesh m = oph::load_mesh(path);
    EXPECT_EQ(m.positions.size(), 8u);
    EXPECT_EQ(m.triangles.size(), 12u);  // quads triangulated
    EXPECT_NEAR(oph::enclosed_volume(m), 8.0, 1e-12);
    for (const Vec3& n : m.normals) EXPECT_NEAR(n.norm(), 1.0, 1e-12);
}

TEST(MeshLoad, GltfWithEmbeddedBufferMergesNodeInstances) {
    if constexpr (std::endian::native != std::endian::little) {
        GTEST_SKIP() << "the test writes the glTF buffer in host byte order";
    }
    const oph::TriMesh cube = make_cube();
    std::vector<unsigned char> bytes;
    for (const Vec3& p : cube.positions) {
        for (int i = 0; i < 3; ++i) {
            const float f = static_cast<float>(p[i]);
            unsigned char b[4];
            std::memcpy(b, &f, 4);
            bytes.insert(bytes.end(), b, b + 4);
        }
    }
    const std::size_t index_offset = bytes.size();  // 96
    for (const auto& t : cube.triangles) {
        for (int k : t) {
            const auto v = static_cast<std::uint16_t>(k);
            unsigned char b[2];
            std::memcpy(b, &v, 2);
            bytes.insert(bytes.end(), b, b + 2);
        }
    }
    const std::size_t index_bytes = bytes.size() - index_offset;  // 72
    std::ostringstream j;
    j << R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0,1]}],)"
      << R"("nodes":[{"mesh":0,"translation":[1,2,3]},{"mesh":0,"translation":[4,2,3]}],)"
      << R"("meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1,"mode":4}]}],)"
      << R"("buffers":[{"byteLength":)" << bytes.size()
      << R"(,"uri":"data:application/octet-stream;base64,)" << base64(bytes) << R"("}],)"
      << R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":)" << index_offset
      << R"(,"target":34962},{"buffer":0,"byteOffset":)" << index_offset << R"(,"byteLength":)" << index_bytes
      << R"(,"target":34963}],)"
      << R"("accessors":[{"bufferView":0,"componentType":5126,"count":8,"type":"VEC3","min":[0,0,0],"max":[1,1,1]},)"
      << R"({"bufferView":1,"componentType":5123,"count":36,"type":"SCALAR"}]})";
    TempDir dir;
    const std::string path = dir.write("two_cubes.gltf", j.str());
    oph::MeshLoadStats stats;
    const oph::TriMesh m = oph::load_mesh(path, {}, stats);
    EXPECT_EQ(stats.source_meshes, 2);  // one mesh, two node instances
    EXPECT_EQ(m.positions.size(), 16u);
    EXPECT_EQ(m.triangles.size(), 24u);
    EXPECT_NEAR(oph::enclosed_volume(m), 2.0, 1e-12);
    const oph::Aabb box = oph::bounds(m.positions);
    EXPECT_NEAR((box.lo - Vec3(1, 2, 3)).norm(), 0.0, 1e-12);
    EXPECT_NEAR((box.hi - Vec3(5, 3, 4)).norm(), 0.0, 1e-12);
}

TEST(MeshLoad, MirroringNodeTransformKeepsOutwardWinding) {
    // A glTF node scaled by -1 in x turns its triangles inside out; the loader must rewind them.
    if constexpr (std::endian::native != std::endian::little) {
        GTEST_SKIP() << "the test writes the glTF buffer in host byte order";
    }
    const oph::TriMesh cube = make_cube();
    std::vector<unsigned char> bytes;
    for (const Vec3& p : cube.positions)
        for (int i = 0; i < 3; ++i) {
            const float f = static_cast<float>(p[i]);
            unsigned char b[4];
            std::memcpy(b, &f, 4);
            bytes.insert(bytes.end(), b, b + 4);
        }
    for (const auto& t : cube.triangles)
        for (int k : t) {
            const auto v = static_cast<std::uint16_t>(k);
            unsigned char b[2];
            std::memcpy(b, &v, 2);
            bytes.insert(bytes.end(), b, b + 2);
        }
    std::ostringstream j;
    j << R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],)"
      << R"("nodes":[{"mesh":0,"scale":[-1,1,1]}],)"
      << R"("meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],)"
      << R"("buffers":[{"byteLength":168,"uri":"data:application/octet-stream;base64,)" << base64(bytes)
      << R"("}],"bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":96},{"buffer":0,"byteOffset":96,"byteLength":72}],)"
      << R"("accessors":[{"bufferView":0,"componentType":5126,"count":8,"type":"VEC3","min":[0,0,0],"max":[1,1,1]},)"
      << R"({"bufferView":1,"componentType":5123,"count":36,"type":"SCALAR"}]})";
    TempDir dir;
    const oph::TriMesh m = oph::load_mesh(dir.write("mirrored.gltf", j.str()));
    EXPECT_NEAR(oph::bounds(m.positions).lo.x(), -1.0, 1e-12);
    EXPECT_NEAR(oph::enclosed_volume(m), 1.0, 1e-12);
    expect_cube_normals(m, 1e-12);
}

// ---- errors ---------------------------------------------------------------------------------

TEST(MeshErrors, MissingFile) {
    TempDir dir;
    const std::string path = dir.file("does_not_exist.obj");
    const std::string msg = message_of(path);
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find("not found"), std::string::npos) << msg;
    EXPECT_EQ(msg.rfind(path, 0), 0u) << "message should start with the path: " << msg;
}

TEST(MeshErrors, EmptyFile) {
    TempDir dir;
    const std::string path = dir.write("empty.obj", "");
    const std::string msg = message_of(path);
    EXPECT_EQ(msg.rfind(path, 0), 0u) << msg;
    EXPECT_NE(msg.find("empty"), std::string::npos) << msg;
}

TEST(MeshErrors, GarbageObj) {
    TempDir dir;
    const std::string path = dir.write("garbage.obj", "this is not a mesh\n{{{ ]]] \x01\x02\x03 zzz\n");
    const std::string msg = message_of(path);
    EXPECT_EQ(msg.rfind(path, 0), 0u) << msg;
    EXPECT_NE(msg.find("no geometry"), std::string::npos) << msg;
}

TEST(MeshErrors, UnparseablePlyCarriesAssimpReason) {
    TempDir dir;
    const std::string path = dir.write("garbage.ply", "definitely not a ply file\n");
    const std::string msg = message_of(path);
    EXPECT_EQ(msg.rfind(path, 0), 0u) << msg;
    EXPECT_NE(msg.find("cannot read"), std::string::npos) << msg;
    EXPECT_NE(msg.find("ply"), std::string::npos) << "assimp's reason should be included: " << msg;
}

TEST(MeshErrors, LinesOnlyObj) {
    TempDir dir;
    const std::string path = dir.write("lines.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\nl 2 3\nl 3 1\n");
    const std::string msg = message_of(path);
    EXPECT_EQ(msg.rfind(path, 0), 0u) << msg;
    EXPECT_NE(msg.find("non-triangle"), std::string::npos) << msg;
    EXPECT_NE(msg.find("3 lines"), std::string::npos) << msg;
    EXPECT_NE(msg.find("only triangle"), std::string::npos) << msg;
}

TEST(MeshErrors, TrianglesMixedWithPoints) {
    TempDir dir;
    std::string text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\np 1\n";
    const std::string path = dir.write("points.obj", text);
    const std::string msg = message_of(path);
    EXPECT_NE(msg.find("1 point"), std::string::npos) << msg;
    EXPECT_NE(msg.find("only triangle"), std::string::npos) << msg;
}

TEST(MeshErrors, NanCoordinate) {
    TempDir dir;
    const std::string path =
        dir.write("nan.obj", "v 0 0 0\nv 1 0 0\nv 0 nan 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n");
    const std::string msg = message_of(path);
    EXPECT_EQ(msg.rfind(path, 0), 0u) << msg;
    EXPECT_NE(msg.find("non-finite"), std::string::npos) << msg;
    EXPECT_NE(msg.find("nan"), std::string::npos) << msg;
    EXPECT_NE(msg.find("vertex "), std::string::npos) << msg;
}

TEST(MeshErrors, AllTrianglesZeroArea) {
    TempDir dir;
    const std::string path = dir.write("flat.obj", "v 0 0 0\nv 1 1 1\nv 2 2 2\nv 3 3 3\nf 1 2 3\nf 2 3 4\nf 1 2 4\n");
    const std::string msg = message_of(path);
    EXPECT_EQ(msg.rfind(path, 0), 0u) << msg;
    EXPECT_NE(msg.find("degenerate"), std::string::npos) << msg;
    EXPECT_NE(msg.find("no triangle"), std::string::npos) << msg;
}

TEST(MeshErrors, AllVerticesCoincide) {
    TempDir dir;
    const std::string path = dir.write("point.obj", "v 1 2 3\nv 1 2 3\nv 1 2 3\nf 1 2 3\n");
    const std::string msg = message_of(path);
    EXPECT_NE(msg.find("degenerate"), std::string::npos) << msg;
    EXPECT_NE(msg.find("extent"), std::string::npos) << msg;
}

TEST(MeshErrors, EveryTriangleCollapsesWhenWelded) {
    // Slivers with area, but each has two corners 1e-8 apart: below 1e-7 x the diagonal.
    TempDir dir;
    const std::string path = dir.write(
        "slivers.obj", "v 0 0 0\nv 1 0 0\nv 1 1e-8 0\nv 0 0 1\nv 0 1 1\nv 1e-8 1 1\nf 1 2 3\nf 4 5 6\n");
    const std::string msg = message_of(path);
    EXPECT_EQ(msg.rfind(path, 0), 0u) << msg;
    EXPECT_NE(msg.find("degenerate"), std::string::npos) << msg;
    EXPECT_NE(msg.find("collapsed"), std::string::npos) << msg;
}

TEST(MeshErrors, DirectoryIsNotAMesh) {
    TempDir dir;
    const std::string path = dir.file("a_folder.obj");
    fs::create_directories(path);
    const std::string msg = message_of(path);
    EXPECT_EQ(msg.rfind(path, 0), 0u) << msg;
    EXPECT_NE(msg.find("directory"), std::string::npos) << msg;
}

TEST(MeshErrors, SomeCollapsedTrianglesAreDroppedSilently) {
    // A tetrahedron plus one sliver that collapses when welded: loads, sliver gone.
    TempDir dir;
    const std::string path = dir.write("tet_sliver.obj",
                                       "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 1 1e-9 0\n"
                                       "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\nf 1 2 5\n");
    oph::MeshLoadStats stats;
    const oph::TriMesh m = oph::load_mesh(path, {}, stats);
    EXPECT_EQ(m.positions.size(), 4u);
    EXPECT_EQ(m.triangles.size(), 4u);
    EXPECT_EQ(stats.collapsed_triangles, 1);
    EXPECT_NEAR(oph::enclosed_volume(m), 1.0 / 6.0, 1e-9);
}

// ---- mesh_problem ---------------------------------------------------------------------------

TEST(MeshProblem, ReportsEachDefect) {
    EXPECT_EQ(oph::mesh_problem(make_cube()), "");
    EXPECT_NE(oph::mesh_problem(oph::TriMesh{}), "");

    oph::TriMesh m = make_cube();
    m.positions[3].y() = std::numeric_limits<double>::quiet_NaN();
    EXPECT_NE(oph::mesh_problem(m).find("vertex 3"), std::string::npos) << oph::mesh_problem(m);
    EXPECT_NE(oph::mesh_problem(m).find("non-finite"), std::string::npos);

    m = make_cube();
    m.triangles[5][1] = 8;
    EXPECT_NE(oph::mesh_problem(m).find("triangle 5"), std::string::npos) << oph::mesh_problem(m);
    m.triangles[5][1] = -1;
    EXPECT_NE(oph::mesh_problem(m).find("triangle 5"), std::string::npos) << oph::mesh_problem(m);

    m = make_cube();
    m.triangles[2] = {4, 4, 1};
    EXPECT_NE(oph::mesh_problem(m).find("repeats"), std::string::npos) << oph::mesh_problem(m);

    m = make_cube();
    for (Vec3& p : m.positions) p = Vec3(p.x() + 2.0 * p.y() + 4.0 * p.z(), 0.0, 0.0);  // all on a line
    EXPECT_NE(oph::mesh_problem(m).find("no triangle"), std::string::npos) << oph::mesh_problem(m);
}

// ---- welding --------------------------------------------------------------------------------

// Welds a triangle-soup cube of side `s` whose copies are jittered by `jitter` x s.
std::pair<std::size_t, int> weld_soup(double s, double jitter) {
    oph::TriMesh m = make_soup_cube(s);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (Vec3& p : m.positions) p += jitter * s * Vec3(u(rng), u(rng), u(rng));
    const int dropped = oph::weld_vertices(m, 1e-7);
    return {m.positions.size(), dropped};
}

TEST(MeshWeld, RelativeToleranceWorksAlikeAtTwoMillimetresAndOneMetre) {
    for (double s : {0.002, 1.0}) {
        // Jitter well inside the tolerance (1e-7 x diagonal = 1.7e-7 x side): all merge.
        EXPECT_EQ(weld_soup(s, 1e-9).first, 8u) << "side " << s;
        // Jitter far outside it: nothing merges.
        EXPECT_EQ(weld_soup(s, 1e-5).first, 36u) << "side " << s;
        EXPECT_EQ(weld_soup(s, 1e-9).second, 0) << "side " << s;
    }
    // Through a file as well, for the 2 mm cube.
    TempDir dir;
    const oph::TriMesh m = oph::load_mesh(dir.write("small.stl", ascii_stl(make_soup_cube(0.002))));
    EXPECT_EQ(m.positions.size(), 8u);
    EXPECT_NEAR(oph::enclosed_volume(m), 8e-9, 8e-15);
}

TEST(MeshWeld, ExactDuplicatesOnlyWithZeroTolerance) {
    oph::TriMesh m = make_soup_cube(1.0);
    m.positions[0].x() += 1e-12;  // not an exact duplicate any more
    EXPECT_EQ(oph::weld_vertices(m, 0.0), 0);
    EXPECT_EQ(m.positions.size(), 9u);
}

TEST(MeshWeld, DeterministicLowestIndexRepresentativeAndDropsCollapsed) {
    oph::TriMesh m;
    m.positions = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1e-9, 0, 0), Vec3(0, 0, 1)};
    m.triangles = {{0, 1, 2}, {3, 1, 4}, {0, 3, 1}};  // the last one collapses (0 ~ 3)
    oph::TriMesh copy = m;
    EXPECT_EQ(oph::weld_vertices(m, 1e-7), 1);
    ASSERT_EQ(m.positions.size(), 4u);
    EXPECT_EQ(m.positions[0], Vec3(0, 0, 0));  // the earlier vertex survives, unmoved
    EXPECT_EQ(m.positions[3], Vec3(0, 0, 1));
    ASSERT_EQ(m.triangles.size(), 2u);
    EXPECT_EQ(m.triangles[0], (std::array<int, 3>{0, 1, 2}));
    EXPECT_EQ(m.triangles[1], (std::array<int, 3>{0, 1, 3}));
    oph::weld_vertices(copy, 1e-7);
    EXPECT_EQ(copy.positions, m.positions);
    EXPECT_EQ(copy.triangles, m.triangles);
}

TEST(MeshWeld, ManyVerticesStayFastAndCorrect) {
    // A 200 x 200 grid of quads as triangle soup: 240k vertices weld to 40401.
    const int n = 200;
    oph::TriMesh m;
    auto at = [](int i, int j) { return Vec3(i * 0.01, j * 0.01, 0.001 * std::sin(i * 0.1 + j * 0.2)); };
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            const int b = static_cast<int>(m.positions.size());
            for (const Vec3& p : {at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j), at(i + 1, j + 1), at(i, j + 1)})
                m.positions.push_back(p);
            m.triangles.push_back({b, b + 1, b + 2});
            m.triangles.push_back({b + 3, b + 4, b + 5});
        }
    EXPECT_EQ(oph::weld_vertices(m, 1e-7), 0);
    EXPECT_EQ(m.positions.size(), static_cast<std::size_t>((n + 1) * (n + 1)));
    EXPECT_EQ(oph::mesh_problem(m), "");
}

// ---- normals --------------------------------------------------------------------------------

TEST(MeshNormals, CubeCornersPointDiagonallyOutward) {
    oph::TriMesh m = make_cube(3.0);
    oph::compute_vertex_normals(m);
    expect_cube_normals(m, 1e-14);
}

TEST(MeshNormals, NeverNaN) {
    oph::TriMesh m;
    m.positions = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2, 0, 0),                      // a zero-area triangle
                   Vec3(5, 5, 5),                                                   // used by nothing
                   Vec3(0, 0, 1), Vec3(1, 0, 1), Vec3(0, 1, 1),                      // a normal triangle
                   Vec3(std::numeric_limits<double>::infinity(), 0, 2), Vec3(1, 0, 2), Vec3(0, 1, 2)};
    m.triangles = {{0, 1, 2}, {4, 5, 6}, {7, 8, 9}};
    m.normals.assign(m.positions.size(), Vec3::Constant(std::numeric_limits<double>::quiet_NaN()));
    oph::compute_vertex_normals(m);
    ASSERT_EQ(m.normals.size(), m.positions.size());
    for (std::size_t i = 0; i < m.normals.size(); ++i) {
        EXPECT_TRUE(m.normals[i].allFinite()) << "vertex " << i;
        EXPECT_NEAR(m.normals[i].norm(), 1.0, 1e-12) << "vertex " << i;
    }
    for (int i : {0, 1, 2, 3, 7, 8, 9}) EXPECT_EQ(m.normals[static_cast<std::size_t>(i)], Vec3(0, 1, 0)) << i;
    for (int i : {4, 5, 6}) EXPECT_EQ(m.normals[static_cast<std::size_t>(i)], Vec3(0, 0, 1)) << i;
}

TEST(MeshNormals, AreaWeighted) {
    // Vertex 0 is shared by a big triangle facing +z and a small one facing +x.
    oph::TriMesh m;
    m.positions = {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(0, 2, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
    m.triangles = {{0, 1, 2}, {0, 3, 4}};  // areas 2 and 0.5
    oph::compute_vertex_normals(m);
    EXPECT_NEAR((m.normals[0] - Vec3(0.5, 0, 2).normalized()).norm(), 0.0, 1e-14);
}

TEST(MeshNormals, CallerStorageIsReusedAndReset) {
    const oph::TriMesh cube = make_cube();
    std::vector<Vec3> normals(cube.positions.size(), Vec3(7, 7, 7));  // stale values must not leak in
    const Vec3* before = normals.data();
    const std::size_t capacity = normals.capacity();
    oph::compute_vertex_normals(cube.positions, cube.triangles, normals);
    EXPECT_EQ(normals.data(), before);
    EXPECT_EQ(normals.capacity(), capacity);
    oph::TriMesh with = cube;
    with.normals = normals;
    expect_cube_normals(with, 1e-14);
    // Again, on its own output: same result (accumulators start from zero each time).
    oph::compute_vertex_normals(cube.positions, cube.triangles, normals);
    EXPECT_EQ(normals.data(), before);
    with.normals = normals;
    expect_cube_normals(with, 1e-14);
    // Wrong size: resized to fit.
    std::vector<Vec3> small(3);
    oph::compute_vertex_normals(cube.positions, cube.triangles, small);
    EXPECT_EQ(small.size(), cube.positions.size());
}

// ---- bounds, transform, volume --------------------------------------------------------------

TEST(MeshGeometry, BoundsTransformAndVolume) {
    oph::TriMesh m = make_cube(1.0);
    oph::compute_vertex_normals(m);
    EXPECT_EQ(oph::bounds(m.positions).lo, Vec3(0, 0, 0));
    EXPECT_EQ(oph::bounds(m.positions).hi, Vec3(1, 1, 1));
    EXPECT_TRUE(oph::bounds({}).size().x() < 0.0);  // empty: an inverted box

    oph::transform_mesh(m, 0.5, Vec3(1, -2, 3));
    const oph::Aabb b = oph::bounds(m.positions);
    EXPECT_EQ(b.lo, Vec3(1, -2, 3));
    EXPECT_EQ(b.hi, Vec3(1.5, -1.5, 3.5));
    EXPECT_NEAR(oph::enclosed_volume(m), 0.125, 1e-15);

    // A negative scale mirrors through the origin: winding and normals must stay outward.
    oph::transform_mesh(m, -2.0, Vec3::Zero());
    EXPECT_NEAR(oph::enclosed_volume(m), 1.0, 1e-12);
    expect_cube_normals(m, 1e-12);

    // Reversed winding gives negative volume.
    oph::TriMesh inside_out = make_cube(2.0);
    for (auto& t : inside_out.triangles) std::swap(t[1], t[2]);
    EXPECT_NEAR(oph::enclosed_volume(inside_out), -8.0, 1e-12);

    // Far from the origin the volume stays accurate.
    oph::TriMesh far = make_cube(1e-3);
    oph::transform_mesh(far, 1.0, Vec3(1e4, -1e4, 1e4));
    EXPECT_NEAR(oph::enclosed_volume(far), 1e-9, 1e-15);
}

// ---- save_obj -------------------------------------------------------------------------------

TEST(MeshSave, WritesHeaderExactNumbersAndOneBasedFaces) {
    TempDir dir;
    oph::TriMesh m;
    m.positions = {Vec3(0.1234567890123, -2.5e-9, 1e6), Vec3(1, 0, 0), Vec3(0, 1, 0)};
    m.triangles = {{0, 1, 2}};
    const std::string path = dir.file("one.obj");
    oph::save_obj(m, path, "first line\nsecond line");
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    const std::string s = text.str();
    EXPECT_EQ(s.rfind("# first line\n# second line\n", 0), 0u) << s;
    EXPECT_NE(s.find("\nv 0.1234567890123 -2.5e-09 1e+06\n"), std::string::npos) << s;  // shortest exact form
    EXPECT_NE(s.find("\nf 1 2 3\n"), std::string::npos) << s;
}

TEST(MeshSave, UnwritablePathThrowsNamingIt) {
    TempDir dir;
    const std::string path = dir.file("no_such_folder/out.obj");
    try {
        oph::save_obj(make_cube(), path);
        FAIL() << "save_obj did not throw";
    } catch (const oph::MeshError& e) {
        EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
}

TEST(MeshSave, RejectsOutOfRangeIndices) {
    TempDir dir;
    oph::TriMesh m = make_cube();
    m.triangles[0][0] = 99;
    EXPECT_THROW(oph::save_obj(m, dir.file("bad.obj")), oph::MeshError);
}

// ---- committed assets -----------------------------------------------------------------------

const std::string kAssets = OPH_ASSET_DIR;

TEST(MeshAssets, Bunny) {
    // The npm package "bunny" 1.0.1 has positions.length == 1839 and cells.length == 3674;
    // every position is used and distinct, so welding keeps all of them.
    oph::MeshLoadStats stats;
    const oph::TriMesh m = oph::load_mesh(kAssets + "/meshes/bunny.obj", {}, stats);
    EXPECT_EQ(m.positions.size(), 1839u);
    EXPECT_EQ(m.triangles.size(), 3674u);
    EXPECT_EQ(stats.raw_triangles, 3674);
    EXPECT_EQ(stats.collapsed_triangles, 0);
    EXPECT_EQ(stats.unreferenced_vertices, 0);
    const auto [open, many] = open_and_nonmanifold_edges(m);
    EXPECT_EQ(open, 0);
    EXPECT_EQ(many, 0);
    // Package units, as written by bunny_from_npm.mjs.
    EXPECT_NEAR(oph::enclosed_volume(m), 194.2883718, 1e-4);
    const oph::Aabb b = oph::bounds(m.positions);
    EXPECT_NEAR(b.lo.x(), -4.958475, 1e-6);
    EXPECT_NEAR(b.hi.y(), 9.654748, 1e-6);
    for (const Vec3& n : m.normals) ASSERT_NEAR(n.norm(), 1.0, 1e-12);
}

TEST(MeshAssets, Bunny458) {
    const oph::TriMesh full = oph::load_mesh(kAssets + "/meshes/bunny.obj");
    const oph::TriMesh m = oph::load_mesh(kAssets + "/meshes/bunny-458.obj");
    EXPECT_GE(m.positions.size(), 440u);
    EXPECT_LE(m.positions.size(), 470u);
    const auto [open, many] = open_and_nonmanifold_edges(m);
    EXPECT_EQ(open, 0);
    EXPECT_EQ(many, 0);
    // Closed and genus 0, like the original: F = 2V - 4.
    EXPECT_EQ(m.triangles.size(), 2 * m.positions.size() - 4);
    const double ratio = oph::enclosed_volume(m) / oph::enclosed_volume(full);
    EXPECT_GT(ratio, 0.95);
    EXPECT_LT(ratio, 1.02);
    const oph::Aabb a = oph::bounds(full.positions), b = oph::bounds(m.positions);
    EXPECT_LT((a.size() - b.size()).cwiseAbs().maxCoeff(), 0.05 * a.diagonal());
}

TEST(MeshAssets, Box) {
    const oph::TriMesh m = oph::load_mesh(kAssets + "/meshes/box.obj");
    EXPECT_EQ(m.positions.size(), 98u);  // 5^3 lattice points minus the 3^3 inside
    EXPECT_EQ(m.triangles.size(), 192u);
    const oph::Aabb b = oph::bounds(m.positions);
    for (int i = 0; i < 3; ++i) {
        EXPECT_NEAR(b.size()[i], 0.02, 1e-12);
        EXPECT_NEAR(b.center()[i], 0.0, 1e-12);
    }
    EXPECT_NEAR(oph::enclosed_volume(m), 8e-6, 1e-12);
    const auto [open, many] = open_and_nonmanifold_edges(m);
    EXPECT_EQ(open, 0);
    EXPECT_EQ(many, 0);
    // Every normal points away from the centre; the eight corners exactly diagonally.
    int corners = 0;
    for (std::size_t i = 0; i < m.positions.size(); ++i) {
        const Vec3& p = m.positions[i];
        EXPECT_GT(m.normals[i].dot(p), 0.0) << "vertex " << i;
        if ((p.cwiseAbs() - Vec3::Constant(0.01)).cwiseAbs().maxCoeff() < 1e-12) {
            ++corners;
            EXPECT_NEAR((m.normals[i] - corner_normal(p, Vec3::Zero())).norm(), 0.0, 1e-9) << "corner " << i;
        }
    }
    EXPECT_EQ(corners, 8);
}

}  // namespace
