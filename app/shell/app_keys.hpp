// The window's keys in its tuning mode, with the habits of MuJoCo's `simulate` and Box2D's
// samples: SPACE pauses or resumes the physics, RIGHT single-steps it while paused,
// BACKSPACE resets the object to rest, G lets go of the grip and takes it again (a clutch),
// F1 shows every key and mouse action, F12 saves a screenshot. GUI-free: the window queues the keys from GLFW's callback, the tests call it.
// (In the study mode the keys are the participant's: app/shell/study_panel.hpp.)
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "app/core/app_core.hpp"

namespace oph::app {

enum class AppKey { Space, Right, Backspace, G, F1, F12 };

/// What the window does beyond the core: G, F1 and F12.
struct KeyOutcome {
    bool toggle_grip = false;
    bool toggle_help = false;
    bool screenshot = false;
    std::string error;  ///< a reset the core refused (shown in the panel)
};

/// Applies `key` to `core` (pause, step, reset) or says what the window should do.
KeyOutcome apply_app_key(AppCore& core, AppKey key);

/// The mouse's hold on the grip (G): let go, the grip goes up to its home above the object
/// (no contact, no force: the object relaxes) and drags do not move it; taken again, it goes
/// back where it was let go, or stays at home when the object was loaded again meanwhile (a
/// reset, a new scene: the old place may lie inside the new object).
class GripClutch {
public:
    bool held() const { return held_; }
    /// Lets go or takes the grip of `core` (and of `also`, the compare view's other session).
    void toggle(AppCore& core, AppCore* also = nullptr);

private:
    bool held_ = true;
    Vec3 held_at_m_ = Vec3::Zero();
    long loads_at_let_go_ = 0;
};

/// Every key and mouse action with what it does, for the F1 window.
const std::vector<std::pair<std::string, std::string>>& app_key_help();

/// "op-haptics-YYYYMMDD-HHMMSS.png" for now (local time): F12's file name.
std::string screenshot_name();

}  // namespace oph::app
