// op-haptics: the interactive app. A GLFW window with the OpenGL 3.3 core renderer and the
// Dear ImGui tuning panel; the simulation runs in haptics::ThreadedSession (a paced 1 kHz
// haptic thread and a physics thread) and the window draws a copied draw list, so drawing
// never holds up the haptic loop. The mouse drives the simulated hand: a left drag moves the
// grip in the camera plane, the wheel moves it in depth.
#include <dlfcn.h>
#include <link.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>

#include "app/core/app_core.hpp"
#include "app/report/png.hpp"
#include "app/shell/frame.hpp"
#include "app/shell/app_keys.hpp"
#include "app/shell/panel.hpp"
#include "engine/simd_path.hpp"
#include "app/shell/recent_scenes.hpp"
#include "app/shell/study_panel.hpp"
#include "render/gl.hpp"

namespace {

using oph::Vec3;

struct Options {
    std::string scene = "bunny";
    std::string device;      ///< a device table kind ("" = the app's default, spidar-sim)
    std::string tool;        ///< sphere|capsule|FILE ("" = the scene's [tool])
    oph::app::StudyStart study;  ///< --study: a person's session (protocol_path set)
    bool study_start = false;    ///< --start: skip the session dialog
    bool participant_view = false;
    std::string compare;     ///< --compare A,B: the compare view (app/core/compare_view.hpp)
    double ui_scale = 0.0;   ///< --ui-scale: the UI's scale (0: the monitor's content scale)
    long frames = -1;        ///< exit after this many frames (-1: until closed)
    std::string screenshot;  ///< write the last frame here (PNG)
    std::string size = "1280x800";
    int width = 1280, height = 800;  ///< from size
};

const char* kAbout =
    "op-haptics: the interactive app: the scene (default: bunny) with the live tuning panel.\n"
    "Mouse in the view: left drag moves the grip in the view plane, shift + left drag turns\n"
    "it (a 6-DOF tool turns with it), the wheel moves it in depth, right drag orbits,\n"
    "ctrl+wheel zooms. Keys: SPACE pauses or resumes, RIGHT steps\n"
    "once while paused, BACKSPACE resets, G lets go of the grip or takes it again, F1 lists\n"
    "every key, F12 saves a screenshot.\n"
    "\n"
    "Study mode (--study PROTOCOL): a person's session of a protocol (docs/trials.md): the\n"
    "session dialog (participant, session, experimenter; a saved session resumes, another\n"
    "plan's is never overwritten), then the experimenter panel and the participant's prompt.\n"
    "The participant: SPACE begins a trial, ends an interval and ends a break; 1 or 2 picks\n"
    "the stiffer interval; a number and ENTER gives a magnitude. F2 toggles the participant\n"
    "view (no experimenter panel). Data go to --out DIR/<study>/sub-<ID>/ses-<N>/.";

const char* kFooter =
    "Needs a display: with none, run it under Xvfb (xvfb-run -a -s '-screen 0 1280x800x24'\n"
    "op-haptics) or render offscreen with 'op-haptics-cli snapshot --scene bunny --out f.png'.";

// "WxH", at least 320x240 and at most 8192 a side
bool read_size(const std::string& v, int& w, int& h) {
    char tail = 0;
    return std::sscanf(v.c_str(), "%dx%d%c", &w, &h, &tail) == 2 && w >= 320 && h >= 240 && w <= 8192 && h <= 8192;
}

void add_options(CLI::App& app, Options& o) {
    app.add_option("--scene", o.scene, "a shipped scene's name or a scene file (.toml)")
        ->type_name("NAME|FILE")
        ->capture_default_str();
    app.add_option("--size", o.size, "window size in pixels")
        ->type_name("WxH")
        ->check(CLI::Validator(
            [](std::string& v) {
                int w = 0, h = 0;
                return read_size(v, w, h) ? std::string{} : "'" + v + "': expected WxH, at least 320x240";
            },
            ""))
        ->capture_default_str();
    app.add_option("--frames", o.frames, "exit after N frames (default: when the window closes)")
        ->type_name("N")
        ->check(CLI::Validator(
            [](std::string& v) {
                char* end = nullptr;
                const long n = std::strtol(v.c_str(), &end, 10);
                return !v.empty() && v[0] != '0' && *end == '\0' && n >= 1 ? std::string{} : "'" + v + "': expected a count >= 1";
            },
            ""));
    app.add_option("--screenshot", o.screenshot, "write the last frame here (with --frames)")->type_name("FILE.png");
    app.add_option("--device", o.device, "the device (a kind of the device table; default spidar-sim, the simulated "
                                         "SPIDAR-G6 on the mouse)")
        ->type_name("KIND");
    app.add_option("--tool", o.tool, "what the grip holds: sphere, capsule or a tool FILE.toml (docs/tools.md); "
                                     "default the scene's [tool]; shift + drag turns a 6-DOF tool")
        ->type_name("TOOL");
    app.add_option("--study", o.study.protocol_path, "run a study session of this protocol (the study mode)")
        ->type_name("PROTOCOL.toml")
        ->check(CLI::ExistingFile);
    app.add_option("--out", o.study.out_dir, "study mode: the data folder")->type_name("DIR")->capture_default_str();
    app.add_option("--participant", o.study.participant, "study mode: the pseudonymous participant id")->type_name("ID");
    app.add_option("--session", o.study.session, "study mode: the session number")
        ->type_name("N")
        ->check(CLI::Range(1, 1000))
        ->capture_default_str();
    app.add_option("--participant-index", o.study.participant_index,
                   "study mode: the counterbalancing row (default: the number the id ends with)")
        ->type_name("N")
        ->check(CLI::Range(0, 1000000));
    app.add_option("--experimenter", o.study.experimenter, "study mode: recorded in session.json")->type_name("NAME");
    app.add_option("--compare", o.compare,
                   "open the compare view: two sessions side by side on one grip, their forces on\n"
                   "one plot, e.g. force,constraint or stiffness=0.5,stiffness=0.3 or\n"
                   "iterations=2,iterations=20 (sides split by ',', items by '+'; docs/app.md)")
        ->type_name("A,B");
    app.add_option("--ui-scale", o.ui_scale,
                   "scale of the panel, plots and text (default: the monitor's content scale,\n"
                   "followed when the window moves to another monitor)")
        ->type_name("S")
        ->check(CLI::Range(0.5, 4.0));
    app.add_flag("--start", o.study_start, "study mode: start (or resume) the session at once, without the dialog");
    app.add_flag("--participant-view", o.participant_view, "study mode: start in the participant view (F2 toggles)");
}

// This program's wording of a CLI11 parse error: CLI11 words a refused value "--NAME:
// 'VALUE': why", ours read "--NAME = 'VALUE': why"; an unknown option is named.
std::string usage_message(const CLI::App& app, const CLI::Error& e) {
    std::string m = e.what();
    if (dynamic_cast<const CLI::ExtrasError*>(&e) && !app.remaining().empty()) {
        const std::string x = app.remaining().front();
        return (x.rfind('-', 0) == 0 ? "unknown option '" : "unexpected argument '") + x + "' (see --help)";
    }
    const std::size_t colon = m.find(": '");
    if (dynamic_cast<const CLI::ValidationError*>(&e) && colon != std::string::npos) m.replace(colon, 1, " =");
    return m;
}

const char* kNoDisplay =
    "op-haptics: no display (%s).\n"
    "  Render offscreen instead:  op-haptics-cli snapshot --scene bunny --panel --out bunny.png\n"
    "  or run the window under Xvfb:  xvfb-run -a -s '-screen 0 1280x800x24' op-haptics\n";

std::string glfw_error;
void on_glfw_error(int code, const char* what) { glfw_error = std::to_string(code) + ": " + what; }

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

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define OPH_GUI_LEAK_CHECKED 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) && !defined(OPH_GUI_LEAK_CHECKED)
#define OPH_GUI_LEAK_CHECKED 1
#endif

// Under AddressSanitizer, LeakSanitizer reports leaks at exit, after glfwTerminate has
// unloaded the libraries GLFW opened (libGL, the X extensions, the DRI driver): a leak inside
// one of them would then show only "<unknown module>" frames, which no suppression can name.
// So the ASan build keeps every loaded library mapped until exit (RTLD_NODELETE), and a leak
// report names its library (.ci/lsan.supp suppresses the foreign ones by name). Other builds
// do nothing here.
void keep_libraries_for_leak_reports() {
#if defined(OPH_GUI_LEAK_CHECKED)
    std::vector<std::string> names;
    dl_iterate_phdr(
        [](dl_phdr_info* info, std::size_t, void* out) {
            if (info->dlpi_name != nullptr && info->dlpi_name[0] != '\0')
                static_cast<std::vector<std::string>*>(out)->emplace_back(info->dlpi_name);
            return 0;
        },
        &names);
    for (const std::string& name : names) dlopen(name.c_str(), RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE);
#endif
}

// Key presses, from GLFW's callback to the next frame (one thread: the window's, in
// glfwPollEvents): the study mode's, or the tuning mode's (app/shell/app_keys.hpp).
bool study_mode = false;
std::vector<std::string> dropped;  ///< files dropped on the window (GLFW's drop callback)
void on_drop(GLFWwindow*, int count, const char** paths) {
    for (int i = 0; i < count; ++i) dropped.emplace_back(paths[i]);
}
std::vector<oph::app::StudyKey> study_keys;
std::vector<oph::app::AppKey> app_keys;
void on_key(GLFWwindow*, int key, int, int action, int) {
    if (action != GLFW_PRESS && !(action == GLFW_REPEAT && key == GLFW_KEY_RIGHT)) return;  // RIGHT repeats
    if (!study_mode) {
        switch (key) {
            case GLFW_KEY_SPACE: app_keys.push_back(oph::app::AppKey::Space); break;
            case GLFW_KEY_RIGHT: app_keys.push_back(oph::app::AppKey::Right); break;
            case GLFW_KEY_BACKSPACE: app_keys.push_back(oph::app::AppKey::Backspace); break;
            case GLFW_KEY_G: app_keys.push_back(oph::app::AppKey::G); break;
            case GLFW_KEY_F1: app_keys.push_back(oph::app::AppKey::F1); break;
            case GLFW_KEY_F12: app_keys.push_back(oph::app::AppKey::F12); break;
            default: break;
        }
        return;
    }
    if (action != GLFW_PRESS) return;
    switch (key) {
        case GLFW_KEY_SPACE: study_keys.push_back(oph::app::StudyKey::Space); break;
        case GLFW_KEY_1: case GLFW_KEY_KP_1: study_keys.push_back(oph::app::StudyKey::One); break;
        case GLFW_KEY_2: case GLFW_KEY_KP_2: study_keys.push_back(oph::app::StudyKey::Two); break;
        case GLFW_KEY_F2: study_keys.push_back(oph::app::StudyKey::ToggleParticipantView); break;
        default: break;
    }
}

// High-DPI: the UI's sizes and font at `scale` (1: ImGui's own, 13 px text). The font is
// rasterised at the first scale; later changes scale it (FontGlobalScale).
float content_scale_now = 1.0f;  ///< from GLFW's content-scale callback
void on_content_scale(GLFWwindow*, float x, float) { content_scale_now = x; }
void apply_ui_scale(float scale, float font_built_at) {
    ImGuiStyle& style = ImGui::GetStyle();
    style = ImGuiStyle();
    ImGui::StyleColorsLight();
    style.ScaleAllSizes(scale);
    ImGui::GetIO().FontGlobalScale = scale / font_built_at;
}

// F1: every key and mouse action, over the view
void draw_help(bool& open) {
    const ImGuiViewport* vp = ImGui::GetMainViewport();
    ImGui::SetNextWindowPos(ImVec2(vp->Pos.x + vp->Size.x - 16.0f, vp->Pos.y + 16.0f), ImGuiCond_Always, ImVec2(1.0f, 0.0f));
    ImGui::Begin("keys and mouse (F1)", &open,
                 ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoMove);
    for (const auto& [key, what] : oph::app::app_key_help()) {
        ImGui::TextUnformatted(key.c_str());
        ImGui::SameLine(130.0f);
        ImGui::TextUnformatted(what.c_str());
    }
    ImGui::End();
}

int run(const Options& opt) {
    oph::app::AppCore core(oph::app::Runtime::Threaded);
    oph::app::AppParams params = oph::app::AppCore::defaults_for(opt.scene);
    if (!opt.device.empty()) params.device = opt.device;
    params.tool = opt.tool;
    core.load(params);  // before the window: a bad scene or device fails fast
    if (!opt.compare.empty() && !opt.study.protocol_path.empty()) {
        std::fprintf(stderr, "op-haptics: --compare and --study do not go together (a study shows one session)\n");
        return 2;
    }
    std::unique_ptr<oph::app::CompareView> compare;
    if (!opt.compare.empty()) {  // fails fast too: a bad spec is a usage error
        try {
            compare = std::make_unique<oph::app::CompareView>(core, opt.compare);
        } catch (const std::invalid_argument& e) {
            std::fprintf(stderr, "op-haptics: %s\n", e.what());
            return 2;
        }
    }
    std::unique_ptr<oph::app::StudyUi> study;
    if (!opt.study.protocol_path.empty()) {
        oph::app::StudyStart start = opt.study;
        start.device_detail = params.device == "spidar-sim" || params.device == "spidar-uart"
                                  ? "SPIDAR-G6 frame " + params.spidar_frame
                                  : "";
        study = std::make_unique<oph::app::StudyUi>(core, start, params);  // a bad protocol fails here
        study_mode = true;
        study->set_participant_view(opt.participant_view);
        if (opt.study_start && !study->start()) {
            std::fprintf(stderr, "op-haptics: the study session cannot start: %s\n", study->status().c_str());
            return 1;
        }
    }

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
    // the study mode's keys, queued as they come (ImGui's GLFW backend chains to this one)
    glfwSetKeyCallback(window, on_key);
    glfwSetDropCallback(window, on_drop);

    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr;
    ImGui::StyleColorsLight();
    float ui_scale = static_cast<float>(opt.ui_scale);
    if (ui_scale <= 0.0f) {
        float sx = 1.0f, sy = 1.0f;
        glfwGetWindowContentScale(window, &sx, &sy);
        ui_scale = std::clamp(sx, 0.5f, 4.0f);
        glfwSetWindowContentScaleCallback(window, on_content_scale);
    }
    content_scale_now = ui_scale;
    const float font_scale = ui_scale;
    {
        ImFontConfig font;
        font.SizePixels = std::round(13.0f * font_scale);
        io.Fonts->AddFontDefault(&font);
    }
    apply_ui_scale(ui_scale, font_scale);
    ImGui_ImplGlfw_InitForOpenGL(window, true);
    ImGui_ImplOpenGL3_Init("#version 330 core");

    int status = 0;
    {
        oph::render::Renderer renderer;
        oph::render::OrbitCamera camera = oph::app::default_camera(core);
        oph::app::PanelState panel;
        const float panel_w = panel.width_px, strip_h = panel.strip.height_px;
        const auto scale_panel = [&](float s) {
            panel.width_px = panel_w * s;
            panel.strip.height_px = strip_h * s;
            if (study) study->set_ui_scale(s);
        };
        scale_panel(ui_scale);
        panel.scenes = oph::shipped_scene_names();
        if (compare) {
            panel.compare = std::move(compare);
            panel.compare_spec = opt.compare;
            panel.show.spring = true;
        }
        oph::app::RecentScenes recent;
        panel.recent = recent.list();
        try {
            panel.lessons = oph::app::shipped_lessons();
        } catch (const std::exception& e) {
            panel.last_error = e.what();  // a broken lesson file: named in the panel, the app runs
        }
        oph::render::DrawList list;
        std::string shown_scene = core.params().scene;
        using clock = std::chrono::steady_clock;
        auto last = clock::now();
        double frame_sum_ms = 0.0, scene_sum_ms = 0.0, scene_max_ms = 0.0;
        long timed = 0;
        bool show_help = false, save_screenshot = false;
        oph::app::GripClutch grip;  // G
        for (long frame = 0; !glfwWindowShouldClose(window) && (opt.frames < 0 || frame < opt.frames); ++frame) {
            glfwPollEvents();
            if (opt.ui_scale <= 0.0 && std::abs(content_scale_now - ui_scale) > 1e-3f) {  // another monitor
                ui_scale = std::clamp(content_scale_now, 0.5f, 4.0f);
                apply_ui_scale(ui_scale, font_scale);
                scale_panel(ui_scale);
            }
            core.poll();
            if (!study) {
                for (const std::string& path : dropped) oph::app::load_dropped(core, panel, path);
            } else if (!dropped.empty()) {
                std::fprintf(stderr, "op-haptics: a study runs: dropped files are not loaded\n");
            }
            dropped.clear();
            if (core.params().scene != shown_scene) {  // a new scene: frame it, and remember it
                shown_scene = core.params().scene;
                camera = oph::app::default_camera(core);
                if (!study) {
                    if (const std::string e = recent.add(shown_scene); !e.empty()) panel.last_error = e;
                    panel.recent = recent.list();
                }
            }
            ImGui_ImplOpenGL3_NewFrame();
            ImGui_ImplGlfw_NewFrame();
            ImGui::NewFrame();
            if (study) {
                for (const oph::app::StudyKey k : study_keys) study->key(k);
                study_keys.clear();
                study->draw();
            } else {
                for (const oph::app::AppKey k : app_keys) {
                    const bool field_has_keys = io.WantTextInput && (k == oph::app::AppKey::Space || k == oph::app::AppKey::G ||
                                                                     k == oph::app::AppKey::Backspace ||
                                                                     k == oph::app::AppKey::Right);
                    if (field_has_keys) continue;  // typing into a field: the keys are the field's
                    const oph::app::KeyOutcome out = oph::app::apply_app_key(core, k);
                    // the compare view's right session: its pause and resets follow the left's
                    if (panel.compare && k == oph::app::AppKey::Right && core.paused()) panel.compare->right().single_step();
                    show_help ^= out.toggle_help;
                    if (out.toggle_grip) grip.toggle(core, panel.compare ? &panel.compare->right() : nullptr);
                    save_screenshot |= out.screenshot;
                    if (!out.error.empty()) panel.last_error = out.error;
                }
                app_keys.clear();
                oph::app::draw_panel(core, panel);
                if (panel.compare)
                    if (const std::string e = panel.compare->follow(); !e.empty()) panel.last_error = e;
                if (show_help) draw_help(show_help);
            }

            int ww = 1, wh = 1, fw = 1, fh = 1;
            glfwGetWindowSize(window, &ww, &wh);
            glfwGetFramebufferSize(window, &fw, &fh);
            panel.grip_let_go = !grip.held();
            if (!io.WantCaptureMouse) {
                const float dx = io.MouseDelta.x, dy = io.MouseDelta.y;
                Vec3 target = core.mouse_target().get();
                bool moved = false;
                const bool dragging = grip.held() && ImGui::IsMouseDragging(ImGuiMouseButton_Left, 0.0f) && (dx != 0.0f || dy != 0.0f);
                if (dragging && io.KeyShift) {
                    // shift: the drag turns the grip (a 6-DOF tool turns with it; the compare
                    // view's right side takes the left's orientation in follow())
                    const Vec3 w = camera.drag_turn(dx, dy).cast<double>();
                    core.mouse_target().set_orientation(oph::quat_exp(w) * core.mouse_target().orientation());
                } else if (dragging) {
                    // the view's height (window pixels): the window less the plot strip
                    const float view_h = std::max(1.0f, static_cast<float>(wh) - (study ? 0.0f : panel.strip_px()));
                    target += camera.drag_displacement(dx, dy, view_h).cast<double>();
                    moved = true;
                }
                if (ImGui::IsMouseDragging(ImGuiMouseButton_Right, 0.0f)) camera.orbit(dx, dy);
                if (io.MouseWheel != 0.0f) {
                    if (io.KeyCtrl) {
                        camera.zoom(io.MouseWheel);
                    } else if (grip.held()) {
                        target += camera.wheel_displacement(io.MouseWheel).cast<double>();
                        moved = true;
                    }
                }
                if (moved) {
                    const Vec3 t = clamp_target(target, core.rest_bounds_m());
                    if (panel.compare) panel.compare->set_target(t);  // one grip drives both sessions
                    else core.mouse_target().set(t);
                }
            }
            ImGui::Render();

            const float scale = static_cast<float>(fw) / static_cast<float>(std::max(ww, 1));
            const float panel_px = study ? study->panel_width_px() : panel.width_px;
            const float strip_px = study ? 0.0f : panel.strip_px();
            const oph::app::Viewport vp = oph::app::scene_viewport(fw, fh, panel_px > 0.0f, panel_px * scale, strip_px * scale);
            const auto t0 = clock::now();
            if (panel.compare && !study)
                oph::app::draw_compare_scene(*panel.compare, panel.show, camera, vp, renderer, list, fw, fh);
            else
                oph::app::draw_scene(core, panel.show, camera, vp, renderer, list, fw, fh);
            const auto t1 = clock::now();
            glViewport(0, 0, fw, fh);
            ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
            if (!opt.screenshot.empty() && opt.frames > 0 && frame == opt.frames - 1) write_screenshot(opt.screenshot, fw, fh);
            if (save_screenshot) {  // F12
                save_screenshot = false;
                const std::string name = oph::app::screenshot_name();
                try {
                    write_screenshot(name, fw, fh);
                    std::printf("op-haptics: saved %s\n", name.c_str());
                } catch (const std::exception& e) {
                    panel.last_error = e.what();
                }
            }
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
        if (study && study->controller()) {
            const oph::trials::StudySession& s = study->controller()->session();
            std::printf("op-haptics: study %s, participant %s, session %d: %s, %d of %d trials saved (%s)\n",
                        s.plan().study.c_str(), s.plan().participant.c_str(), s.plan().session,
                        oph::app::to_string(study->controller()->stage()), s.current(), s.planned(), s.dir().c_str());
        }
        if (panel.compare) {
            const oph::app::HapticRate rb = panel.compare->right().haptic_rate();
            std::printf("op-haptics: compare %s | %s: right session %ld physics steps; haptic %.1f Hz, p99 period %.0f us, %lu overruns\n",
                        panel.compare->left_label().c_str(), panel.compare->right_label().c_str(),
                        panel.compare->right().physics_steps(), rb.rate_hz, rb.p99_period_us, rb.overruns);
        }
        panel.compare.reset();
        study.reset();  // an interval running: its log closed before the window goes
    }
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
    keep_libraries_for_leak_reports();
    glfwDestroyWindow(window);
    glfwTerminate();
    return status;
}

}  // namespace

int main(int argc, char** argv) {
    Options opt;
    CLI::App app(kAbout, "op-haptics");
    app.footer(kFooter);
    add_options(app, opt);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        if (e.get_exit_code() == 0) return app.exit(e);  // --help
        std::fprintf(stderr, "op-haptics: %s\n", usage_message(app, e).c_str());
        return 2;
    }
    read_size(opt.size, opt.width, opt.height);
    if (const std::string problem = oph::simd_env_problem(); !problem.empty()) {
        std::fprintf(stderr, "op-haptics: error: %s\n", problem.c_str());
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
