// The live tuning panel (Dear ImGui, no GL): every control goes through AppCore::apply(),
// the one parameter-change path, so the window, the snapshot and the tests change the
// simulation the same way. Draws into the current ImGui frame.
#pragma once

#include <string>
#include <vector>

#include <memory>

#include "app/core/app_core.hpp"
#include "app/core/compare_view.hpp"
#include "app/lessons/lesson.hpp"
#include "app/shell/plot_strip.hpp"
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
    PlotStripState strip;             ///< the live plots along the view's bottom
    /// The compare view (nullptr: off): this core on the left, a second on the right.
    std::unique_ptr<CompareView> compare;
    std::string compare_spec = "force,constraint";  ///< the panel's field (compare_view.hpp)
    std::string dropped_dir;          ///< where a dropped mesh's scene goes ("" = the default)
    bool grip_let_go = false;         ///< G let go of the grip (said over the view)
    /// The height the strip takes from the view (0 when hidden).
    float strip_px() const { return strip.shown ? strip.height_px : 0.0f; }
};

/// Opens the compare view of `spec` on `core` (and shows the springs); a refusal is put in
/// last_error and the view stays as it was. True when it opened.
bool open_compare(AppCore& core, PanelState& state, const std::string& spec);

/// Builds the panel window (ImGui::NewFrame must have been called). Changes go to `core`.
void draw_panel(AppCore& core, PanelState& state);

/// What is drawn over the view (draw_panel draws it too): the plot strip (the compare view's
/// when open, with each half's name), the displacement colour bar and the marks' legend.
void draw_overlays(const AppCore& core, PanelState& state);

/// A file dropped on the window: a scene (.toml) loads through the change path (a refusal
/// is shown in the panel); a mesh loads as a scene of its own (app/shell/dropped_mesh.hpp);
/// anything else is named and refused. True when it loaded.
bool load_dropped(AppCore& core, PanelState& state, const std::string& path);

}  // namespace oph::app
