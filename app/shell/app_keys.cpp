#include "app/shell/app_keys.hpp"

#include <ctime>
#include <exception>

namespace oph::app {

KeyOutcome apply_app_key(AppCore& core, AppKey key) {
    KeyOutcome out;
    switch (key) {
        case AppKey::Space: core.set_paused(!core.paused()); break;
        case AppKey::Right:
            if (core.paused()) core.single_step();  // running: the physics steps by itself
            break;
        case AppKey::Backspace:
            try {
                core.reset();
            } catch (const std::exception& e) {
                out.error = e.what();
            }
            break;
        case AppKey::G: out.toggle_grip = true; break;
        case AppKey::F1: out.toggle_help = true; break;
        case AppKey::F12: out.screenshot = true; break;
    }
    return out;
}

const std::vector<std::pair<std::string, std::string>>& app_key_help() {
    static const std::vector<std::pair<std::string, std::string>> help{
        {"SPACE", "pause or resume the physics (the haptic loop goes on)"},
        {"RIGHT", "one physics step, while paused"},
        {"BACKSPACE", "reset: the object back at rest"},
        {"G", "let go of the grip (it lifts off: no force) or take it again where it was"},
        {"F1", "this help"},
        {"F12", "save a screenshot (op-haptics-DATE-TIME.png, in the current folder)"},
        {"left drag", "move the grip in the view plane"},
        {"shift + left drag", "turn the grip (a 6-DOF tool turns with it)"},
        {"wheel", "move the grip in depth"},
        {"right drag", "orbit the camera"},
        {"ctrl + wheel", "zoom"},
    };
    return help;
}

void GripClutch::toggle(AppCore& core, AppCore* also) {
    held_ = !held_;
    Vec3 to = held_at_m_;
    if (!held_) {
        held_at_m_ = core.mouse_target().get();
        loads_at_let_go_ = core.loads();
        to = core.grip_home_m();
    } else if (core.loads() != loads_at_let_go_) {
        to = core.grip_home_m();  // loaded again: the old place belongs to the old object
    }
    core.mouse_target().set(to);
    if (also) also->mouse_target().set(to);
}

std::string screenshot_name() {
    const std::time_t t = std::time(nullptr);
    std::tm tm{};
    localtime_r(&t, &tm);
    char buf[64];
    std::strftime(buf, sizeof buf, "op-haptics-%Y%m%d-%H%M%S.png", &tm);
    return buf;
}

}  // namespace oph::app
