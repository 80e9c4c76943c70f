// Scene files: the shipped scenes, and every kind of bad input named precisely.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "engine/scene_reader.hpp"
#include "engine/scenes.hpp"
#include "haptics/scene/haptic_scene.hpp"

namespace oph {
namespace {

namespace fs = std::filesystem;

// Writes `text` as a scene file in a fresh temporary directory next to a copy-free
// reference to the shipped meshes; returns its path.
class SceneFileTest : public ::testing::Test {
protected:
    fs::path dir;
    void SetUp() override {
        dir = fs::temp_directory_path() / ("oph_scene_" + std::to_string(::getpid()) + "_" +
                                           ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::create_directories(dir);
    }
    void TearDown() override { fs::remove_all(dir); }
    std::string write(const std::string& name, const std::string& text) {
        const fs::path p = dir / name;
        std::ofstream(p) << text;
        return p.string();
    }
    std::string mesh() const { return asset_dir() + "/meshes/box.obj"; }
    // A valid minimal scene with `extra` appended inside [[object]] or after it.
    std::string scene(const std::string& solver, const std::string& object, const std::string& tail = "") {
        return "[solver]\n" + solver + "\n[[object]]\nmesh = \"" + mesh() + "\"\n" + object +
               "\n" + tail;
    }
    // Loads the file as every program does (the engine's tables and the haptic layer's) and
    // returns the error text ("" when it loads).
    std::string error_of(const std::string& text) {
        const std::string p = write("s.toml", text);
        try {
            const haptics::HapticScene s = haptics::load_haptic_scene(p);
            build_models(s);
        } catch (const std::exception& e) {
            return e.what();
        }
        return "";
    }
};

TEST(SceneShipped, EveryShippedSceneLoadsAndBuilds) {
    const std::vector<std::string> names = shipped_scene_names();
    for (const char* expected : {"bunny", "paper-box", "bunny-soft", "box-drop", "bar-sag"})
        EXPECT_NE(std::find(names.begin(), names.end(), expected), names.end()) << expected;
    for (const std::string& n : names) {
        const haptics::HapticScene s = haptics::find_haptic_scene(n);
        EXPECT_EQ(s.name, n);
        EXPECT_FALSE(s.description.empty()) << n;
        EXPECT_NO_THROW(build_models(s)) << n;
    }
}

TEST(SceneShipped, PaperBoxIsThePapersBox) {
    const Scene s = find_scene("paper-box");
    ASSERT_EQ(s.objects.size(), 1u);
    const Model m = build_models(s).at(0);
    EXPECT_EQ(m.num_particles(), 25);
    EXPECT_EQ(m.num_vertices(), 98);
    EXPECT_DOUBLE_EQ(m.total_mass_kg, 0.008);
    EXPECT_DOUBLE_EQ(m.solver.dt_s, 0.01);
    const Aabb b = bounds(m.rest_surface.positions);
    EXPECT_NEAR(b.size().x(), 0.02, 1e-9);
    EXPECT_NEAR(b.lo.y(), 0.0, 1e-12);
    EXPECT_TRUE(m.effects.accelerations.empty());  // no gravity named: none compiled
    EXPECT_FALSE(m.effects.anchors.empty());
}

TEST_F(SceneFileTest, PoseScaleAndEffectsAreApplied) {
    const std::string p = write("ok.toml", R"(
[solver]
physics_rate_hz = 200
substeps = 2
[effects.gravity]
acceleration_mps2 = [0, -1.62, 0]
[[effects.plane]]
normal = [0, 2, 0]
offset_m = -0.5
[[object]]
mesh = ")" + mesh() + R"("
scale = [2, 1, 1]
rotation_deg = [0, 90, 0]
position_m = [1, 2, 3]
particles = 12
)");
    const Scene s = load_scene_file(p);
    const Model m = build_models(s).at(0);
    EXPECT_DOUBLE_EQ(m.solver.dt_s, 0.005);
    EXPECT_EQ(m.solver.substeps, 2);
    ASSERT_EQ(m.effects.accelerations.size(), 1u);
    EXPECT_DOUBLE_EQ(m.effects.accelerations[0].acceleration_mps2.y(), -1.62);
    ASSERT_EQ(m.effects.planes.size(), 1u);
    EXPECT_NEAR(m.effects.planes[0].normal.y(), 1.0, 1e-15);  // normalised
    // 4 cm along x, turned 90 degrees about y: 4 cm along z, centred at (1, 2, 3)
    const Aabb b = bounds(m.rest_surface.positions);
    EXPECT_NEAR(b.size().z(), 0.04, 1e-7);
    EXPECT_NEAR(b.size().x(), 0.02, 1e-7);
    EXPECT_NEAR(b.center().x(), 1.0, 1e-7);
    EXPECT_NEAR(b.center().z(), 3.0, 1e-7);
}

struct BadCase {
    const char* what;
    std::string text;
    std::vector<std::string> expected;  // every piece must appear in the message
};

TEST_F(SceneFileTest, EveryErrorNamesFileLineKeyValueAndExpectation) {
    const std::string f = (dir / "s.toml").string();
    const std::vector<BadCase> cases = {
        {"syntax", "[solver\ndt_s = 0.01\n", {f + ":1:", "TOML syntax error"}},
        {"unknown key", scene("iteratons = 5", ""), {f + ":2:", "unknown key 'solver.iteratons'", "did you mean 'solver.iterations'"}},
        {"unknown top-level", scene("", "", "[efects.gravity]\n"), {f + ":6:", "unknown key 'efects'", "did you mean 'effects'"}},
        {"wrong type", scene("iterations = \"ten\"", ""), {f + ":2:", "solver.iterations = 'ten'", "expected an integer, found a string"}},
        {"negative mass", scene("", "mass_kg = -1"), {f + ":5:", "object[0].mass_kg = -1", "must be in (0,"}},
        {"zero mass", scene("", "mass_kg = 0"), {"object[0].mass_kg = 0"}},
        {"stiffness", scene("", "stiffness = 1.5"), {f + ":5:", "object[0].stiffness = 1.5", "must be in [0, 1]"}},
        {"n_s = 0", scene("iterations = 0", ""), {f + ":2:", "solver.iterations = 0", "must be an integer in [1, 10000]"}},
        {"dt = 0", scene("dt_s = 0.0", ""), {"solver.dt_s = 0", "must be in (0, 1]"}},
        {"dt nan", scene("dt_s = nan", ""), {f + ":2:", "solver.dt_s = nan", "finite"}},
        {"too many particles", scene("", "particles = 99"), {"object[0].particles = 99", "exceeds the mesh's 98 vertices"}},
        {"insane particles", scene("", "particles = 5000000"), {"object[0].particles = 5000000", "[1, 100000]"}},
        {"missing mesh", "[[object]]\nmesh = \"nope.obj\"\n", {f + ":2:", "object[0].mesh = 'nope.obj'", "nope.obj: file not found"}},
        {"conflict dt/rate", scene("dt_s = 0.01\nphysics_rate_hz = 50", ""), {"solver.physics_rate_hz = 50", "conflicts with dt_s"}},
        {"conflict fit/scale", scene("", "fit_height_m = 0.1\nscale = 2"), {"object[0].fit_height_m = 0.1", "conflicts with scale"}},
        {"coupling kind typo", scene("", "", "[coupling]\nkind = \"contraint\"\n"), {"coupling.kind = 'contraint'", "did you mean 'constraint'"}},
        {"k_c with xpbd", scene("", "", "[coupling]\nkind = \"xpbd\"\nk_c = 0.2\n[device]\nkind = \"hand\"\n"),
         {f + ":8:", "coupling.k_c = 0.2", "conflicts with coupling.kind = 'xpbd'"}},
        {"friction order", scene("", "", "[coupling]\nkind = \"constraint\"\nfriction_static = 0.2\nfriction_dynamic = 0.5\n[device]\nkind = \"hand\"\n"),
         {"coupling.friction_dynamic = 0.5", "cannot exceed the static one"}},
        {"coupling without device", scene("", "", "[coupling]\nkind = \"constraint\"\n"), {"conflicts with device.kind = 'none'"}},
        {"mass scale 0", scene("", "", "[coupling]\nkind = \"force\"\nforce_mass_scale = 0.0\n[device]\nkind = \"hand\"\n"),
         {f + ":8:", "coupling.force_mass_scale = 0", "must be in (0, 1e+06]"}},
        {"hand keys on a path", scene("", "", "[device]\nkind = \"trajectory\"\ntrajectory = \"press\"\nhand_mass_kg = 0.02\n"),
         {"device.hand_mass_kg = 0.02", "conflicts with device.kind = 'trajectory'", "'hand', 'spidar-sim'"}},
        {"hand damping negative", scene("", "", "[device]\nkind = \"spidar-sim\"\nhand_damping_ratio = -0.1\n"),
         {f + ":8:", "device.hand_damping_ratio = -0.1", "must be in [0, 100]"}},
        {"missing trajectory", scene("", "", "[device]\nkind = \"trajectory\"\ntrajectory = \"gone.csv\"\n"),
         {"device.trajectory = 'gone.csv'", "gone.csv: trajectory file not found"}},
        {"trajectory name typo", scene("", "", "[device]\nkind = \"trajectory\"\ntrajectory = \"pres\"\n"), {"did you mean 'press'"}},
        {"anchor holds nothing", scene("", "", "[[effects.anchor]]\nposition_m = [5, 5, 5]\nradius_m = 0.001\n"),
         {"object 'object0'", "holds no particle"}},
        {"bad vector", scene("", "", "[effects.gravity]\nacceleration_mps2 = [0, -9.81]\n"),
         {"effects.gravity.acceleration_mps2 = [0, -9.81]", "three numbers"}},
        {"no objects", "[solver]\ndt_s = 0.01\n", {"at least one [[object]]"}},
    };
    for (const BadCase& c : cases) {
        const std::string e = error_of(c.text);
        ASSERT_FALSE(e.empty()) << c.what << ": no error";
        for (const std::string& piece : c.expected) EXPECT_NE(e.find(piece), std::string::npos) << c.what << ": " << e;
    }
}

TEST_F(SceneFileTest, BrokenMeshAndTrajectoryFilesAreNamed) {
    write("broken.obj", "this is not a mesh\n");
    std::string e = error_of("[[object]]\nmesh = \"broken.obj\"\n");
    EXPECT_NE(e.find("broken.obj"), std::string::npos) << e;
    EXPECT_NE(e.find("no geometry"), std::string::npos) << e;

    write("t.csv", "time_s,x_m,y_m,z_m\n0,0,0,0\n0.1,0,oops,0\n");
    e = error_of(scene("", "", "[device]\nkind = \"trajectory\"\ntrajectory = \"t.csv\"\n"));
    EXPECT_NE(e.find("t.csv:3:"), std::string::npos) << e;
    write("back.csv", "0,0,0,0\n0.2,0,0,0\n0.1,0,0,0\n");
    e = error_of(scene("", "", "[device]\nkind = \"trajectory\"\ntrajectory = \"back.csv\"\n"));
    EXPECT_NE(e.find("back.csv:3: time_s"), std::string::npos) << e;
    EXPECT_NE(e.find("does not increase"), std::string::npos) << e;
}

TEST(SceneFind, UnknownNameListsShippedScenesAndSuggests) {
    try {
        find_scene("paper-bx");
        FAIL();
    } catch (const SceneError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("unknown scene 'paper-bx'"), std::string::npos);
        EXPECT_NE(m.find("bunny-soft"), std::string::npos);
        EXPECT_NE(m.find("did you mean 'paper-box'"), std::string::npos) << m;
    }
}

TEST(SceneReader, EditDistance) {
    EXPECT_EQ(edit_distance("iteratons", "iterations"), 1);
    EXPECT_EQ(edit_distance("", "abc"), 3);
    EXPECT_EQ(edit_distance("kitten", "sitting"), 3);
    EXPECT_EQ(closest("stifness", {"mass_kg", "stiffness", "seed"}), "stiffness");
    EXPECT_EQ(closest("zzzzzz", {"mass_kg", "stiffness"}), "");
}

}  // namespace
}  // namespace oph
