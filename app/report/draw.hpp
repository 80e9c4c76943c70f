// Internal to app/report: pixel writes, anti-aliased lines, discs and fills,
// and one data series drawn through a plot layout.  Callers use plot.hpp.
#pragma once

#include <cstddef>
#include <vector>

#include "app/report/plot.hpp"

namespace oph::report::detail {

// Sets one pixel; coordinates outside the image are ignored.
void put_pixel(Image& img, int x, int y, Color c);
// Mixes `c` over one pixel with opacity `alpha` (clamped to at most 1).
void blend_pixel(Image& img, int x, int y, Color c, double alpha);
// The inclusive rectangle [x0, x1] x [y0, y1], clipped to the image.
void fill_rect(Image& img, int x0, int y0, int x1, int y1, Color c, double alpha = 1.0);
// One-pixel horizontal / vertical lines, inclusive of both ends.
void hline(Image& img, int x0, int x1, int y, Color c);
void vline(Image& img, int x, int y0, int y1, Color c);

// Anti-aliased coverage over a clip rectangle.  Shapes take the maximum
// coverage, so overlapping segments of one polyline do not darken joints.
class Coverage {
public:
    Coverage(int x0, int y0, int x1, int y1);

    // A segment of width 2*half_width with round caps.
    void segment(double ax, double ay, double bx, double by, double half_width);
    void disc(double cx, double cy, double radius);
    // Blends `c` into `img` with the accumulated coverage as opacity.
    void composite(Image& img, Color c) const;
    void clear();

private:
    void cover(int x, int y, double c);

    int x0_, y0_, w_, h_;
    std::vector<float> a_;
};

// One series' line (with gaps at non-finite points) and markers, drawn into
// `layer` (cleared first) and composited onto `img` in the series colour.
void draw_series(Image& img, Coverage& layer, const PlotLayout& L, const Series& s);

}  // namespace oph::report::detail
