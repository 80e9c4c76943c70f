// The readers' in-memory entry points (what the fuzz targets drive, docs/fuzzing.md) read
// exactly what their file-path twins read, and name the given path in their errors.
#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <iterator>
#include <span>
#include <string>
#include <vector>

#include "engine/mesh.hpp"
#include "engine/scenes.hpp"
#include "engine/trajectory.hpp"
#include "haptics/devices/spidar/spidar_frame.hpp"
#include "haptics/scene/haptic_scene.hpp"

using namespace oph;

namespace {

std::string text_of(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string error_of(const std::function<void()>& f) {
    try {
        f();
    } catch (const std::exception& e) {
        return e.what();
    }
    return "";
}

}  // namespace

TEST(InMemoryReaders, SceneTextReadsAsItsFile) {
    for (const std::string& name : shipped_scene_names()) {
        const std::string path = asset_dir() + "/scenes/" + name + ".toml";
        const haptics::HapticScene a = haptics::load_haptic_scene(path);
        const haptics::HapticScene b = haptics::load_haptic_scene_text(text_of(path), path);
        ASSERT_EQ(a.objects.size(), b.objects.size()) << name;
        EXPECT_EQ(a.name, b.name);
        EXPECT_EQ(a.source_path, b.source_path);
        for (std::size_t i = 0; i < a.objects.size(); ++i) {
            EXPECT_EQ(a.objects[i].surface.positions, b.objects[i].surface.positions) << name;
            EXPECT_EQ(a.objects[i].placement.particles, b.objects[i].placement.particles) << name;
        }
        EXPECT_EQ(a.coupling.kind, b.coupling.kind);
        EXPECT_EQ(a.device.kind, b.device.kind);
    }
    // meshes are found beside the path given; errors name it with the line
    const std::string e = error_of([] { load_scene_text("[[object]]\nmesh = \"gone.obj\"\n", "/nowhere/s.toml"); });
    EXPECT_NE(e.find("/nowhere/s.toml:2: object[0].mesh = 'gone.obj'"), std::string::npos) << e;
    EXPECT_NE(e.find("/nowhere/gone.obj: file not found"), std::string::npos) << e;
    const std::string syntax = error_of([] { load_scene_text("[solver\n", "mem.toml"); });
    EXPECT_NE(syntax.find("mem.toml:1:"), std::string::npos) << syntax;
    EXPECT_NE(syntax.find("TOML syntax error"), std::string::npos) << syntax;
}

TEST(InMemoryReaders, MeshBytesLoadAsTheirFile) {
    const std::string path = asset_dir() + "/meshes/box.obj";
    const std::string text = text_of(path);
    MeshLoadStats fs, ms;
    const TriMesh a = load_mesh(path, {}, fs);
    const TriMesh b = load_mesh_from_memory({reinterpret_cast<const std::uint8_t*>(text.data()), text.size()}, "obj",
                                            "box in memory", {}, ms);
    EXPECT_EQ(a.positions, b.positions);
    EXPECT_EQ(a.triangles, b.triangles);
    EXPECT_EQ(fs.raw_vertices, ms.raw_vertices);
    EXPECT_EQ(fs.welded_vertices, ms.welded_vertices);

    const std::string off = "OFF\n4 4 6\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
    const TriMesh t = load_mesh_from_memory({reinterpret_cast<const std::uint8_t*>(off.data()), off.size()}, "off", "tetra");
    EXPECT_EQ(t.positions.size(), 4u);
    EXPECT_EQ(t.triangles.size(), 4u);

    auto bytes = [](const std::string& s) { return std::span(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()); };
    const std::string bad = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n";
    EXPECT_THROW(load_mesh_from_memory(bytes(bad), "obj", "idx.obj"), MeshError);
    EXPECT_NE(error_of([&] { load_mesh_from_memory(bytes(bad), "obj", "idx.obj"); }).find("idx.obj"), std::string::npos);
    EXPECT_NE(error_of([&] { load_mesh_from_memory({}, "obj", "empty.obj"); }).find("empty.obj: is empty"), std::string::npos);
    // the format is required and plain: the bytes never reach every importer assimp has
    EXPECT_NE(error_of([&] { load_mesh_from_memory(bytes(off), "", "x"); }).find("format = ''"), std::string::npos);
    EXPECT_NE(error_of([&] { load_mesh_from_memory(bytes(off), "../obj", "x"); }).find("format = '../obj'"), std::string::npos);
}

TEST(InMemoryReaders, TrajectoryTextAndFrameTextReadAsTheirFiles) {
    const Trajectory t = parse_trajectory_csv("time_s,x_m,y_m,z_m\n# c\n0,0,0,0\n0.5,1,2,3\n", "mem.csv");
    ASSERT_EQ(t.time_s.size(), 2u);
    EXPECT_DOUBLE_EQ(t.position_m[1].z(), 3.0);
    const std::string e = error_of([] { parse_trajectory_csv("0,0,0,0\n0.2,0,0,0\n0.1,0,0,0\n", "mem.csv"); });
    EXPECT_NE(e.find("mem.csv:3: time_s"), std::string::npos) << e;

    for (const std::string& name : haptics::shipped_spidar_frames()) {
        const std::string path = asset_dir() + "/spidar/" + name + ".toml";
        const haptics::SpidarFrame a = haptics::load_spidar_frame_file(path);
        const haptics::SpidarFrame b = haptics::load_spidar_frame_text(text_of(path), path);
        EXPECT_EQ(a.name, b.name);
        for (int i = 0; i < haptics::kSpidarMotors; ++i) {
            EXPECT_EQ(a.motors[static_cast<std::size_t>(i)].position_m, b.motors[static_cast<std::size_t>(i)].position_m);
            EXPECT_EQ(a.motors[static_cast<std::size_t>(i)].volts_per_newton, b.motors[static_cast<std::size_t>(i)].volts_per_newton);
        }
    }
    EXPECT_NE(error_of([] { haptics::load_spidar_frame_text("[frame]\n", "f.toml"); }).find("f.toml"), std::string::npos);
}

// What fuzzing found (docs/fuzzing.md, "Findings"): each is now an error naming the input,
// the field and the value. The inputs themselves are in fuzz/corpus/ (Fuzz.CorpusReplays).
TEST(ReaderFindings, MeshesAssimpMishandlesAreRefusedFirst) {
    auto error = [](const std::string& text, const std::string& format) {
        return error_of([&] {
            load_mesh_from_memory({reinterpret_cast<const std::uint8_t*>(text.data()), text.size()}, format, "m." + format);
        });
    };
    // a face list cut short: assimp's Triangulate aborted the program
    EXPECT_NE(error("OFF\n4 4 6\n0 0 0\n1 0 0\n3 0 2 1\n", "off").find("m.off: OFF: the header declares 4 vertices and 4 faces"),
              std::string::npos);
    // more bad face lines than faces: assimp's face count wrapped and it crashed
    const std::string wraps = error("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\nx\nx\n", "off");
    EXPECT_NE(wraps.find("m.off: OFF: face 0: expected a count n in 1..9"), std::string::npos) << wraps;
    // a PLY header that never ends: assimp looped forever
    const std::string ply = error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", "ply");
    EXPECT_NE(ply.find("m.ply: PLY header has no end_header line"), std::string::npos) << ply;
    const std::string word = error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_headerx\n", "ply");
    EXPECT_NE(word.find("m.ply: PLY header line 5: expected format, element, property, comment or end_header, found "
                        "'end_headerx'"),
              std::string::npos)
        << word;
    // a damaged PLY header: assimp freed memory it never allocated
    const std::string twice =
        error("ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nelement vertex 1\nend_header\n", "ply");
    EXPECT_NE(twice.find("m.ply: PLY header line 5: element 'vertex' is declared twice"), std::string::npos) << twice;
    const std::string type = error("ply\nformat ascii 1.0\nelement vertex 1\nproperty ,loat y\nend_header\n", "ply");
    EXPECT_NE(type.find("PLY header line 4: expected 'property TYPE NAME'"), std::string::npos) << type;
    // and a good OFF with comments before the header still loads
    const std::string off = "# c\nOFF\n# c\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    EXPECT_EQ(error(off, "off"), "");
}

TEST(ReaderFindings, ScenesTrajectoriesAndFramesNameTheBadValue) {
    const std::string dir = asset_dir() + "/scenes/";
    std::string e = error_of([&] { load_scene_text("[[object]]\nmesh = \"../meshes/box.obj\"\nscale = 1e200\n", dir + "s.toml"); });
    EXPECT_NE(e.find("s.toml:3: object[0].scale = 1e+200: every factor must be in (0, 1e6]"), std::string::npos) << e;
    e = error_of([&] { load_scene_text("[[object]]\nmesh = \"../meshes/box.obj\"\nscale = 1e-200\n", dir + "s.toml"); });
    EXPECT_NE(e.find("object[0].scale = 1e-200: leaves the posed mesh unusable: degenerate"), std::string::npos) << e;
    const std::string flat = std::string(OPH_FUZZ_CORPUS_DIR) + "/mesh/valid-flat-triangle.obj";
    e = error_of([&] { load_scene_text("[[object]]\nmesh = \"" + flat + "\"\nfit_height_m = 0.1\nparticles = 3\n", dir + "s.toml"); });
    EXPECT_NE(e.find("object[0].fit_height_m = 0.1: cannot scale the mesh to a height: it is flat in y"), std::string::npos) << e;
    e = error_of([] { parse_trajectory_csv("0,1,0,0\n0.2,0,0,+0x1p1023\n", "t.csv"); });
    EXPECT_NE(e.find("t.csv:2: z_m = 8.98847e+307: expected a finite value within +-1e+06 m"), std::string::npos) << e;
    e = error_of([] { parse_trajectory_csv("0,0,0,0\n2e9,0,0,0\n", "t.csv"); });
    EXPECT_NE(e.find("t.csv:2: time_s = 2e+09"), std::string::npos) << e;
    std::string frame = text_of(asset_dir() + "/spidar/X5.toml");
    frame.replace(frame.find("position_m = [") + 14, 7, "-1e308");  // motor 0's x, -0.0775
    e = error_of([&] { haptics::load_spidar_frame_text(frame, "f.toml"); });
    EXPECT_NE(e.find("motor[0].position_m = [-1e+308"), std::string::npos) << e;
    EXPECT_NE(e.find("within +-10 m of the frame centre"), std::string::npos) << e;
}
