// A live plot with axes (Dear ImGui, no GL): a time axis in seconds over a chosen window, a
// value axis with its unit and "nice" ticks, a legend, and a hover readout of every line at
// the time under the mouse. Lines may be stacked (the paper's Fig. 8 breakdown: each band
// on the ones before it, the top the total).
#pragma once

#include <string>
#include <vector>

#include <imgui.h>

#include "app/core/plots.hpp"

namespace oph::app {

struct PlotLine {
    const Series* series = nullptr;
    std::string label;
    ImU32 color = IM_COL32(30, 90, 200, 255);
    bool stacked = false;  ///< a band on the stacked lines before it (their samples align)
};

struct AxisPlotSpec {
    std::string title;       ///< above the plot, with the unit: "force (N)"
    double window_s = 5.0;   ///< the time axis spans [t_end_s - window_s, t_end_s]
    double t_end_s = 0.0;
    bool from_zero = false;  ///< the value axis starts at 0
    ImVec2 size{300.0f, 100.0f};
    std::string empty_text;  ///< shown instead of lines when no line has a sample
};

/// The value range [lo, hi] the plot shows for `lines` over [t0, t1]: their extremes (the
/// stacked lines' sums), padded by 5 % (at least 1e-3), from 0 with from_zero.
void plot_value_range(const std::vector<PlotLine>& lines, double t0, double t1, bool from_zero, double& lo, double& hi);

/// Draws the plot at the cursor as one item of `spec.size` pixels.
void axis_plot(const char* id, const AxisPlotSpec& spec, const std::vector<PlotLine>& lines);

}  // namespace oph::app
