#include "app/shell/snapshot_image.hpp"

#include <stdexcept>
#include <utility>

#include <imgui.h>
#include <imgui_impl_opengl3.h>

#include "app/shell/frame.hpp"
#include "render/gl.hpp"
#include "render/offscreen.hpp"
#include "render/renderer.hpp"

namespace oph::app {

namespace {

// an ImGui context for one snapshot, destroyed on every path
struct ImGuiScope {
    ImGuiScope() {
        IMGUI_CHECKVERSION();
        ImGui::CreateContext();
        ImGui::GetIO().IniFilename = nullptr;  // writes no imgui.ini
        ImGui::StyleColorsLight();
    }
    ~ImGuiScope() { ImGui::DestroyContext(); }
};

struct BackendScope {
    BackendScope() {
        if (!ImGui_ImplOpenGL3_Init("#version 330 core")) throw std::runtime_error("snapshot: the ImGui OpenGL 3 backend did not start");
    }
    ~BackendScope() { ImGui_ImplOpenGL3_Shutdown(); }
};

}  // namespace

report::Image render_snapshot(AppCore& core, const SnapshotView& view, std::unique_ptr<CompareView> compare) {
    render::OffscreenContext gl(view.width_px, view.height_px);
    render::Renderer renderer;
    render::OrbitCamera camera = default_camera(core);
    camera.yaw_rad = view.yaw_rad;
    camera.pitch_rad = view.pitch_rad;
    PanelState panel;
    panel.show = view.show;
    panel.scenes = shipped_scene_names();
    panel.compare = std::move(compare);
    if (!view.panel) panel.width_px = 0.0f;
    const bool imgui = view.panel || panel.compare;  // the compare view's plots are ImGui's
    const Viewport vp = scene_viewport(view.width_px, view.height_px, view.panel, panel.width_px,
                                       imgui ? panel.strip_px() : 0.0f);
    render::DrawList list;
    const auto scene = [&] {
        if (panel.compare)
            draw_compare_scene(*panel.compare, view.show, camera, vp, renderer, list, view.width_px, view.height_px);
        else
            draw_scene(core, view.show, camera, vp, renderer, list, view.width_px, view.height_px);
    };

    gl.begin_frame();
    if (!imgui) {
        scene();
    } else {
        ImGuiScope imgui_context;
        BackendScope backend;
        ImGuiIO& io = ImGui::GetIO();
        io.DisplaySize = ImVec2(static_cast<float>(view.width_px), static_cast<float>(view.height_px));
        io.DeltaTime = 1.0f / 60.0f;  // fixed: the same frames every time
        io.MousePos = ImVec2(-1e6f, -1e6f);
        // a few frames so the window's layout settles; the last one is drawn
        for (int f = 0; f < 3; ++f) {
            ImGui_ImplOpenGL3_NewFrame();
            ImGui::NewFrame();
            if (view.panel) draw_panel(core, panel);
            else draw_overlays(core, panel);
            ImGui::Render();
        }
        scene();
        glViewport(0, 0, view.width_px, view.height_px);
        ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
    }
    report::Image img;
    img.width = view.width_px;
    img.height = view.height_px;
    img.rgb = gl.finish_frame();
    return img;
}

std::vector<report::Image> render_shots(const std::vector<SceneShot>& shots, int width_px, int height_px) {
    render::OffscreenContext gl(width_px, height_px);
    render::Renderer renderer;
    std::vector<report::Image> images;
    for (const SceneShot& shot : shots) {
        gl.begin_frame();
        renderer.clear(width_px, height_px);
        renderer.draw(shot.list, shot.camera, 0, 0, width_px, height_px);
        report::Image img;
        img.width = width_px;
        img.height = height_px;
        img.rgb = gl.finish_frame();
        images.push_back(std::move(img));
    }
    return images;
}

}  // namespace oph::app
