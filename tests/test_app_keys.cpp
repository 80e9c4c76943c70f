// The window's keys in the tuning mode (app/shell/app_keys.hpp), on the lockstep core: SPACE
// pauses and resumes, RIGHT steps exactly once while paused and not at all while running,
// BACKSPACE puts the pressed bunny back at rest, F1 and F12 are the window's, and the help
// lists every key the window handles.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "app/core/app_core.hpp"
#include "app/shell/app_keys.hpp"
#include "tests/support/bunny_press.hpp"

namespace oph::app {
namespace {

using test::bunny_press;

TEST(AppKeys, SpacePausesRightStepsOnceBackspaceResets) {
    AppCore core(Runtime::Lockstep);
    core.set_measure_timing(false);
    core.load(bunny_press());
    core.advance(150);  // pressed in
    EXPECT_GT(core.max_surface_displacement_m(), 1e-3);
    EXPECT_FALSE(core.paused());
    apply_app_key(core, AppKey::Space);
    EXPECT_TRUE(core.paused());
    const long steps = core.physics_steps();
    core.advance(10);
    EXPECT_EQ(core.physics_steps(), steps) << "paused: no step";
    apply_app_key(core, AppKey::Right);
    EXPECT_EQ(core.physics_steps(), steps + 1) << "RIGHT: one step";
    apply_app_key(core, AppKey::Space);
    EXPECT_FALSE(core.paused());
    apply_app_key(core, AppKey::Right);
    EXPECT_EQ(core.physics_steps(), steps + 1) << "running: RIGHT does nothing";
    const KeyOutcome reset = apply_app_key(core, AppKey::Backspace);
    EXPECT_TRUE(reset.error.empty());
    EXPECT_EQ(core.physics_steps(), 0);
    EXPECT_LT(core.max_surface_displacement_m(), 1e-12) << "back at rest (round-off of the blend)";
    EXPECT_TRUE(apply_app_key(core, AppKey::F1).toggle_help);
    EXPECT_TRUE(apply_app_key(core, AppKey::F12).screenshot);
    EXPECT_FALSE(apply_app_key(core, AppKey::F12).toggle_help);
    std::set<std::string> keys;
    for (const auto& [key, what] : app_key_help()) keys.insert(key);
    for (const char* k : {"SPACE", "RIGHT", "BACKSPACE", "G", "F1", "F12", "left drag", "wheel", "right drag"})
        EXPECT_TRUE(keys.count(k)) << k;
    EXPECT_EQ(screenshot_name().rfind("op-haptics-", 0), 0u);
    EXPECT_EQ(screenshot_name().size(), std::string("op-haptics-20261217-120000.png").size());
}

// G: the grip let go lifts off the bunny (no force, the dent relaxes) and drags are the
// window's to ignore; taken again it goes back where it was and presses as before.
TEST(AppKeys, GLetsGoOfTheGripAndTakesItBackWhereItWas) {
    AppCore core(Runtime::Lockstep);
    core.set_measure_timing(false);
    AppParams p = AppCore::defaults_for("bunny");
    p.device = "hand";  // the simulated hand follows the mouse's target
    core.load(p);
    const Vec3 pressed = core.grip_home_m() - Vec3(0.0, 0.016, 0.0);  // 6 mm into the top
    core.mouse_target().set(pressed);
    core.advance(100);
    const double held_force = core.plots().force_N.latest();
    ASSERT_GT(held_force, 0.1) << "pressing";
    GripClutch grip;
    AppCore other(Runtime::Lockstep);
    other.load(p);
    EXPECT_TRUE(apply_app_key(core, AppKey::G).toggle_grip);
    grip.toggle(core, &other);
    EXPECT_FALSE(grip.held());
    EXPECT_EQ(core.mouse_target().get(), core.grip_home_m());
    EXPECT_EQ(other.mouse_target().get(), core.grip_home_m()) << "both sessions of a compare view";
    core.advance(100);
    EXPECT_LT(core.plots().force_N.latest(), 1e-9) << "let go: no force";
    EXPECT_LT(core.max_surface_displacement_m(), 0.5e-3) << "the dent relaxed";
    grip.toggle(core, &other);
    EXPECT_TRUE(grip.held());
    EXPECT_EQ(core.mouse_target().get(), pressed);
    core.advance(100);
    EXPECT_NEAR(core.plots().force_N.latest(), held_force, 0.1 * held_force) << "pressing again as before";
    // let go, reset (the object loaded again), take: the grip stays at home, not in the object
    grip.toggle(core);
    core.reset();
    grip.toggle(core);
    EXPECT_EQ(core.mouse_target().get(), core.grip_home_m());
}

}  // namespace
}  // namespace oph::app
