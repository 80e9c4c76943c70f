// Internal to app/report: the plot's style colours and the legend.  Ticks,
// axis ranges and the data-to-pixel mapping (nice_ticks, format_tick,
// compute_layout, PlotLayout::x_to_px / y_to_px) are declared in plot.hpp and
// defined in axes.cpp.
#pragma once

#include "app/report/plot.hpp"

namespace oph::report::detail {

constexpr Color kBlack{0, 0, 0};
constexpr Color kText{20, 20, 20};
constexpr Color kGridMajor{222, 222, 222};
constexpr Color kGridMinor{240, 240, 240};
constexpr Color kLegendBorder{150, 150, 150};
constexpr Color kWhite{255, 255, 255};

// The legend box of the labelled series, at spec.legend (Best: the inside
// corner covering the least drawn data, judged from `img` as drawn so far).
void draw_legend(Image& img, const PlotLayout& L, const PlotSpec& spec);

}  // namespace oph::report::detail
