#include "app/report/plot.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>

#include "app/report/axes.hpp"
#include "app/report/draw.hpp"
#include "app/report/font.hpp"

namespace oph::report {

using namespace detail;

Color palette(std::size_t i) {
    static constexpr std::array<Color, 10> kTab10 = {{
        {31, 119, 180}, {255, 127, 14}, {44, 160, 44}, {214, 39, 40}, {148, 103, 189},
        {140, 86, 75}, {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207},
    }};
    return kTab10[i % kTab10.size()];
}

Image render_plot(const PlotSpec& spec) {
    const PlotLayout L = compute_layout(spec);
    Image img = make_image(L.width, L.height);
    const int scale = std::max(1, spec.text_scale);
    const int th = text_height(scale);
    constexpr int kTick = 5;

    auto xpix = [&](double v) { return static_cast<int>(std::lround(L.x_to_px(v))); };
    auto ypix = [&](double v) { return static_cast<int>(std::lround(L.y_to_px(v))); };

    // Grid: minor (log decades' 2..9) under major.
    for (double v : L.x.minor) {
        const int px = xpix(v);
        if (px > L.left && px < L.right) vline(img, px, L.top + 1, L.bottom - 1, kGridMinor);
    }
    for (double v : L.y.minor) {
        const int py = ypix(v);
        if (py > L.top && py < L.bottom) hline(img, L.left + 1, L.right - 1, py, kGridMinor);
    }
    for (double v : L.x.major) {
        const int px = xpix(v);
        if (px > L.left && px < L.right) vline(img, px, L.top + 1, L.bottom - 1, kGridMajor);
    }
    for (double v : L.y.major) {
        const int py = ypix(v);
        if (py > L.top && py < L.bottom) hline(img, L.left + 1, L.right - 1, py, kGridMajor);
    }

    // Frame, then the data clipped to the frame (a curve along an axis limit
    // stays visible on top of the frame).
    hline(img, L.left, L.right, L.top, kBlack);
    hline(img, L.left, L.right, L.bottom, kBlack);
    vline(img, L.left, L.top, L.bottom, kBlack);
    vline(img, L.right, L.top, L.bottom, kBlack);
    Coverage layer(L.left, L.top, L.right, L.bottom);
    for (const Series& s : spec.series) draw_series(img, layer, L, s);

    // Ticks.
    for (double v : L.x.minor) {
        const int px = xpix(v);
        if (px >= L.left && px <= L.right) vline(img, px, L.bottom + 1, L.bottom + 3, kBlack);
    }
    for (double v : L.y.minor) {
        const int py = ypix(v);
        if (py >= L.top && py <= L.bottom) hline(img, L.left - 3, L.left - 1, py, kBlack);
    }

    // X tick labels; skip every other one if they would collide.
    int x_every = 1;
    for (; x_every < 8; ++x_every) {
        bool overlap = false;
        int last_end = std::numeric_limits<int>::min();
        for (std::size_t i = 0; i < L.x.major.size(); i += static_cast<std::size_t>(x_every)) {
            const int w = text_width(L.x.labels[i], scale);
            const int start = xpix(L.x.major[i]) - w / 2;
            if (start < last_end + 3 * scale) overlap = true;
            last_end = start + w;
        }
        if (!overlap) break;
    }
    for (std::size_t i = 0; i < L.x.major.size(); ++i) {
        const int px = xpix(L.x.major[i]);
        if (px < L.left - 1 || px > L.right + 1) continue;
        vline(img, px, L.bottom + 1, L.bottom + kTick, kBlack);
        if (i % static_cast<std::size_t>(x_every) == 0)
            draw_text_centered(img, px, L.bottom + kTick + 5, L.x.labels[i], kText, scale);
    }
    int y_every = 1;
    for (; y_every < 8; ++y_every) {
        bool overlap = false;
        for (std::size_t i = 0; i + static_cast<std::size_t>(y_every) < L.y.major.size();
             i += static_cast<std::size_t>(y_every))
            if (std::abs(ypix(L.y.major[i]) - ypix(L.y.major[i + static_cast<std::size_t>(y_every)])) < th + 3)
                overlap = true;
        if (!overlap) break;
    }
    for (std::size_t i = 0; i < L.y.major.size(); ++i) {
        const int py = ypix(L.y.major[i]);
        if (py < L.top - 1 || py > L.bottom + 1) continue;
        hline(img, L.left - kTick, L.left - 1, py, kBlack);
        if (i % static_cast<std::size_t>(y_every) == 0) {
            const int w = text_width(L.y.labels[i], scale);
            draw_text(img, L.left - kTick - 5 - w, py - (kGlyphH * scale) / 2, L.y.labels[i], kText, scale);
        }
    }

    // Labels and title.
    if (!spec.x_label.empty())
        draw_text_centered(img, (L.left + L.right) / 2, L.bottom + kTick + 5 + th + 10, spec.x_label, kText, scale);
    if (!spec.y_label.empty()) {
        const int w = text_width(spec.y_label, scale);
        draw_text(img, 12, (L.top + L.bottom) / 2 - w / 2, spec.y_label, kText, scale, true);
    }
    if (!spec.title.empty()) {
        const int x = (L.left + L.right) / 2 - text_width(spec.title, scale) / 2;
        draw_text(img, x, 12, spec.title, kBlack, scale);
        draw_text(img, x + 1, 12, spec.title, kBlack, scale);  // faux bold
    }

    draw_legend(img, L, spec);
    return img;
}

void save_plot(const PlotSpec& spec, const std::string& path) { write_png(render_plot(spec), path); }

Image stack_vertically(const std::vector<Image>& panels) {
    int w = 0, h = 0;
    for (const Image& p : panels) {
        if (p.width <= 0 || p.height <= 0) continue;
        w = std::max(w, p.width);
        h += p.height;
    }
    Image out = make_image(w, h);
    int y0 = 0;
    for (const Image& p : panels) {
        if (p.width <= 0 || p.height <= 0) continue;
        if (p.rgb.size() != static_cast<std::size_t>(p.width) * static_cast<std::size_t>(p.height) * 3u)
            throw std::runtime_error("stack_vertically: panel pixel buffer has the wrong size");
        const int x0 = (w - p.width) / 2;
        for (int y = 0; y < p.height; ++y)
            std::copy_n(p.rgb.begin() + static_cast<std::ptrdiff_t>(y) * p.width * 3, p.width * 3,
                        out.rgb.begin() + (static_cast<std::ptrdiff_t>(y0 + y) * w + x0) * 3);
        y0 += p.height;
    }
    return out;
}

Image stack_horizontally(const std::vector<Image>& panels) {
    int w = 0, h = 0;
    for (const Image& p : panels) {
        if (p.width <= 0 || p.height <= 0) continue;
        h = std::max(h, p.height);
        w += p.width;
    }
    Image out = make_image(w, h);
    int x0 = 0;
    for (const Image& p : panels) {
        if (p.width <= 0 || p.height <= 0) continue;
        if (p.rgb.size() != static_cast<std::size_t>(p.width) * static_cast<std::size_t>(p.height) * 3u)
            throw std::runtime_error("stack_horizontally: panel pixel buffer has the wrong size");
        for (int y = 0; y < p.height; ++y)
            std::copy_n(p.rgb.begin() + static_cast<std::ptrdiff_t>(y) * p.width * 3, p.width * 3,
                        out.rgb.begin() + (static_cast<std::ptrdiff_t>(y) * w + x0) * 3);
        x0 += p.width;
    }
    return out;
}

std::vector<std::size_t> pareto_front(const std::vector<double>& x, const std::vector<double>& y) {
    std::vector<std::size_t> idx;
    const std::size_t n = std::min(x.size(), y.size());
    for (std::size_t i = 0; i < n; ++i)
        if (std::isfinite(x[i]) && std::isfinite(y[i])) idx.push_back(i);
    std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) {
        return x[a] != x[b] ? x[a] < x[b] : y[a] < y[b];
    });
    std::vector<std::size_t> front;
    double best_y = std::numeric_limits<double>::infinity();
    for (std::size_t i : idx)
        if (y[i] < best_y) {
            front.push_back(i);
            best_y = y[i];
        }
    return front;
}

}  // namespace oph::report
