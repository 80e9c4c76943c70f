// Line / scatter plots rendered to an RGB Image, for experiment reports:
// force and position curves, error-vs-time scatter with log axes and a
// Pareto front.  Self-contained: a built-in 5x7 bitmap font, anti-aliased
// lines, "nice" ticks (decades on log axes), grid, legend, title, labels.
// This is the public header; the implementation is split by role into
// plot.cpp (figures, stacking, Pareto front), axes.cpp (ticks, mapping,
// layout, legend), draw.cpp (lines, markers, fills) and font.cpp (text).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "app/report/png.hpp"

namespace oph::report {

struct Color {
    std::uint8_t r = 0, g = 0, b = 0;
};

// A ten-colour qualitative palette (Tableau 10); palette(i) wraps around.
Color palette(std::size_t i);

struct Series {
    std::string label;  // empty: not listed in the legend
    std::vector<double> x, y;
    Color color = palette(0);
    bool line = true;
    bool markers = false;
    double line_width = 1.6;  // pixels
    double marker_radius = 3.0;  // pixels
};

struct AxisRange {
    double lo = 0.0, hi = 1.0;
};

// Best: the inside corner that covers the least drawn data (ties: top right,
// top left, bottom right, bottom left).
enum class LegendPosition { Best, TopRight, TopLeft, BottomRight, BottomLeft, None };

struct PlotSpec {
    std::string title, x_label, y_label;
    bool log_x = false, log_y = false;
    int width = 900, height = 500;
    std::vector<Series> series;
    // Fixed axis ranges; when absent, the range covers the finite data and is
    // widened to whole tick steps (whole decades on log axes).
    std::optional<AxisRange> x_range, y_range;
    LegendPosition legend = LegendPosition::Best;
    int text_scale = 2;  // pixel size of one font dot (the font is 5x7 dots)
};

// One axis after range resolution: [lo, hi] in data units, its ticks and
// their labels.  Log axes keep data units too (lo, hi > 0).
struct Axis {
    double lo = 0.0, hi = 1.0;
    bool log = false;
    std::vector<double> major;             // labelled ticks, grid lines
    std::vector<std::string> labels;       // one per major tick
    std::vector<double> minor;             // log axes: 2..9 x decade
};

// Where the plot area lies in the image and how data maps to pixels.  Pixel
// coordinates are continuous, with pixel (i, j) centred at (i, j); left/right
// and top/bottom are the pixel columns/rows of the frame.
struct PlotLayout {
    int width = 0, height = 0;
    int left = 0, top = 0, right = 0, bottom = 0;
    Axis x, y;

    double x_to_px(double x_value) const;  // NaN for values a log axis cannot show
    double y_to_px(double y_value) const;
};

// The layout render_plot uses for `spec` (same ranges, ticks and margins).
PlotLayout compute_layout(const PlotSpec& spec);

Image render_plot(const PlotSpec& spec);
// Renders and writes a PNG; throws std::runtime_error naming the path.
void save_plot(const PlotSpec& spec, const std::string& path);

// Panels one above another, centred, padded with white to the widest.
Image stack_vertically(const std::vector<Image>& panels);
// Panels side by side, top-aligned, padded with white to the tallest.
Image stack_horizontally(const std::vector<Image>& panels);

// Indices of the points not dominated when minimising both x and y (for
// example error vs. time), sorted by increasing x; non-finite points skipped.
std::vector<std::size_t> pareto_front(const std::vector<double>& x, const std::vector<double>& y);

// "Nice" tick values (1, 2, 2.5 or 5 x 10^k steps) covering [lo, hi] with
// about `target` intervals; exposed for tests and for callers' own axes.
std::vector<double> nice_ticks(double lo, double hi, int target);
// Short label for a tick value, given the tick step (avoids "-0", uses
// exponent form for very large or very small magnitudes).
std::string format_tick(double value, double step);

// A sequential colour map for a magnitude: t in [0, 1] (clamped; NaN as 0) from pale
// cream (0) through green-teal and blue to deep violet (1), darker at every step, so the
// order reads in grey too.
Color sequential_color(double t);

// A vertical colour bar of sequential_color over [lo, hi] (hi at the top): the gradient,
// "nice" ticks with their labels right of it, and `label` above it.
struct ColorBarSpec {
    double lo = 0.0, hi = 1.0;
    std::string label;
    std::string top_label;  // beside hi's tick when given: "and more" for a clamped scale
    int height = 400;     // pixels, the whole image
    int bar_width = 22;   // pixels
    int text_scale = 2;
};
Image render_color_bar(const ColorBarSpec& spec);

// Text in the built-in font: width/height in pixels at `scale`.
int text_width(const std::string& text, int scale);
int text_height(int scale);
// Draws `text` with its top-left corner at (x, y); vertical text reads
// bottom to top, with (x, y) its top-left corner after rotation.
void draw_text(Image& image, int x, int y, const std::string& text, Color color, int scale,
               bool vertical = false);

}  // namespace oph::report
