#include "app/shell/frame.hpp"

#include <algorithm>

namespace oph::app {

render::OrbitCamera default_camera(const AppCore& core) {
    render::OrbitCamera c;
    const Aabb& b = core.rest_bounds_m();
    c.frame(b.lo.cast<float>(), b.hi.cast<float>());
    return c;
}

Viewport scene_viewport(int w, int h, bool panel, float panel_width_px) {
    Viewport v;
    v.x = panel ? std::min(static_cast<int>(panel_width_px), w - 1) : 0;
    v.width = std::max(1, w - v.x);
    v.height = std::max(1, h);
    return v;
}

void draw_scene(const AppCore& core, const render::ShowFlags& show, const render::OrbitCamera& camera,
                const Viewport& v, render::Renderer& renderer, render::DrawList& list) {
    core.fill_draw_list(list, show);
    renderer.draw(list, camera, v.x, v.y, v.width, v.height);
}

}  // namespace oph::app
