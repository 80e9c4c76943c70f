// The live plots with axes, in a strip along the bottom of the view (Dear ImGui, no GL): the
// force, the heights of the paper's Fig. 7, the time per step of its Fig. 8 (stacked) and
// the haptic loop's period; in the compare view, both sessions' forces on one plot. A pause
// (the core's, or the strip's own "freeze") holds a copy of the plots for discussion; the
// hover readout works on it.
#pragma once

#include <memory>
#include <string>

#include "app/core/app_core.hpp"

namespace oph::app {

struct PlotStripState {
    bool shown = true;
    double window_s = 5.0;  ///< the time axes' span (s)
    bool freeze = false;    ///< held by hand (a paused core holds them too)
    /// The plots held while frozen (one per session shown), and their end time (s).
    std::unique_ptr<Plots> held[2];
    double held_end_s[2] = {0.0, 0.0};
    float height_px = 250.0f;
};

/// The window spans the strip offers (s).
inline constexpr double kPlotWindows_s[] = {1.0, 2.0, 5.0, 10.0, 20.0};

/// The plots to draw for `core` (slot 0 or 1): the live ones, or while `hold` a copy taken
/// when it began (released when it ends).
const Plots& plots_to_show(const AppCore& core, PlotStripState& st, int slot, bool hold, double& end_s);

/// The strip for one session: 2 x 2 plots in the rectangle right of x0_px, height_px tall,
/// along the bottom of the main viewport.
void draw_plot_strip(const AppCore& core, PlotStripState& st, float x0_px);

/// The compare view's strip: both sessions' |F| on one plot, their device and proxy heights
/// on another, labelled by `label_a` and `label_b`.
void draw_compare_strip(const AppCore& a, const AppCore& b, const std::string& label_a, const std::string& label_b,
                        PlotStripState& st, float x0_px);

/// The strip's controls (for the panel): shown, window, freeze.
void plot_strip_controls(PlotStripState& st);

}  // namespace oph::app
