// One frame of the app, shared by the window and the offscreen snapshot: the core's latest
// state copied into a draw list, drawn by the renderer beside the panel (when shown).
#pragma once

#include "app/core/app_core.hpp"
#include "app/shell/panel.hpp"
#include "render/camera.hpp"
#include "render/renderer.hpp"

namespace oph::app {

/// A camera framing the core's object from the default direction.
render::OrbitCamera default_camera(const AppCore& core);

/// The 3-D view's viewport: the whole framebuffer, or the part right of the panel.
struct Viewport {
    int x = 0, y = 0, width = 1, height = 1;
};
Viewport scene_viewport(int framebuffer_w, int framebuffer_h, bool panel, float panel_width_px);

/// Copies the core's state into `list` and draws it (no lock: the list is a copy).
void draw_scene(const AppCore& core, const render::ShowFlags& show, const render::OrbitCamera& camera,
                const Viewport& viewport, render::Renderer& renderer, render::DrawList& list);

}  // namespace oph::app
