#include "app/shell/frame.hpp"

#include <algorithm>

namespace oph::app {

render::OrbitCamera default_camera(const AppCore& core) {
    render::OrbitCamera c;
    const Aabb& b = core.rest_bounds_m();
    c.frame(b.lo.cast<float>(), b.hi.cast<float>());
    return c;
}

Viewport scene_viewport(int w, int h, bool panel, float panel_width_px, float bottom_px) {
    Viewport v;
    v.x = panel ? std::min(static_cast<int>(panel_width_px), w - 1) : 0;
    v.width = std::max(1, w - v.x);
    v.y = std::clamp(static_cast<int>(bottom_px), 0, std::max(0, h - 1));
    v.height = std::max(1, h - v.y);
    return v;
}

std::pair<Viewport, Viewport> compare_viewports(const Viewport& v) {
    Viewport a = v, b = v;
    a.width = std::max(1, v.width / 2 - 1);  // a 2-pixel gutter between the halves
    b.x = v.x + v.width / 2 + 1;
    b.width = std::max(1, v.x + v.width - b.x);
    return {a, b};
}

void draw_scene(const AppCore& core, const render::ShowFlags& show, const render::OrbitCamera& camera,
                const Viewport& v, render::Renderer& renderer, render::DrawList& list, int fw, int fh) {
    renderer.clear(fw, fh);
    core.fill_draw_list(list, show);
    renderer.draw(list, camera, v.x, v.y, v.width, v.height);
}

}  // namespace oph::app

namespace oph::app {

void draw_compare_scene(const CompareView& view, const render::ShowFlags& show, const render::OrbitCamera& camera,
                        const Viewport& v, render::Renderer& renderer, render::DrawList& list, int fw, int fh) {
    renderer.clear(fw, fh);
    const auto [a, b] = compare_viewports(v);
    view.left().fill_draw_list(list, show);
    renderer.draw(list, camera, a.x, a.y, a.width, a.height);
    view.right().fill_draw_list(list, show);
    renderer.draw(list, camera, b.x, b.y, b.width, b.height);
}

}  // namespace oph::app
