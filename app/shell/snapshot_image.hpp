// The offscreen snapshot: the app's frame (scene, and the panel when asked) rendered through
// OSMesa into an RGB image. Deterministic: the same core state gives the same bytes.
#pragma once

#include <memory>
#include <vector>

#include "app/core/app_core.hpp"
#include "app/core/compare_view.hpp"
#include "app/report/png.hpp"
#include "render/camera.hpp"
#include "render/draw_list.hpp"

namespace oph::app {

struct SnapshotView {
    int width_px = 640;
    int height_px = 480;
    bool panel = false;       ///< draw the ImGui panel at the left, the scene beside it
    render::ShowFlags show;
    float yaw_rad = 0.6f;     ///< orbit camera direction (render::OrbitCamera)
    float pitch_rad = 0.45f;
};

/// Renders `core`'s current state; with `compare` (open on `core`), the compare view: both
/// sessions side by side and their shared plots. Throws std::runtime_error when no offscreen
/// context can be made or the shaders do not build.
report::Image render_snapshot(AppCore& core, const SnapshotView& view, std::unique_ptr<CompareView> compare = nullptr);

/// A command's own scene to render: what to draw and from where.
struct SceneShot {
    render::DrawList list;
    render::OrbitCamera camera;
};
/// Each shot rendered offscreen at width x height pixels into an image of its own (one
/// offscreen context for all). Deterministic; throws as render_snapshot does.
std::vector<report::Image> render_shots(const std::vector<SceneShot>& shots, int width_px, int height_px);

}  // namespace oph::app
