#include "app/shell/axis_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "app/report/plot.hpp"

namespace oph::app {

namespace {

constexpr ImU32 kAxis = IM_COL32(90, 90, 90, 255);
constexpr ImU32 kGrid = IM_COL32(215, 215, 220, 255);
constexpr ImU32 kText = IM_COL32(30, 30, 30, 255);

// the value of a line at sample i, on the stacked lines before it when it is stacked
float stacked_value(const std::vector<PlotLine>& lines, std::size_t which, int i) {
    float v = lines[which].series->value(i);
    if (!lines[which].stacked) return v;
    for (std::size_t k = 0; k < which; ++k)
        if (lines[k].stacked && i < lines[k].series->count()) v += lines[k].series->value(i);
    return v;
}

struct Frame {
    ImVec2 lo, hi;  // the data area, in screen pixels
    double t0, t1, v0, v1;
    float x(double t) const { return lo.x + static_cast<float>((t - t0) / (t1 - t0)) * (hi.x - lo.x); }
    float y(double v) const { return hi.y - static_cast<float>((v - v0) / (v1 - v0)) * (hi.y - lo.y); }
};

void draw_axes(ImDrawList* d, const Frame& f) {
    char label[32];
    const std::vector<double> vt = report::nice_ticks(f.v0, f.v1, 3);
    const double vstep = vt.size() > 1 ? vt[1] - vt[0] : 1.0;
    for (const double v : vt) {
        if (v < f.v0 || v > f.v1) continue;
        const float y = f.y(v);
        d->AddLine(ImVec2(f.lo.x, y), ImVec2(f.hi.x, y), kGrid);
        std::snprintf(label, sizeof label, "%s", report::format_tick(v, vstep).c_str());
        const float w = ImGui::CalcTextSize(label).x, top = y - 0.5f * ImGui::GetFontSize();
        if (top < f.lo.y - 1.0f) continue;  // would run into the title above the frame
        d->AddText(ImVec2(f.lo.x - w - 4.0f, top), kText, label);
    }
    const char* unit = "t (s)";
    const float unit_x = f.hi.x - ImGui::CalcTextSize(unit).x;
    const std::vector<double> tt = report::nice_ticks(f.t0, f.t1, 5);
    const double tstep = tt.size() > 1 ? tt[1] - tt[0] : 1.0;
    for (const double t : tt) {
        if (t < f.t0 || t > f.t1) continue;
        const float x = f.x(t);
        d->AddLine(ImVec2(x, f.lo.y), ImVec2(x, f.hi.y), kGrid);
        std::snprintf(label, sizeof label, "%s", report::format_tick(t, tstep).c_str());
        const float w = ImGui::CalcTextSize(label).x;
        if (x + 0.5f * w < unit_x - 6.0f)  // the unit's place at the right end stays clear
            d->AddText(ImVec2(x - 0.5f * w, f.hi.y + 1.0f), kText, label);
    }
    d->AddRect(f.lo, f.hi, kAxis);
    d->AddText(ImVec2(unit_x, f.hi.y + 1.0f), kText, unit);
}

void draw_lines(ImDrawList* d, const Frame& f, const std::vector<PlotLine>& lines) {
    std::vector<ImVec2> pts;
    std::vector<int> index;  // the sample behind each point
    for (std::size_t k = 0; k < lines.size(); ++k) {
        const Series& s = *lines[k].series;
        pts.clear();
        index.clear();
        for (int i = std::max(0, s.first_at_or_after(f.t0) - 1); i < s.count(); ++i) {
            const double v = std::clamp(static_cast<double>(stacked_value(lines, k, i)), f.v0, f.v1);
            pts.emplace_back(std::clamp(f.x(s.time(i)), f.lo.x, f.hi.x), f.y(v));
            index.push_back(i);
        }
        if (pts.size() < 2) continue;
        if (lines[k].stacked) {  // the band down to the stacked line below it (or the axis)
            const ImU32 fill = (lines[k].color & 0x00FFFFFFu) | 0x70000000u;
            const auto below = [&](int i) {
                return k == 0 || !lines[k - 1].stacked
                           ? f.v0
                           : std::clamp(static_cast<double>(stacked_value(lines, k - 1, i)), f.v0, f.v1);
            };
            for (std::size_t j = 1; j < pts.size(); ++j)
                d->AddQuadFilled(pts[j - 1], pts[j], ImVec2(pts[j].x, f.y(below(index[j]))),
                                 ImVec2(pts[j - 1].x, f.y(below(index[j - 1]))), fill);
        }
        d->AddPolyline(pts.data(), static_cast<int>(pts.size()), lines[k].color, ImDrawFlags_None, 1.5f);
    }
}

void draw_legend(ImDrawList* d, const Frame& f, const std::vector<PlotLine>& lines) {
    float x = f.lo.x + 6.0f;
    const float y = f.lo.y + 2.0f;
    for (const PlotLine& l : lines) {
        d->AddLine(ImVec2(x, y + 7.0f), ImVec2(x + 14.0f, y + 7.0f), l.color, 2.5f);
        d->AddText(ImVec2(x + 17.0f, y), kText, l.label.c_str());
        x += 26.0f + ImGui::CalcTextSize(l.label.c_str()).x;
    }
}

// the readout at the time under the mouse: a vertical line and every line's value there
void draw_hover(ImDrawList* d, const Frame& f, const AxisPlotSpec& spec, const std::vector<PlotLine>& lines) {
    const double t = f.t0 + (ImGui::GetIO().MousePos.x - f.lo.x) / (f.hi.x - f.lo.x) * (f.t1 - f.t0);
    d->AddLine(ImVec2(f.x(t), f.lo.y), ImVec2(f.x(t), f.hi.y), kAxis);
    ImGui::BeginTooltip();
    ImGui::Text("t = %.3f s", t);
    for (const PlotLine& l : lines) {
        const Series& s = *l.series;
        const int i = std::min(s.first_at_or_after(t), s.count() - 1);
        if (i < 0) continue;
        ImGui::TextColored(ImGui::ColorConvertU32ToFloat4(l.color), "%s: %.4g", l.label.c_str(),
                           static_cast<double>(s.value(i)));
    }
    ImGui::TextDisabled("%s", spec.title.c_str());
    ImGui::EndTooltip();
}

}  // namespace

void plot_value_range(const std::vector<PlotLine>& lines, double t0, double t1, bool from_zero, double& lo, double& hi) {
    lo = 1e300;
    hi = -1e300;
    for (std::size_t k = 0; k < lines.size(); ++k) {
        const Series& s = *lines[k].series;
        for (int i = s.first_at_or_after(t0); i < s.count() && s.time(i) <= t1; ++i) {
            const double v = stacked_value(lines, k, i);
            if (!std::isfinite(v)) continue;
            lo = std::min(lo, v);
            hi = std::max(hi, v);
        }
    }
    if (lo > hi) lo = hi = 0.0;
    if (from_zero) lo = std::min(lo, 0.0);
    const double pad = std::max(0.05 * (hi - lo), 1e-3);
    if (!from_zero || lo < 0.0) lo -= pad;
    hi += pad;
}

void axis_plot(const char* id, const AxisPlotSpec& spec, const std::vector<PlotLine>& lines) {
    ImGui::PushID(id);
    const ImVec2 at = ImGui::GetCursorScreenPos();
    ImGui::InvisibleButton("plot", spec.size);
    const bool hovered = ImGui::IsItemHovered();
    ImDrawList* d = ImGui::GetWindowDrawList();
    const float line_h = ImGui::GetFontSize();
    d->AddText(at, kText, spec.title.c_str());
    Frame f;
    // the window ends at t_end_s, or starts at 0 while the session is younger than it
    const double span = std::max(spec.window_s, 1e-3);
    f.t0 = std::max(0.0, spec.t_end_s - span);
    f.t1 = f.t0 + span;
    plot_value_range(lines, f.t0, f.t1, spec.from_zero, f.v0, f.v1);
    float label_w = 0.0f;  // the value axis's widest tick label sets the left margin
    const std::vector<double> vt = report::nice_ticks(f.v0, f.v1, 3);
    for (const double v : vt)
        label_w = std::max(label_w, ImGui::CalcTextSize(report::format_tick(v, vt.size() > 1 ? vt[1] - vt[0] : 1.0).c_str()).x);
    f.lo = ImVec2(at.x + label_w + 8.0f, at.y + line_h + 2.0f);
    f.hi = ImVec2(at.x + spec.size.x - 4.0f, at.y + spec.size.y - line_h - 2.0f);
    d->AddRectFilled(f.lo, f.hi, IM_COL32(255, 255, 255, 255));
    bool any = false;
    for (const PlotLine& l : lines) any |= l.series->count() > 0;
    if (!any || f.hi.y - f.lo.y < 8.0f) {
        d->AddRect(f.lo, f.hi, kAxis);
        d->AddText(ImVec2(f.lo.x + 6.0f, f.lo.y + 4.0f), IM_COL32(120, 120, 120, 255),
                   spec.empty_text.empty() ? "no samples yet" : spec.empty_text.c_str());
        ImGui::PopID();
        return;
    }
    d->PushClipRect(at, ImVec2(at.x + spec.size.x, at.y + spec.size.y), true);
    draw_axes(d, f);
    d->PushClipRect(f.lo, f.hi, true);
    draw_lines(d, f, lines);
    d->PopClipRect();
    draw_legend(d, f, lines);
    d->PopClipRect();
    const ImVec2 m = ImGui::GetIO().MousePos;
    if (hovered && m.x >= f.lo.x && m.x <= f.hi.x) draw_hover(d, f, spec, lines);
    ImGui::PopID();
}

}  // namespace oph::app
