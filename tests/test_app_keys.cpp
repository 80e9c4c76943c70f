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
    for (const char* k : {"SPACE", "RIGHT", "BACKSPACE", "F1", "F12", "left drag", "wheel", "right drag"})
        EXPECT_TRUE(keys.count(k)) << k;
    EXPECT_EQ(screenshot_name().rfind("op-haptics-", 0), 0u);
    EXPECT_EQ(screenshot_name().size(), std::string("op-haptics-20261217-120000.png").size());
}

}  // namespace
}  // namespace oph::app
