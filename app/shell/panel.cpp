#include "app/shell/panel.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>

#include <imgui.h>

#include "app/report/plot.hpp"
#include "app/shell/dropped_mesh.hpp"
#include "app/shell/plot_strip.hpp"
#include "engine/simd_path.hpp"
#include "haptics/coupling/coupling.hpp"
#include "haptics/devices/registry/device_registry.hpp"

namespace oph::app {

namespace {

// applies `p` through the core's change path; a rejected change is shown, not thrown
void change(AppCore& core, PanelState& st, const AppParams& p) {
    try {
        core.apply(p);
        st.last_error.clear();
    } catch (const std::exception& e) {
        st.last_error = e.what();
    }
}

bool slider(const char* label, double& v, double lo, double hi, const char* format, bool log = false) {
    float f = static_cast<float>(v);
    const bool changed = ImGui::SliderFloat(label, &f, static_cast<float>(lo), static_cast<float>(hi), format,
                                            log ? ImGuiSliderFlags_Logarithmic : ImGuiSliderFlags_None);
    if (changed) v = f;
    return changed;
}

const int kRates[] = {50, 100, 200, 500, 1000};

// the "Scene" header
void scene_section(AppCore& core, PanelState& st) {
    const AppParams p = core.params();
    if (ImGui::CollapsingHeader("Scene", ImGuiTreeNodeFlags_DefaultOpen)) {
        int current = -1;
        for (std::size_t i = 0; i < st.scenes.size(); ++i)
            if (st.scenes[i] == p.scene) current = static_cast<int>(i);
        if (ImGui::BeginCombo("scene", p.scene.c_str())) {
            for (std::size_t i = 0; i < st.scenes.size(); ++i)
                if (ImGui::Selectable(st.scenes[i].c_str(), static_cast<int>(i) == current)) {
                    AppParams q = p;
                    q.scene = st.scenes[i];
                    change(core, st, q);
                }
            if (!st.recent.empty()) {
                ImGui::Separator();
                ImGui::TextDisabled("recent");
                for (const std::string& r : st.recent)
                    if (ImGui::Selectable(("  " + r).c_str(), r == p.scene)) {
                        AppParams q = p;
                        q.scene = r;
                        change(core, st, q);
                    }
            }
            ImGui::EndCombo();
        }
        if (ImGui::Button("reset")) {
            try {
                core.reset();
            } catch (const std::exception& e) {
                st.last_error = e.what();
            }
        }
        ImGui::SameLine();
        bool paused = core.paused();
        if (ImGui::Checkbox("pause", &paused)) core.set_paused(paused);
        ImGui::SameLine();
        ImGui::BeginDisabled(!core.paused());
        if (ImGui::Button("step")) core.single_step();
        ImGui::EndDisabled();
        ImGui::Text("t = %.2f s, %ld physics steps", core.time_s(), core.physics_steps());
        // (a tooltip, not a line: the path differs from machine to machine, the goldens must not)
        if (ImGui::IsItemHovered())
            ImGui::SetTooltip("simd: %s (this CPU's widest: %s; OPH_SIMD forces one)", simd_path_name(default_simd_path()),
                              simd_path_name(widest_simd_path()));
    }
}

// The tool the user holds: the scene's, or a built-in (a new tool restarts the session).
void tool_combo(AppCore& core, PanelState& st) {
    const AppParams p = core.params();
    const std::string shown = p.tool.empty() ? "scene's: " + core.tool().name : p.tool;
    if (ImGui::BeginCombo("tool", shown.c_str())) {
        if (ImGui::Selectable("the scene's", p.tool.empty())) {
            AppParams q = p;
            q.tool.clear();
            change(core, st, q);
        }
        for (const std::string& name : haptics::builtin_tool_names())
            if (ImGui::Selectable(name.c_str(), name == p.tool)) {
                AppParams q = p;
                q.tool = name;
                change(core, st, q);
            }
        ImGui::EndCombo();
    }
    if (ImGui::IsItemHovered())
        ImGui::SetTooltip("what the grip holds: sphere = the 3-DOF proxy; capsule = a 30 mm stylus (6-DOF: "
                          "shift + drag turns it, the torque is felt); a tool file comes from the scene's [tool] "
                          "or the command line's --tool FILE");
}

// the "Device" header
void device_section(AppCore& core, PanelState& st) {
    const AppParams p = core.params();
    if (ImGui::CollapsingHeader("Device", ImGuiTreeNodeFlags_DefaultOpen)) {
        const std::vector<haptics::DeviceKindInfo>& kinds = haptics::device_table();
        const haptics::DeviceKindInfo* current = haptics::find_device_kind(p.device);
        if (ImGui::BeginCombo("device", current ? current->app_label.c_str() : p.device.c_str())) {
            for (const haptics::DeviceKindInfo& row : kinds)
                if (ImGui::Selectable(row.app_label.c_str(), &row == current)) {
                    AppParams q = p;
                    q.device = row.key;
                    change(core, st, q);
                }
            ImGui::EndCombo();
        }
        ImGui::SameLine();
        ImGui::TextDisabled("(restarts)");
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("a new device restarts the session on the current state");
        if (current && current->drive == haptics::DeviceDrive::Path) {
            double depth_mm = 1e3 * p.press_depth_m;
            // a new depth replays the press (a new session): on enter or a step button
            if (ImGui::InputDouble("press depth (mm)", &depth_mm, 1.0, 5.0, "%.1f",
                                   ImGuiInputTextFlags_EnterReturnsTrue)) {
                AppParams q = p;
                q.press_depth_m = 1e-3 * depth_mm;
                change(core, st, q);
            }
        } else {
            // one line (room for the plots at 1280x800), the rest on hover
            ImGui::TextDisabled("drag: grip, wheel: depth (more)");
            if (ImGui::IsItemHovered())
                ImGui::SetTooltip("left drag: grip in the view plane; shift + left drag: turn it; wheel: depth; right "
                                  "drag: orbit; ctrl+wheel: zoom");
        }
        ImGui::Text("%s", core.device_capabilities().name.c_str());
        tool_combo(core, st);
        if (!core.tool().three_dof())
            ImGui::Text("torque %.1f mN m, turned %.0f deg", 1e3 * core.torque_Nm().norm(),
                        57.29577951308232 * core.device_orientation().angularDistance(Quat::Identity()));
    }
}

// the "Coupling" header
void coupling_section(AppCore& core, PanelState& st) {
    const AppParams p = core.params();
    if (ImGui::CollapsingHeader("Coupling", ImGuiTreeNodeFlags_DefaultOpen)) {
        AppParams q = p;
        bool c = false;
        if (ImGui::BeginCombo("coupling", haptics::coupling_info(q.coupling.kind).label)) {
            for (const haptics::CouplingKindInfo& row : haptics::coupling_table())
                if (ImGui::Selectable(row.label, row.kind == q.coupling.kind)) {
                    q.coupling.kind = row.kind;
                    c = true;
                }
            ImGui::EndCombo();
        }
        c |= slider("k_c (P18)", q.coupling.k_c, 0.0, 1.0, "%.3f");
        c |= slider("k_f (N/m)", q.coupling.k_f_N_per_m, 10.0, 3000.0, "%.0f", true);
        c |= slider("b_f (N s/m)", q.coupling.b_f_Ns_per_m, 0.0, 5.0, "%.2f");
        double r_mm = 1e3 * q.coupling.proxy_radius_m;
        if (slider("proxy radius (mm)", r_mm, 0.2, 5.0, "%.2f")) {
            q.coupling.proxy_radius_m = 1e-3 * r_mm;
            c = true;
        }
        if (!core.tool().three_dof()) {  // a 6-DOF tool's rotational coupling (docs/tools.md)
            c |= slider("k_t (N m/rad)", q.coupling.k_t_Nm_per_rad, 0.001, 1.0, "%.3f", true);
            c |= slider("b_t (N m s/rad)", q.coupling.b_t_Nms_per_rad, 0.0, 0.01, "%.4f");
        }
        // closed at start (room for the plots at 1280x800)
        if (ImGui::TreeNode("shading, friction")) {
            c |= ImGui::Checkbox("force shading", &q.coupling.force_shading);
            c |= slider("friction mu_s", q.coupling.friction_static, 0.0, 1.0, "%.2f");
            c |= slider("friction mu_d", q.coupling.friction_dynamic, 0.0, 1.0, "%.2f");
            ImGui::TreePop();
        }
        if (c) {
            q.coupling.friction_dynamic = std::min(q.coupling.friction_dynamic, q.coupling.friction_static);
            change(core, st, q);
        }
    }
}

// the "Model" header
void model_section(AppCore& core, PanelState& st) {
    const AppParams p = core.params();
    if (ImGui::CollapsingHeader("Model", ImGuiTreeNodeFlags_DefaultOpen)) {
        AppParams q = p;
        bool c = slider("stiffness k", q.solver.stiffness, 0.0, 1.0, "%.3f");
        c |= ImGui::SliderInt("iterations n_s", &q.solver.iterations, 1, 64);
        c |= ImGui::SliderInt("substeps", &q.solver.substeps, 1, 16);
        // N rebuilds the object (placement, groups, skinning): on enter or a step button
        int n = core.object().model.num_particles();
        if (ImGui::InputInt("particles N", &n, 10, 40, ImGuiInputTextFlags_EnterReturnsTrue) &&
            n != core.object().model.num_particles()) {
            AppParams r = p;
            r.particles = n;
            change(core, st, r);
        }
        ImGui::TextDisabled("%d particles, %d vertices; a new N: at rest", core.object().model.num_particles(),
                            core.object().model.num_vertices());
        const int rate = static_cast<int>(std::lround(1.0 / q.solver.dt_s));
        char label[32];
        std::snprintf(label, sizeof label, "%d Hz", rate);
        if (ImGui::BeginCombo("physics Hz", label)) {
            for (int r : kRates) {
                std::snprintf(label, sizeof label, "%d Hz (dt %.0f ms)", r, 1e3 / r);
                if (ImGui::Selectable(label, r == rate)) {
                    q.solver.dt_s = 1.0 / r;
                    c = true;
                }
            }
            ImGui::EndCombo();
        }
        ImGui::SameLine();
        ImGui::TextDisabled("(restarts)");
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("a new rate restarts the session on the current state");
        if (c) change(core, st, q);
        // what accuracy costs: the step time next to the knobs that buy accuracy
        if (core.measure_timing())
            ImGui::Text("step %.0f us (deform + blend, mean)", core.step_time_us());
        else
            ImGui::TextDisabled("step time: not shown (deterministic)");
        // the study's probe: one step at these settings against a converged one
        if (const study::AccuracyEstimate* a = core.accuracy()) {
            if (core.measure_timing())
                ImGui::Text("probe CPU: step %.0f us, ref. %.0f us", a->step_time_us, a->reference_step_time_us);
            ImGui::Text("residual %.2g mm, force err %.2g N%s", 1e3 * a->residual_m, a->force_err_N,
                        a->in_contact ? "" : " (free)");
            ImGui::SameLine();
            ImGui::TextDisabled("(ref)");
            if (ImGui::IsItemHovered())
                ImGui::SetTooltip("errors against one reference step of n_s %d x %d substeps from the same state "
                                  "(at least 2x the live settings, never below 64 x 16)",
                                  core.accuracy_reference().reference_iterations,
                                  core.accuracy_reference().reference_substeps);
            ImGui::Text("vertex err rms %.2g, max %.2g mm", a->vertex_rms_mm, a->vertex_max_mm);
        }
    }
}

// the "View" header
void view_section(PanelState& st) {
    if (ImGui::CollapsingHeader("View", ImGuiTreeNodeFlags_DefaultOpen)) {
        render::ShowFlags& s = st.show;
        ImGui::Checkbox("surface", &s.surface);
        ImGui::SameLine();
        ImGui::Checkbox("particles", &s.particles);
        ImGui::SameLine();
        ImGui::Checkbox("groups", &s.groups);
        ImGui::SameLine();
        ImGui::Checkbox("goals", &s.goals);
        if (ImGui::IsItemHovered())
            ImGui::SetTooltip("each group's goal positions R (x0_i - c0) + c, a line from each particle to its goal");
        ImGui::Checkbox("proxy", &s.proxy);
        ImGui::SameLine();
        ImGui::Checkbox("device", &s.device);
        ImGui::SameLine();
        ImGui::Checkbox("force", &s.force);
        ImGui::SameLine();
        ImGui::Checkbox("strings", &s.strings);
        ImGui::Checkbox("spring", &s.spring);
        if (ImGui::IsItemHovered())
            ImGui::SetTooltip("the coupling spring from the device point u to the proxy: green slack, red at 5 mm");
        ImGui::SameLine();
        ImGui::Checkbox("normal", &s.normal);
        ImGui::SameLine();
        ImGui::Checkbox("ground", &s.ground);
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("a ground plane with soft shadows, and the proxy's drop line to it");
        ImGui::Checkbox("displacement colours", &s.displacement);
        if (s.displacement) {
            float mm = 1e3f * s.displacement_scale_m;
            if (ImGui::SliderFloat("colour scale (mm)", &mm, 0.5f, 50.0f, "%.1f", ImGuiSliderFlags_Logarithmic))
                s.displacement_scale_m = 1e-3f * mm;
        }
        if (st.frame_ms > 0.0) ImGui::Text("frame %.1f ms (scene %.2f ms)", st.frame_ms, st.render_ms);
    }
}

// the "Plots" header: the strip's controls (the plots are in the strip below the view)
void plots_section(PanelState& st) {
    if (ImGui::CollapsingHeader("Plots", ImGuiTreeNodeFlags_DefaultOpen)) plot_strip_controls(st.strip);
}

// the "Lessons" header: a guided tour, one step at a time (docs/lessons.md)
void lessons_section(AppCore& core, PanelState& st) {
    if (st.lessons.empty() || !ImGui::CollapsingHeader("Lessons")) return;
    st.lesson = std::clamp(st.lesson, 0, static_cast<int>(st.lessons.size()) - 1);
    const Lesson& l = st.lessons[static_cast<std::size_t>(st.lesson)];
    if (ImGui::BeginCombo("lesson", l.title.c_str())) {
        for (std::size_t i = 0; i < st.lessons.size(); ++i)
            if (ImGui::Selectable(st.lessons[i].title.c_str(), static_cast<int>(i) == st.lesson)) {
                st.lesson = static_cast<int>(i);
                st.step = -1;
            }
        ImGui::EndCombo();
    }
    const int n = static_cast<int>(st.lessons[static_cast<std::size_t>(st.lesson)].steps.size());
    int go = st.step;
    if (st.step < 0) {
        if (ImGui::Button("begin")) go = 0;
    } else {
        if (ImGui::Button("back") && st.step > 0) go = st.step - 1;
        ImGui::SameLine();
        if (ImGui::Button("next") && st.step + 1 < n) go = st.step + 1;
    }
    ImGui::SameLine();
    ImGui::Text("step %d of %d", std::max(st.step, 0) + 1, n);
    if (go != st.step) {
        st.step = go;
        change(core, st, params_for_step(st.lessons[static_cast<std::size_t>(st.lesson)].steps[static_cast<std::size_t>(go)],
                                         core.params()));
    }
    const Lesson& shown = st.lessons[static_cast<std::size_t>(st.lesson)];
    if (st.step < 0) {
        ImGui::TextWrapped("%s", shown.summary.c_str());
        return;
    }
    const LessonStep& s = shown.steps[static_cast<std::size_t>(st.step)];
    ImGui::TextUnformatted(s.title.c_str());
    ImGui::TextWrapped("Try: %s", s.try_text.c_str());
    ImGui::TextWrapped("Notice: %s", s.notice.c_str());
}

// The displacement colours' bar at the view's bottom right, in millimetres: the colours of
// report::sequential_color from 0 (at rest) to the scale (and beyond it).
void displacement_bar(const render::ShowFlags& show, float panel_width_px, float bottom_px) {
    const ImGuiViewport* vp = ImGui::GetMainViewport();
    ImDrawList* d = ImGui::GetForegroundDrawList();
    const float w = 18.0f, h = 160.0f;
    const ImVec2 lo(vp->Pos.x + vp->Size.x - 90.0f, vp->Pos.y + vp->Size.y - bottom_px - h - 40.0f);
    if (lo.x < vp->Pos.x + panel_width_px) return;  // no room beside the panel
    const int bands = 32;
    for (int i = 0; i < bands; ++i) {  // the top band is the scale's colour
        const report::Color c = report::sequential_color(1.0 - (i + 0.5) / bands);
        const float y0 = lo.y + h * static_cast<float>(i) / bands, y1 = lo.y + h * static_cast<float>(i + 1) / bands;
        d->AddRectFilled(ImVec2(lo.x, y0), ImVec2(lo.x + w, y1), IM_COL32(c.r, c.g, c.b, 255));
    }
    d->AddRect(lo, ImVec2(lo.x + w, lo.y + h), IM_COL32(60, 60, 60, 255));
    char top[32];
    std::snprintf(top, sizeof top, "%.1f mm", 1e3 * static_cast<double>(show.displacement_scale_m));
    d->AddText(ImVec2(lo.x + w + 4.0f, lo.y - 6.0f), IM_COL32(30, 30, 30, 255), top);
    d->AddText(ImVec2(lo.x + w + 4.0f, lo.y + h - 8.0f), IM_COL32(30, 30, 30, 255), "0 mm");
    d->AddText(ImVec2(lo.x - 30.0f, lo.y + h + 6.0f), IM_COL32(30, 30, 30, 255), "displacement");
}

// What the marks' sizes and colours mean, at the view's bottom left (in newtons and mm).
void view_legend(const AppCore& core, const PanelState& st) {
    const ImGuiViewport* vp = ImGui::GetMainViewport();
    ImDrawList* d = ImGui::GetForegroundDrawList();
    const double size = core.object().model.characteristic_length_m > 0.0 ? core.object().model.characteristic_length_m : 0.1;
    char line[96];
    float y = vp->Pos.y + vp->Size.y - st.strip_px() - 20.0f;
    const float x = vp->Pos.x + st.width_px + 12.0f;
    if (st.show.force) {
        std::snprintf(line, sizeof line, "force arrow: 1 N drawn %.1f mm long", 1e3 * 0.1 * size);
        d->AddText(ImVec2(x, y), IM_COL32(30, 30, 30, 255), line);
        y -= 16.0f;
    }
    if (st.show.spring) {
        d->AddText(ImVec2(x, y), IM_COL32(30, 30, 30, 255), "spring u-l: green slack, red at 5 mm");
        y -= 16.0f;
    }
    if (st.grip_let_go) d->AddText(ImVec2(x, y), IM_COL32(200, 40, 20, 255), "grip let go: G takes it again");
}

// the "Compare" header: the compare view on and off, and its two sides
void compare_section(AppCore& core, PanelState& st) {
    if (!ImGui::CollapsingHeader("Compare")) return;
    char spec[128];
    std::snprintf(spec, sizeof spec, "%s", st.compare_spec.c_str());
    ImGui::BeginDisabled(st.compare != nullptr);
    if (ImGui::InputText("sides", spec, sizeof spec)) st.compare_spec = spec;
    ImGui::EndDisabled();
    if (ImGui::IsItemHovered())
        ImGui::SetTooltip("two sides split by ',', items by '+': a coupling (force, constraint, xpbd, none) or\n"
                          "stiffness=, iterations=, substeps=, k_f=, k_c=, b_f=, proxy_mm=, particles=, rate_hz=");
    bool on = st.compare != nullptr;
    if (ImGui::Checkbox("compare view", &on)) {
        if (on) open_compare(core, st, st.compare_spec);
        else st.compare.reset();
    }
    if (st.compare) {
        ImGui::SameLine();
        ImGui::TextDisabled("the panel sets the left");
        if (ImGui::IsItemHovered())
            ImGui::SetTooltip("the right session is the left's settings with its own side's items; one grip drives both");
    }
}

// each half's name at its top
void compare_labels(const CompareView& c, const PanelState& st) {
    const ImGuiViewport* vp = ImGui::GetMainViewport();
    ImDrawList* d = ImGui::GetForegroundDrawList();
    const float x0 = vp->Pos.x + st.width_px, w = vp->Size.x - st.width_px;
    const AppCore* cores[2] = {&c.left(), &c.right()};
    const std::string* labels[2] = {&c.left_label(), &c.right_label()};
    for (int k = 0; k < 2; ++k) {
        char line[160];
        std::snprintf(line, sizeof line, "%s: %s, stiffness %.2f, n_s %d", labels[k]->c_str(),
                      haptics::coupling_info(cores[k]->params().coupling.kind).label, cores[k]->params().solver.stiffness,
                      cores[k]->params().solver.iterations);
        d->AddText(ImVec2(x0 + 0.5f * w * static_cast<float>(k) + 10.0f, vp->Pos.y + 8.0f), IM_COL32(20, 20, 20, 255), line);
    }
    d->AddLine(ImVec2(x0 + 0.5f * w, vp->Pos.y), ImVec2(x0 + 0.5f * w, vp->Pos.y + vp->Size.y - st.strip_px()),
               IM_COL32(150, 150, 150, 255), 2.0f);
}

}  // namespace

bool open_compare(AppCore& core, PanelState& st, const std::string& spec) {
    try {
        auto view = std::make_unique<CompareView>(core, spec);
        st.compare = std::move(view);
        st.compare_spec = spec;
        st.show.spring = true;
        st.last_error.clear();
        return true;
    } catch (const std::exception& e) {
        st.last_error = e.what();
        return false;
    }
}

bool load_dropped(AppCore& core, PanelState& st, const std::string& path) {
    const std::string ext = path.size() >= 5 ? path.substr(path.size() - 5) : "";
    std::string scene = path;
    if (is_mesh_file(path)) {
        try {
            scene = write_mesh_scene(path, st.dropped_dir);
        } catch (const std::exception& e) {
            st.last_error = e.what();
            return false;
        }
    } else if (ext != ".toml") {
        st.last_error = "dropped '" + path + "': neither a scene file (.toml) nor a mesh (.obj, .ply, .stl, .off, .gltf, .glb, ...)";
        return false;
    }
    AppParams q = core.params();
    q.scene = scene;
    change(core, st, q);
    return core.params().scene == scene;
}

void draw_panel(AppCore& core, PanelState& st) {
    const ImGuiViewport* vp = ImGui::GetMainViewport();
    ImGui::SetNextWindowPos(vp->Pos);
    ImGui::SetNextWindowSize(ImVec2(st.width_px, vp->Size.y));
    ImGui::Begin("op-haptics", nullptr,
                 ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse |
                     ImGuiWindowFlags_NoSavedSettings);
    const float ui = ImGui::GetFontSize() / 13.0f;  // the UI's scale (high-DPI): 13 px text at 1
    ImGui::PushItemWidth(-150.0f * ui);
    // a tight layout so every section fits 800 px (1280x800)
    ImGui::PushStyleVar(ImGuiStyleVar_ItemSpacing, ImVec2(6.0f * ui, 2.0f * ui));
    ImGui::PushStyleVar(ImGuiStyleVar_FramePadding, ImVec2(4.0f * ui, 1.0f * ui));
    lessons_section(core, st);
    scene_section(core, st);
    device_section(core, st);
    coupling_section(core, st);
    model_section(core, st);
    view_section(st);
    compare_section(core, st);
    plots_section(st);
    if (!st.last_error.empty()) ImGui::TextColored(ImVec4(0.85f, 0.1f, 0.1f, 1.0f), "%s", st.last_error.c_str());
    ImGui::PopStyleVar(2);
    ImGui::PopItemWidth();
    ImGui::End();
    draw_overlays(core, st);
}

void draw_overlays(const AppCore& core, PanelState& st) {
    if (st.compare) {
        draw_compare_strip(st.compare->left(), st.compare->right(), st.compare->left_label(), st.compare->right_label(),
                           st.strip, st.width_px);
        compare_labels(*st.compare, st);
    } else {
        draw_plot_strip(core, st.strip, st.width_px);
    }
    if (st.show.displacement) displacement_bar(st.show, st.width_px, st.strip_px());
    view_legend(core, st);
}

}  // namespace oph::app
