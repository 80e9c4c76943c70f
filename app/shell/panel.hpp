// The live tuning panel (Dear ImGui, no GL): every control goes through AppCore::apply(),
// the one parameter-change path, so the window, the snapshot and the tests change the
// simulation the same way. Draws into the current ImGui frame.
#pragma once

#include <string>
#include <vector>

#include "app/core/app_core.hpp"
#include "app/lessons/lesson.hpp"
#include "render/draw_list.hpp"

namespace oph::app {

struct PanelState {
    render::ShowFlags show;
    std::vector<std::string> scenes;  ///< the scene picker's entries (shipped scenes)
    std::vector<std::string> recent;  ///< the scenes last loaded, newest first (RecentScenes)
    std::string last_error;           ///< the last rejected change, shown in red
    double frame_ms = 0.0;            ///< the window's frame time (0: not shown)
    double render_ms = 0.0;           ///< of which drawing the scene
    float width_px = 380.0f;          ///< the panel's width, docked at the left
    std::vector<Lesson> lessons;      ///< the Lessons section's tours (shipped_lessons())
    int lesson = 0, step = -1;        ///< the chosen lesson; its step shown (-1: not begun)
};

/// Builds the panel window (ImGui::NewFrame must have been called). Changes go to `core`.
void draw_panel(AppCore& core, PanelState& state);

/// A file dropped on the window: a scene (.toml) loads through the change path (a refusal
/// is shown in the panel); anything else is named and refused. True when it loaded.
bool load_dropped(AppCore& core, PanelState& state, const std::string& path);

}  // namespace oph::app
