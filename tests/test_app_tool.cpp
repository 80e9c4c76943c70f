// A 6-DOF tool in the app (issue 17): the app's core holds the tool the panel picks, draws it
// at the proxy's pose and the device's, and the mouse's orientation (the window's shift drag)
// turns it, against a restoring torque. Lockstep: deterministic.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <unistd.h>
#include <stdexcept>
#include <thread>

#include "app/core/app_core.hpp"
#include "engine/scenes.hpp"
#include "haptics/session/session.hpp"

namespace {

using namespace oph;
using app::AppCore;
using app::AppParams;
using app::Applied;
using app::Runtime;

Vec3 v3(const render::F3& f) { return Vec3(f[0], f[1], f[2]); }

// distance from p to the segment a-b (m)
double to_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
    const Vec3 d = b - a;
    const double s = std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
    return (p - (a + s * d)).norm();
}

// the closest surface vertex of `list` to the capsule c, less its radius (m): < 0 inside
double clearance(const render::DrawList& list, const render::Capsule& c) {
    double best = 1e300;
    for (std::size_t i = 0; i < list.vertex_count(); ++i) {
        const Vec3 v(list.surface_positions_m[3 * i], list.surface_positions_m[3 * i + 1], list.surface_positions_m[3 * i + 2]);
        best = std::min(best, to_segment(v, v3(c.a_m), v3(c.b_m)) - c.radius_m);
    }
    return best;
}

AppParams pressed_capsule() {
    AppParams p = AppCore::defaults_for("paper-box");
    p.device = "trajectory";
    p.trajectory = "press";
    p.press_depth_m = 0.003;
    p.tool = "capsule";
    return p;
}

TEST(AppTool, APressedCapsuleIsDrawnOutsideTheSurfaceAtTheProxyAndInsideItAtTheDevice) {
    AppCore core(Runtime::Lockstep);
    core.set_measure_timing(false);
    core.load(pressed_capsule());
    ASSERT_EQ(core.tool().name, "capsule");
    core.advance(150);  // 1.5 s at 100 Hz: the press is held
    ASSERT_TRUE(core.in_contact());
    render::DrawList list;
    core.fill_draw_list(list, render::ShowFlags{});
    ASSERT_EQ(list.tool_at_proxy.size(), 1u);
    ASSERT_EQ(list.tool_at_device.size(), 1u);
    const render::Capsule& at_proxy = list.tool_at_proxy[0];
    const render::Capsule& at_device = list.tool_at_device[0];
    EXPECT_NEAR((v3(at_proxy.b_m) - v3(at_proxy.a_m)).norm(), 0.030, 1e-6) << "the built-in stylus is 30 mm";
    EXPECT_NEAR(at_proxy.radius_m, 0.003, 1e-9);
    EXPECT_LT((0.5 * (v3(at_proxy.a_m) + v3(at_proxy.b_m)) - v3(list.proxy_m)).norm(), 1e-6) << "centred on the grip";
    EXPECT_LT((0.5 * (v3(at_device.a_m) + v3(at_device.b_m)) - v3(list.device_m)).norm(), 1e-6);
    // the proxy rests on the dented top (within the tool proxy's skin); the device is pressed in
    EXPECT_GT(clearance(list, at_proxy), -2e-4);
    EXPECT_LT(clearance(list, at_device), -1e-3);
    EXPECT_GT(list.proxy_m[1] - list.device_m[1], 1e-3f);
}

// A scene that is refused (here its device) leaves everything of the running one: its [tool]
// too, so a later rebuild (a new press depth) still holds the running scene's tool. And a new
// scene keeps the tool the user picked, where the user picked one.
TEST(AppTool, ARefusedSceneLeavesTheRunningToolAndANewSceneKeepsThePickedOne) {
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("oph_app_tool_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    const std::string box = std::string(OPH_ASSET_DIR) + "/meshes/box.obj";
    const std::string scene = (dir / "capsule-box.toml").string();
    std::ofstream(scene) << "[scene]\nname = \"capsule-box\"\n[[object]]\nname = \"box\"\nmesh = \"" << box
                         << "\"\nfit_height_m = 0.02\nparticles = 25\n[tool]\nbuiltin = \"capsule\"\n";
    AppCore core(Runtime::Lockstep);
    AppParams p = pressed_capsule();
    p.tool.clear();  // the paper box's own: the sphere
    core.load(p);
    ASSERT_TRUE(core.tool().three_dof());
    AppParams other = AppCore::defaults_for(scene);
    other.device = "no-such-device";
    EXPECT_THROW(core.load(other), std::invalid_argument);
    EXPECT_TRUE(core.tool().three_dof()) << "the running session's tool";
    const std::string no_mesh = (dir / "no-mesh.toml").string();  // refused while its world is made
    std::ofstream(no_mesh) << "[scene]\nname = \"no-mesh\"\n[[object]]\nname = \"box\"\nmesh = \"" << box
                           << ".missing\"\nparticles = 25\n[tool]\nbuiltin = \"capsule\"\n";
    AppParams missing = p;
    missing.scene = no_mesh;
    EXPECT_ANY_THROW(core.load(missing));
    AppParams deeper = p;
    deeper.press_depth_m = 0.004;
    EXPECT_EQ(core.apply(deeper), Applied::Rebuilt);
    EXPECT_TRUE(core.tool().three_dof()) << "the rebuild takes the running scene's [tool], not the refused one's";
    other.device = "trajectory";
    core.load(other);
    EXPECT_EQ(core.tool().name, "capsule") << "the new scene's [tool]";

    AppParams picked = p;
    picked.tool = "capsule";
    core.load(picked);
    AppParams next = core.params();
    next.scene = "bunny";
    EXPECT_EQ(core.apply(next), Applied::Rebuilt);
    EXPECT_EQ(core.params().tool, "capsule") << "the user's pick stays across scenes";
    EXPECT_EQ(core.tool().name, "capsule");
    std::filesystem::remove_all(dir);
}

TEST(AppTool, TheSphereDrawsNoToolAndANewToolRestartsTheSessionOrIsRefusedByName) {
    AppCore core(Runtime::Lockstep);
    AppParams p = pressed_capsule();
    p.tool.clear();  // the scene's: the paper box names none, so the 3-DOF sphere
    core.load(p);
    EXPECT_TRUE(core.tool().three_dof());
    core.advance(5);
    render::DrawList list;
    core.fill_draw_list(list, render::ShowFlags{});
    EXPECT_TRUE(list.tool_at_proxy.empty());
    EXPECT_TRUE(list.tool_at_device.empty());

    const long generation = core.generation();
    p.tool = "capsule";
    EXPECT_EQ(core.apply(p), Applied::Rebuilt);
    EXPECT_EQ(core.generation(), generation + 1);
    EXPECT_FALSE(core.tool().three_dof());
    core.advance(5);
    core.fill_draw_list(list, render::ShowFlags{});
    EXPECT_EQ(list.tool_at_proxy.size(), 1u);

    AppParams bad = p;
    bad.tool = "/nonexistent/stylus.toml";
    try {
        core.apply(bad);
        ADD_FAILURE() << "a tool file that is not there must be refused";
    } catch (const SceneError& e) {
        EXPECT_NE(std::string(e.what()).find("stylus.toml"), std::string::npos) << e.what();
    }
    EXPECT_EQ(core.params().tool, "capsule");
    EXPECT_EQ(core.tool().name, "capsule") << "the running tool stays";
    AppParams stiff = p;
    stiff.coupling.k_t_Nm_per_rad = 0.0;  // a tool's rotational spring must be > 0
    try {
        core.apply(stiff);
        ADD_FAILURE() << "k_t = 0 must be refused for a 6-DOF tool";
    } catch (const ModelError& e) {
        EXPECT_NE(std::string(e.what()).find("k_t_Nm_per_rad"), std::string::npos) << e.what();
    }
    EXPECT_EQ(core.params().coupling.k_t_Nm_per_rad, p.coupling.k_t_Nm_per_rad);
    AppParams turned = p;
    turned.coupling.k_t_Nm_per_rad = 0.05;
    EXPECT_EQ(core.apply(turned), Applied::Live) << "k_t goes into the running session";
}

// The window's shift drag sets the mouse target's orientation; the simulated hand holds the
// grip there. In the air the proxy turns with it and nothing is felt; pressed onto the box
// and tipped, the proxy stays flatter than the grip and the torque restores (opposes the tip).
TEST(AppTool, TurningTheMouseTurnsTheGripAndATippedCapsuleFeelsARestoringTorque) {
    for (const CouplingDesc::Kind kind : {CouplingDesc::Kind::HapticConstraint, CouplingDesc::Kind::ForceBased}) {
        AppCore core(Runtime::Lockstep);
        core.set_measure_timing(false);
        AppParams p = AppCore::defaults_for("paper-box");
        p.device = "hand";
        p.tool = "capsule";
        p.coupling.kind = kind;
        core.load(p);
        const Quat tip(Eigen::AngleAxisd(0.1, Vec3::UnitZ()));  // the +x end up, the -x end down
        core.mouse_target().set_orientation(tip);
        core.advance(20);
        EXPECT_LT(core.device_orientation().angularDistance(tip), 1e-12) << "the hand holds the grip at the target";
        EXPECT_LT(core.proxy_orientation().angularDistance(tip), 1e-6) << "free: the proxy turns with it";
        EXPECT_LT(core.torque_Nm().norm(), 1e-9) << "free: nothing felt";

        core.mouse_target().set_orientation(Quat::Identity());
        core.mouse_target().set(haptics::top_of(core.object().model) - Vec3(0.0, 0.002, 0.0));
        core.advance(100);
        ASSERT_TRUE(core.in_contact());
        core.mouse_target().set_orientation(tip);
        core.advance(50);
        ASSERT_TRUE(core.in_contact());
        const Vec3 tau = core.torque_Nm();
        const double proxy_tip = 2.0 * std::atan2(core.proxy_orientation().z(), core.proxy_orientation().w());
        EXPECT_LT(tau.z(), -1e-3) << "restoring: against the tip (N m)";
        EXPECT_LT(proxy_tip, 0.09) << "the box holds the proxy flatter than the grip";
        std::printf("coupling %d: tipped 0.1 rad, proxy %.4f rad, torque %.4f N m\n", static_cast<int>(kind), proxy_tip,
                    tau.z());
    }
}

}  // namespace

namespace {

// The window's runtime: the shift drag's orientation crosses to the real 1 kHz thread through
// the mouse target's sequence lock, and the simulated SPIDAR-G6's hand turns the grip there
// (its rotational spring, 177 rad/s); the tool's proxy turns with it in the air. Polled with a
// deadline, so it holds beside busy loops.
TEST(AppTool, ThreadedTheMouseTurnReachesTheHapticThreadAndTheSpidarGripTurns) {
    AppCore core(Runtime::Threaded);
    AppParams p = AppCore::defaults_for("paper-box");
    p.tool = "capsule";  // the default device: the simulated SPIDAR-G6 on the mouse
    core.load(p);
    const Quat turn(Eigen::AngleAxisd(0.5, Vec3::UnitY()));
    core.mouse_target().set_orientation(turn);
    using clock = std::chrono::steady_clock;
    const auto deadline = clock::now() + std::chrono::seconds(5);
    double grip_off = 1.0, proxy_off = 1.0;
    render::DrawList list;
    while (clock::now() < deadline && !(grip_off < 0.01 && proxy_off < 0.01)) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        core.poll();
        grip_off = core.device_orientation().angularDistance(turn);
        proxy_off = core.proxy_orientation().angularDistance(turn);
    }
    EXPECT_LT(grip_off, 0.01) << "the grip's pose, read back through the strings (rad)";
    EXPECT_LT(proxy_off, 0.01) << "free: the tool's proxy turns with it (rad)";
    core.fill_draw_list(list, render::ShowFlags{});
    ASSERT_EQ(list.tool_at_proxy.size(), 1u);
    const Vec3 axis = (v3(list.tool_at_proxy[0].b_m) - v3(list.tool_at_proxy[0].a_m)).normalized();
    EXPECT_NEAR(axis.dot(turn * Vec3::UnitX()), 1.0, 1e-3) << "drawn turned";
}

}  // namespace
