// The app tests' scripted press: the bunny pressed 15 mm on its back (10 mm along x from the
// centre of its bounds, away from the ears), played exactly by the trajectory device.
#pragma once

#include "app/core/app_core.hpp"

namespace oph::test {

inline app::AppParams bunny_press() {
    app::AppParams p = app::AppCore::defaults_for("bunny");
    p.device = "trajectory";
    p.trajectory = "press";
    p.press_depth_m = 0.015;
    p.press_at = true;
    p.press_at_xz_m[0] = 0.010;  // on the back, away from the ears
    return p;
}

}  // namespace oph::test
