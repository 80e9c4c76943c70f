// Tool files and a scene's [tool] table (haptics/tool/tool.hpp): what they hold, and errors
// that name the file, the line and the field.
#include <gtest/gtest.h>

#include <limits>

#include "engine/scenes.hpp"
#include "haptics/scene/haptic_scene.hpp"
#include "haptics/tool/tool.hpp"

namespace oph::haptics {
namespace {

std::string error_of(const std::string& text) {
    try {
        parse_tool_text(text, "t.toml");
    } catch (const SceneError& e) {
        return e.what();
    }
    return "";
}

TEST(ToolFile, ReadsCapsulesAndSpheresInTheGripsFrame) {
    const ToolDesc t = parse_tool_text(
        "name = \"fork\"\n[[capsule]]\na_m = [0, 0, 0]\nb_m = [0, -0.06, 0]\nradius_m = 0.002\n"
        "[[sphere]]\ncentre_m = [0, -0.065, 0]\nradius_m = 0.003\n",
        "t.toml");
    EXPECT_EQ(t.name, "fork");
    ASSERT_EQ(t.parts.size(), 2u);
    EXPECT_FALSE(t.parts[0].sphere());
    EXPECT_TRUE(t.parts[1].sphere());
    EXPECT_EQ(t.parts[1].a_m, Vec3(0, -0.065, 0));
    EXPECT_NEAR(t.extent_m(), 0.068, 1e-15);
    EXPECT_FALSE(t.three_dof());
    EXPECT_EQ(tool_problem(t), "");
    EXPECT_NEAR(t.reach_below_grip_m(0.001), 0.068, 1e-15) << "the sphere's bottom, 65 + 3 mm below the grip";
    EXPECT_EQ(t.pop_through_radius_m(0.001), std::numeric_limits<double>::infinity()) << "not counted for a tool";
    EXPECT_NEAR(builtin_capsule().reach_below_grip_m(0.001), 0.003, 1e-15) << "flat along x: its radius";
    EXPECT_EQ(ToolDesc{}.reach_below_grip_m(0.0015), 0.0015) << "the built-in sphere: the proxy radius";
    EXPECT_EQ(ToolDesc{}.pop_through_radius_m(0.0015), 0.0015);
}

TEST(ToolFile, ErrorsNameTheFileLineAndField) {
    EXPECT_NE(error_of("[[capsule]]\na_m = [0, 0, 0]\nb_m = [0, 0.01, 0]\nradius_m = -0.001\n").find("t.toml:4"),
              std::string::npos);
    EXPECT_NE(error_of("[[capsule]]\na_m = [0, 0, 0]\nb_m = [0, 0.01, 0]\nradius_m = -0.001\n").find("capsule[0].radius_m"),
              std::string::npos);
    EXPECT_NE(error_of("[[sphere]]\ncentre_m = [0, 0.5, 0]\nradius_m = 0.001\n").find("centre_m"), std::string::npos);
    EXPECT_NE(error_of("[[sphere]]\ncentre_m = [0, 0, 0]\nradius_m = 0.001\nradius = 2\n").find("radius"), std::string::npos);
    EXPECT_NE(error_of("name = \"empty\"\n").find("at least one"), std::string::npos);
    std::string many;
    for (int i = 0; i < 33; ++i) many += "[[sphere]]\ncentre_m = [0, 0, 0]\nradius_m = 0.001\n";
    EXPECT_NE(error_of(many).find("at most 32"), std::string::npos);
    try {
        resolve_tool("capsul");
        FAIL();
    } catch (const SceneError& e) {
        EXPECT_NE(std::string(e.what()).find("did you mean 'capsule'"), std::string::npos) << e.what();
    }
}

TEST(ToolFile, ASceneNamesItsToolOnce) {
    const std::string base = "[scene]\nname = \"t\"\n[[object]]\nmesh = \"" + std::string(OPH_ASSET_DIR) +
                             "/meshes/box.obj\"\nparticles = 8\n[device]\nkind = \"trajectory\"\ntrajectory = \"press\"\n";
    const HapticScene s = load_haptic_scene_text(base + "[tool]\nbuiltin = \"capsule\"\n", "/tmp/t.toml");
    EXPECT_EQ(s.tool.name, "capsule");
    const HapticScene inl = load_haptic_scene_text(
        base + "[tool]\n[[tool.sphere]]\ncentre_m = [0, -0.01, 0]\nradius_m = 0.002\n", "/tmp/t.toml");
    ASSERT_EQ(inl.tool.parts.size(), 1u);
    EXPECT_FALSE(inl.tool.three_dof());  // off the grip: turning it moves it
    try {
        load_haptic_scene_text(base + "[tool]\nbuiltin = \"capsule\"\nfile = \"x.toml\"\n", "/tmp/t.toml");
        FAIL();
    } catch (const SceneError& e) {
        EXPECT_NE(std::string(e.what()).find("exactly one of"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace oph::haptics
