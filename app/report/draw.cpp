#include "app/report/draw.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace oph::report::detail {

namespace {

// Clamps a pixel coordinate into int range before conversion.
int to_pixel(double v) {
    if (!(v > -1e6)) return -1000000;
    if (!(v < 1e6)) return 1000000;
    return static_cast<int>(std::floor(v));
}

}  // namespace

void put_pixel(Image& img, int x, int y, Color c) {
    if (x < 0 || y < 0 || x >= img.width || y >= img.height) return;
    std::uint8_t* p = img.rgb.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(img.width) +
                                        static_cast<std::size_t>(x)) * 3u;
    p[0] = c.r;
    p[1] = c.g;
    p[2] = c.b;
}

void blend_pixel(Image& img, int x, int y, Color c, double alpha) {
    if (x < 0 || y < 0 || x >= img.width || y >= img.height || alpha <= 0.0) return;
    alpha = std::min(alpha, 1.0);
    std::uint8_t* p = img.rgb.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(img.width) +
                                        static_cast<std::size_t>(x)) * 3u;
    auto mix = [alpha](std::uint8_t under, std::uint8_t over) {
        return static_cast<std::uint8_t>(std::lround(under * (1.0 - alpha) + over * alpha));
    };
    p[0] = mix(p[0], c.r);
    p[1] = mix(p[1], c.g);
    p[2] = mix(p[2], c.b);
}

void fill_rect(Image& img, int x0, int y0, int x1, int y1, Color c, double alpha) {
    for (int y = std::max(y0, 0); y <= std::min(y1, img.height - 1); ++y)
        for (int x = std::max(x0, 0); x <= std::min(x1, img.width - 1); ++x) blend_pixel(img, x, y, c, alpha);
}

void hline(Image& img, int x0, int x1, int y, Color c) {
    for (int x = std::min(x0, x1); x <= std::max(x0, x1); ++x) put_pixel(img, x, y, c);
}

void vline(Image& img, int x, int y0, int y1, Color c) {
    for (int y = std::min(y0, y1); y <= std::max(y0, y1); ++y) put_pixel(img, x, y, c);
}

Coverage::Coverage(int x0, int y0, int x1, int y1)
    : x0_(x0), y0_(y0), w_(std::max(0, x1 - x0 + 1)), h_(std::max(0, y1 - y0 + 1)),
      a_(static_cast<std::size_t>(w_) * static_cast<std::size_t>(h_), 0.0f) {}

void Coverage::segment(double ax, double ay, double bx, double by, double half_width) {
    const double reach = half_width + 1.0;
    const int xa = std::max(x0_, to_pixel(std::min(ax, bx) - reach));
    const int xb = std::min(x0_ + w_ - 1, to_pixel(std::max(ax, bx) + reach) + 1);
    const int ya = std::max(y0_, to_pixel(std::min(ay, by) - reach));
    const int yb = std::min(y0_ + h_ - 1, to_pixel(std::max(ay, by) + reach) + 1);
    if (xa > xb || ya > yb) return;
    const double dx = bx - ax, dy = by - ay;
    const double len2 = dx * dx + dy * dy;
    for (int y = ya; y <= yb; ++y) {
        for (int x = xa; x <= xb; ++x) {
            double t = len2 > 0.0 ? ((x - ax) * dx + (y - ay) * dy) / len2 : 0.0;
            t = std::clamp(t, 0.0, 1.0);
            const double ex = x - (ax + t * dx), ey = y - (ay + t * dy);
            cover(x, y, half_width + 0.5 - std::sqrt(ex * ex + ey * ey));
        }
    }
}

void Coverage::disc(double cx, double cy, double radius) {
    const int xa = std::max(x0_, to_pixel(cx - radius - 1.0));
    const int xb = std::min(x0_ + w_ - 1, to_pixel(cx + radius + 1.0) + 1);
    const int ya = std::max(y0_, to_pixel(cy - radius - 1.0));
    const int yb = std::min(y0_ + h_ - 1, to_pixel(cy + radius + 1.0) + 1);
    for (int y = ya; y <= yb; ++y)
        for (int x = xa; x <= xb; ++x)
            cover(x, y, radius + 0.5 - std::hypot(x - cx, y - cy));
}

void Coverage::composite(Image& img, Color c) const {
    for (int j = 0; j < h_; ++j)
        for (int i = 0; i < w_; ++i) {
            const float a = a_[static_cast<std::size_t>(j) * static_cast<std::size_t>(w_) +
                               static_cast<std::size_t>(i)];
            if (a > 0.0f) blend_pixel(img, x0_ + i, y0_ + j, c, a);
        }
}

void Coverage::clear() { std::fill(a_.begin(), a_.end(), 0.0f); }

void Coverage::cover(int x, int y, double c) {
    if (c <= 0.0) return;
    float& a = a_[static_cast<std::size_t>(y - y0_) * static_cast<std::size_t>(w_) +
                  static_cast<std::size_t>(x - x0_)];
    a = std::max(a, static_cast<float>(std::min(c, 1.0)));
}

void draw_series(Image& img, Coverage& layer, const PlotLayout& L, const Series& s) {
    const std::size_t n = std::min(s.x.size(), s.y.size());
    const double hw = std::max(0.25, s.line_width * 0.5);
    bool have_prev = false;
    double px = 0.0, py = 0.0;
    layer.clear();
    for (std::size_t i = 0; i < n; ++i) {
        const double x = L.x_to_px(s.x[i]);
        const double y = L.y_to_px(s.y[i]);
        if (!std::isfinite(x) || !std::isfinite(y)) {
            have_prev = false;  // a gap in the line
            continue;
        }
        if (s.line) {
            if (have_prev) layer.segment(px, py, x, y, hw);
            else if (i + 1 >= n || !std::isfinite(L.x_to_px(s.x[i + 1])) ||
                     !std::isfinite(L.y_to_px(s.y[i + 1])))
                layer.disc(x, y, std::max(hw + 0.5, 2.0));  // isolated point: a dot, so it is not lost
        }
        if (s.markers) layer.disc(x, y, s.marker_radius);
        px = x;
        py = y;
        have_prev = true;
    }
    layer.composite(img, s.color);
}

}  // namespace oph::report::detail
