// op-haptics: the interactive app. A GLFW window with the OpenGL 3.3 core renderer and the
// Dear ImGui tuning panel; the simulation runs in haptics::ThreadedSession (a paced 1 kHz
// haptic thread and a physics thread) and the window draws a copied draw list, so drawing
// never holds up the haptic loop. The mouse drives the simulated hand: a left drag moves the
// grip in the camera plane, the wheel moves it in depth.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>

#include <GLFW/glfw3.h>
#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>

#include "app/core/app_core.hpp"
#include "app/report/png.hpp"
#include "app/shell/frame.hpp"
#include "app/shell/panel.hpp"
#include "render/gl.hpp"

namespace {

using oph::Vec3;

struct Options {
    std::string scene = "bunny";
    long frames = -1;        ///< exit after this many frames (-1: until closed)
    std::string screenshot;  ///< write the last frame here (PNG)
    int width = 1280, height = 800;
};

void print_help() {
    std::printf(
        "usage: op-haptics [--scene NAME|FILE] [--size WxH] [--frames N] [--screenshot FILE.png]\n"
        "\n"
        "The interactive app: the scene (default: bunny) with the live tuning panel. Mouse in the\n"
        "view: left drag moves the grip in the view plane, the wheel moves it in depth, right drag\n"
        "orbits, ctrl+wheel zooms. --frames N exits after N frames, --screenshot writes the last.\n"
        "Needs a display: with none, run it under Xvfb (xvfb-run -a -s '-screen 0 1280x800x24'\n"
        "op-haptics) or render offscreen with 'op-haptics-cli snapshot --scene bunny --out f.png'.\n");
}

const char* kNoDisplay =
    "op-haptics: no display (%s).\n"
    "  Render offscreen instead:  op-haptics-cli snapshot --scene bunny --panel --out bunny.png\n"
    "  or run the window under Xvfb:  xvfb-run -a -s '-screen 0 1280x800x24' op-haptics\n";

std::string glfw_error;
void on_glfw_error(int code, const char* what) { glfw_error = std::to_string(code) + ": " + what; }

bool parse(int argc, char** argv, Options& o) {
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        const auto value = [&]() -> std::string {
            if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
            return argv[++i];
        };
        if (a == "--help" || a == "-h") {
            print_help();
            return false;
        } else if (a == "--scene") {
            o.scene = value();
        } else if (a == "--frames") {
            const std::string v = value();
            char* end = nullptr;
            o.frames = std::strtol(v.c_str(), &end, 10);
            if (*end != '\0' || o.frames < 1) throw std::invalid_argument("--frames = '" + v + "': expected a count >= 1");
        } else if (a == "--screenshot") {
            o.screenshot = value();
        } else if (a == "--size") {
            const std::string v = value();
            if (std::sscanf(v.c_str(), "%dx%d", &o.width, &o.height) != 2 || o.width < 320 || o.height < 240 ||
                o.width > 8192 || o.height > 8192)
                throw std::invalid_argument("--size = '" + v + "': expected WxH, at least 320x240");
        } else {
            throw std::invalid_argument("unknown option '" + a + "' (see --help)");
        }
    }
    return true;
}

void write_screenshot(const std::string& path, int w, int h) {
    oph::report::Image img = oph::report::make_image(w, h);
    std::vector<std::uint8_t> rows(img.rgb.size());
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadBuffer(GL_BACK);
    glReadPixels(0, 0, w, h, GL_RGB, GL_UNSIGNED_BYTE, rows.data());
    const std::size_t stride = 3 * static_cast<std::size_t>(w);
    for (int y = 0; y < h; ++y)
        std::memcpy(img.rgb.data() + static_cast<std::size_t>(y) * stride,
                    rows.data() + static_cast<std::size_t>(h - 1 - y) * stride, stride);
    oph::report::write_png(img, path);
}

// keeps the grip target within reach of the object: its rest bounds grown by one diagonal
Vec3 clamp_target(const Vec3& p, const oph::Aabb& b) {
    const Vec3 pad = Vec3::Constant(b.diagonal());
    return p.cwiseMax(b.lo - pad).cwiseMin(b.hi + pad);
}

int run(const Options& opt) {
    oph::app::AppCore core(oph::app::Runtime::Threaded);
    core.load(oph::app::AppCore::defaults_for(opt.scene));  // before the window: a bad scene fails fast

    glfwSetErrorCallback(on_glfw_error);
    if (!glfwInit()) {
        std::fprintf(stderr, kNoDisplay, ("GLFW could not start: " + glfw_error).c_str());
        return 2;
    }
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    glfwWindowHint(GLFW_SAMPLES, 4);
    GLFWwindow* window = glfwCreateWindow(opt.width, opt.height, "op-haptics", nullptr, nullptr);
    if (!window) {
        std::fprintf(stderr, kNoDisplay, ("no OpenGL 3.3 core window: " + glfw_error).c_str());
        glfwTerminate();
        return 2;
    }
    glfwMakeContextCurrent(window);
    glfwSwapInterval(1);

    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr;
    ImGui::StyleColorsLight();
    ImGui_ImplGlfw_InitForOpenGL(window, true);
    ImGui_ImplOpenGL3_Init("#version 330 core");

    int status = 0;
    {
        oph::render::Renderer renderer;
        oph::render::OrbitCamera camera = oph::app::default_camera(core);
        oph::app::PanelState panel;
        panel.scenes = oph::shipped_scene_names();
        oph::render::DrawList list;
        std::string shown_scene = core.params().scene;
        using clock = std::chrono::steady_clock;
        auto last = clock::now();
        double frame_sum_ms = 0.0, scene_sum_ms = 0.0, scene_max_ms = 0.0;
        long timed = 0;
        for (long frame = 0; !glfwWindowShouldClose(window) && (opt.frames < 0 || frame < opt.frames); ++frame) {
            glfwPollEvents();
            core.poll();
            if (core.params().scene != shown_scene) {  // a new scene: frame it
                shown_scene = core.params().scene;
                camera = oph::app::default_camera(core);
            }
            ImGui_ImplOpenGL3_NewFrame();
            ImGui_ImplGlfw_NewFrame();
            ImGui::NewFrame();
            oph::app::draw_panel(core, panel);

            int ww = 1, wh = 1, fw = 1, fh = 1;
            glfwGetWindowSize(window, &ww, &wh);
            glfwGetFramebufferSize(window, &fw, &fh);
            if (!io.WantCaptureMouse) {
                const float dx = io.MouseDelta.x, dy = io.MouseDelta.y;
                Vec3 target = core.mouse_target().get();
                bool moved = false;
                if (ImGui::IsMouseDragging(ImGuiMouseButton_Left, 0.0f) && (dx != 0.0f || dy != 0.0f)) {
                    target += camera.drag_displacement(dx, dy, static_cast<float>(wh)).cast<double>();
                    moved = true;
                }
                if (ImGui::IsMouseDragging(ImGuiMouseButton_Right, 0.0f)) camera.orbit(dx, dy);
                if (io.MouseWheel != 0.0f) {
                    if (io.KeyCtrl) {
                        camera.zoom(io.MouseWheel);
                    } else {
                        target += camera.wheel_displacement(io.MouseWheel).cast<double>();
                        moved = true;
                    }
                }
                if (moved) core.mouse_target().set(clamp_target(target, core.rest_bounds_m()));
            }
            ImGui::Render();

            const float scale = static_cast<float>(fw) / static_cast<float>(std::max(ww, 1));
            const oph::app::Viewport vp = oph::app::scene_viewport(fw, fh, true, panel.width_px * scale);
            const auto t0 = clock::now();
            oph::app::draw_scene(core, panel.show, camera, vp, renderer, list);
            const auto t1 = clock::now();
            glViewport(0, 0, fw, fh);
            ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
            if (!opt.screenshot.empty() && opt.frames > 0 && frame == opt.frames - 1) write_screenshot(opt.screenshot, fw, fh);
            glfwSwapBuffers(window);
            const auto now = clock::now();
            panel.frame_ms = std::chrono::duration<double, std::milli>(now - last).count();
            panel.render_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
            last = now;
            if (frame >= 10) {  // after the first frames (shader compile, first uploads)
                frame_sum_ms += panel.frame_ms;
                scene_sum_ms += panel.render_ms;
                scene_max_ms = std::max(scene_max_ms, panel.render_ms);
                ++timed;
            }
        }
        const oph::app::HapticRate r = core.haptic_rate();
        std::printf("op-haptics: %ld physics steps; haptic %.1f Hz, p99 period %.0f us, %lu overruns", core.physics_steps(),
                    r.rate_hz, r.p99_period_us, r.overruns);
        if (timed > 0)
            std::printf("; %ld frames: mean frame %.2f ms, scene draw mean %.2f ms, max %.2f ms", timed,
                        frame_sum_ms / static_cast<double>(timed), scene_sum_ms / static_cast<double>(timed), scene_max_ms);
        std::printf("\n");
    }
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
    glfwDestroyWindow(window);
    glfwTerminate();
    return status;
}

}  // namespace

int main(int argc, char** argv) {
    Options opt;
    try {
        if (!parse(argc, argv, opt)) return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "op-haptics: %s\n", e.what());
        return 2;
    }
    const char* x11 = std::getenv("DISPLAY");
    const char* wayland = std::getenv("WAYLAND_DISPLAY");
    if ((!x11 || !*x11) && (!wayland || !*wayland)) {
        std::fprintf(stderr, kNoDisplay, "DISPLAY and WAYLAND_DISPLAY are not set");
        return 2;
    }
    try {
        return run(opt);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "op-haptics: error: %s\n", e.what());
        return 1;
    }
}
