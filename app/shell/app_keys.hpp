// The window's keys in its tuning mode, with the habits of MuJoCo's `simulate` and Box2D's
// samples: SPACE pauses or resumes the physics, RIGHT single-steps it while paused,
// BACKSPACE resets the object to rest, F1 shows every key and mouse action, F12 saves a
// screenshot. GUI-free: the window queues the keys from GLFW's callback, the tests call it.
// (In the study mode the keys are the participant's: app/shell/study_panel.hpp.)
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "app/core/app_core.hpp"

namespace oph::app {

enum class AppKey { Space, Right, Backspace, F1, F12 };

/// What the window does beyond the core: F1 and F12.
struct KeyOutcome {
    bool toggle_help = false;
    bool screenshot = false;
    std::string error;  ///< a reset the core refused (shown in the panel)
};

/// Applies `key` to `core` (pause, step, reset) or says what the window should do.
KeyOutcome apply_app_key(AppCore& core, AppKey key);

/// Every key and mouse action with what it does, for the F1 window.
const std::vector<std::pair<std::string, std::string>>& app_key_help();

/// "op-haptics-YYYYMMDD-HHMMSS.png" for now (local time): F12's file name.
std::string screenshot_name();

}  // namespace oph::app
