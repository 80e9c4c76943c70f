// One frame of the app, shared by the window and the offscreen snapshot: the core's latest
// state copied into a draw list, drawn by the renderer beside the panel (when shown).
#pragma once

#include <utility>

#include "app/core/app_core.hpp"
#include "app/core/compare_view.hpp"
#include "app/shell/panel.hpp"
#include "render/camera.hpp"
#include "render/renderer.hpp"

namespace oph::app {

/// A camera framing the core's object from the default direction.
render::OrbitCamera default_camera(const AppCore& core);

/// The 3-D view's viewport: the whole framebuffer, or the part right of the panel, above a
/// strip of bottom_px (the plots) at the bottom.
struct Viewport {
    int x = 0, y = 0, width = 1, height = 1;
};
Viewport scene_viewport(int framebuffer_w, int framebuffer_h, bool panel, float panel_width_px, float bottom_px = 0.0f);

/// The compare view's halves of `v`: the left and the right session's viewports.
std::pair<Viewport, Viewport> compare_viewports(const Viewport& v);

/// Clears the framebuffer, then copies the core's state into `list` and draws it (no lock: the list is a copy).
void draw_scene(const AppCore& core, const render::ShowFlags& show, const render::OrbitCamera& camera,
                const Viewport& viewport, render::Renderer& renderer, render::DrawList& list, int framebuffer_w,
                int framebuffer_h);
/// The compare view: each session in its half of `viewport`, seen by one camera.
void draw_compare_scene(const CompareView& view, const render::ShowFlags& show, const render::OrbitCamera& camera,
                        const Viewport& viewport, render::Renderer& renderer, render::DrawList& list, int framebuffer_w,
                        int framebuffer_h);

}  // namespace oph::app
