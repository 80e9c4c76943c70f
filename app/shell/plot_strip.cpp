#include "app/shell/plot_strip.hpp"

#include <cstdio>

#include <imgui.h>

#include "app/shell/axis_plot.hpp"

namespace oph::app {

namespace {

constexpr ImU32 kBlue = IM_COL32(31, 119, 180, 255);
constexpr ImU32 kOrange = IM_COL32(230, 120, 20, 255);
constexpr ImU32 kGreen = IM_COL32(44, 160, 44, 255);
constexpr ImU32 kRed = IM_COL32(214, 39, 40, 255);
constexpr ImU32 kPurple = IM_COL32(148, 103, 189, 255);
constexpr ImU32 kGrey = IM_COL32(110, 110, 110, 255);

// opens the strip's window; false when there is no room
bool begin_strip(const PlotStripState& st, float x0_px, const char* name) {
    const ImGuiViewport* vp = ImGui::GetMainViewport();
    const float w = vp->Size.x - x0_px;
    if (w < 200.0f || st.height_px < 60.0f) return false;
    ImGui::SetNextWindowPos(ImVec2(vp->Pos.x + x0_px, vp->Pos.y + vp->Size.y - st.height_px));
    ImGui::SetNextWindowSize(ImVec2(w, st.height_px));
    ImGui::PushStyleVar(ImGuiStyleVar_WindowPadding, ImVec2(4.0f, 4.0f));
    ImGui::PushStyleVar(ImGuiStyleVar_ItemSpacing, ImVec2(6.0f, 2.0f));
    ImGui::Begin(name, nullptr,
                 ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse |
                     ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoTitleBar | ImGuiWindowFlags_NoScrollbar);
    return true;
}

void end_strip() {
    ImGui::End();
    ImGui::PopStyleVar(2);
}

// a grid cell's size for `columns` x `rows` plots filling the window below the cursor
ImVec2 cell(int columns, int rows) {
    const ImVec2 avail = ImGui::GetContentRegionAvail();
    const float gap = ImGui::GetStyle().ItemSpacing.x;
    return ImVec2((avail.x - gap * static_cast<float>(columns - 1)) / static_cast<float>(columns),
                  (avail.y - 2.0f * static_cast<float>(rows - 1)) / static_cast<float>(rows));
}

AxisPlotSpec spec_for(const PlotStripState& st, const char* title, double end_s, ImVec2 size, bool from_zero = false) {
    AxisPlotSpec s;
    s.title = title;
    s.window_s = st.window_s;
    s.t_end_s = end_s;
    s.size = size;
    s.from_zero = from_zero;
    return s;
}

void header(const char* what, bool held) {
    ImGui::TextUnformatted(what);
    if (held) {
        ImGui::SameLine();
        ImGui::TextColored(ImVec4(0.75f, 0.2f, 0.1f, 1.0f), "frozen (hover to read)");
    }
}

}  // namespace

const Plots& plots_to_show(const AppCore& core, PlotStripState& st, int slot, bool hold, double& end_s) {
    std::unique_ptr<Plots>& h = st.held[slot];
    if (!hold) {
        h.reset();
        end_s = core.time_s();
        return core.plots();
    }
    if (!h) {
        h = std::make_unique<Plots>(core.plots());
        st.held_end_s[slot] = core.time_s();
    }
    end_s = st.held_end_s[slot];
    return *h;
}

void draw_plot_strip(const AppCore& core, PlotStripState& st, float x0_px) {
    if (!st.shown) return;
    const bool hold = st.freeze || core.paused();
    double end_s = 0.0;
    const Plots& p = plots_to_show(core, st, 0, hold, end_s);
    if (!begin_strip(st, x0_px, "plots")) return;
    header("live plots: simulated time (s); hover for values", hold);
    const ImVec2 c = cell(2, 2);
    axis_plot("force", spec_for(st, "force (N)", end_s, c),
              {{&p.force_N, "|F|", kBlue}, {&p.force_y_N, "F_y", kOrange}});
    ImGui::SameLine();
    axis_plot("height", spec_for(st, "height (mm), as in Fig. 7", end_s, c),
              {{&p.device_y_mm, "device", kPurple}, {&p.proxy_y_mm, "proxy", kRed}, {&p.particle_y_mm, "particle", kGreen}});
    AxisPlotSpec time = spec_for(st, "time per step (us), as in Fig. 8", end_s, c, true);
    if (!core.measure_timing()) time.empty_text = "timing not shown (deterministic)";
    static const Series none;
    const bool timed = core.measure_timing();
    axis_plot("time", time,
              {{timed ? &p.haptic_us : &none, "haptic", kPurple, true},
               {timed ? &p.deform_us : &none, "deform", kBlue, true},
               {timed ? &p.blend_us : &none, "blend", kGreen, true},
               {timed ? &p.total_us : &none, "total", kGrey}});
    ImGui::SameLine();
    const HapticRate r = core.haptic_rate();
    char title[128];
    if (r.measured)
        std::snprintf(title, sizeof title, "haptic loop: %.1f Hz, p99 period %.0f us (%lu overruns)", r.rate_hz,
                      r.p99_period_us, r.overruns);
    else
        std::snprintf(title, sizeof title, "haptic loop");
    AxisPlotSpec loop = spec_for(st, title, end_s, c, true);
    loop.empty_text = core.runtime() == Runtime::Lockstep ? "lockstep: 1 kHz simulated, not timed" : "measuring ...";
    axis_plot("loop", loop, {{&p.p99_jitter_us, "p99 period - 1 ms (us)", kRed}});
    end_strip();
}

void draw_compare_strip(const AppCore& a, const AppCore& b, const std::string& label_a, const std::string& label_b,
                        PlotStripState& st, float x0_px) {
    if (!st.shown) return;
    const bool hold = st.freeze || a.paused() || b.paused();
    double end_a = 0.0, end_b = 0.0;
    const Plots& pa = plots_to_show(a, st, 0, hold, end_a);
    const Plots& pb = plots_to_show(b, st, 1, hold, end_b);
    if (!begin_strip(st, x0_px, "compare plots")) return;
    header("both sessions, one input; hover for values", hold);
    const HapticRate ra = a.haptic_rate(), rb = b.haptic_rate();
    if (ra.measured && rb.measured) {  // each half's own 1 kHz loop
        ImGui::SameLine();
        ImGui::TextDisabled("| 1 kHz loops: %s %.0f Hz, p99 %.0f us; %s %.0f Hz, p99 %.0f us", label_a.c_str(), ra.rate_hz,
                            ra.p99_period_us, label_b.c_str(), rb.rate_hz, rb.p99_period_us);
    }
    const ImVec2 c = cell(2, 1);
    const double end_s = std::max(end_a, end_b);
    axis_plot("force", spec_for(st, "force |F| (N)", end_s, c, true),
              {{&pa.force_N, label_a, kBlue}, {&pb.force_N, label_b, kOrange}});
    ImGui::SameLine();
    axis_plot("height", spec_for(st, "height (mm): device and each proxy", end_s, c),
              {{&pa.device_y_mm, "device", kPurple},
               {&pa.proxy_y_mm, label_a + " proxy", kBlue},
               {&pb.proxy_y_mm, label_b + " proxy", kOrange}});
    end_strip();
}

void plot_strip_controls(PlotStripState& st) {
    ImGui::Checkbox("plots", &st.shown);
    ImGui::SameLine();
    ImGui::Checkbox("freeze", &st.freeze);
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("hold the plots as they are (a pause holds them too)");
    ImGui::SameLine();
    char label[16];
    std::snprintf(label, sizeof label, "%.0f s", st.window_s);
    ImGui::SetNextItemWidth(70.0f);
    if (ImGui::BeginCombo("window", label)) {
        for (const double w : kPlotWindows_s) {
            std::snprintf(label, sizeof label, "%.0f s", w);
            if (ImGui::Selectable(label, w == st.window_s)) st.window_s = w;
        }
        ImGui::EndCombo();
    }
}

}  // namespace oph::app
