// The sequential colour map and its colour bar (plot.hpp).
#include <algorithm>
#include <cmath>

#include "app/report/axes.hpp"
#include "app/report/draw.hpp"
#include "app/report/plot.hpp"

namespace oph::report {

namespace {

struct Stop {
    double t;
    double r, g, b;
};

// chosen by hand: hue turns from yellow to violet while the lightness falls
constexpr Stop kStops[] = {
    {0.00, 246, 242, 214}, {0.25, 160, 214, 170}, {0.50, 64, 168, 178}, {0.75, 48, 96, 168}, {1.00, 60, 30, 98},
};

std::uint8_t channel(double v) { return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L)); }

}  // namespace

Color sequential_color(double t) {
    if (!(t > 0.0)) t = 0.0;  // NaN too
    t = std::min(t, 1.0);
    std::size_t k = 1;
    while (k + 1 < std::size(kStops) && kStops[k].t < t) ++k;
    const Stop& a = kStops[k - 1];
    const Stop& b = kStops[k];
    const double s = (t - a.t) / (b.t - a.t);
    return {channel(a.r + s * (b.r - a.r)), channel(a.g + s * (b.g - a.g)), channel(a.b + s * (b.b - a.b))};
}

Image render_color_bar(const ColorBarSpec& spec) {
    const int scale = std::max(1, spec.text_scale);
    const int text_h = text_height(scale);
    const double lo = spec.lo, hi = spec.hi > spec.lo ? spec.hi : spec.lo + 1.0;
    const std::vector<double> ticks = nice_ticks(lo, hi, 5);
    const double step = ticks.size() > 1 ? ticks[1] - ticks[0] : hi - lo;
    std::vector<std::string> labels;
    int label_w = 0;
    for (double v : ticks) {
        labels.push_back(format_tick(v, step));
        if (!spec.top_label.empty() && std::abs(v - hi) <= 1e-9 * step) labels.back() += " " + spec.top_label;
        label_w = std::max(label_w, text_width(labels.back(), scale));
    }
    const int pad = 4 * scale;
    const int top = pad + text_h + 2 * pad;  // the label, then a gap
    const int bottom = spec.height - pad - text_h / 2 - 1;
    const int bar_x0 = pad, bar_x1 = pad + spec.bar_width - 1;
    const int tick_len = 3 * scale;
    const int width = std::max(bar_x1 + 1 + tick_len + pad / 2 + label_w + pad, 2 * pad + text_width(spec.label, scale));
    Image img = make_image(width, std::max(spec.height, top + 2 * text_h + pad));
    const int bar_bottom = std::max(bottom, top + 2 * text_h);
    const auto y_of = [&](double v) {
        return static_cast<int>(std::lround(bar_bottom - (v - lo) / (hi - lo) * (bar_bottom - top)));
    };
    for (int y = top; y <= bar_bottom; ++y) {
        const double t = static_cast<double>(bar_bottom - y) / static_cast<double>(bar_bottom - top);
        detail::hline(img, bar_x0, bar_x1, y, sequential_color(t));
    }
    detail::hline(img, bar_x0, bar_x1, top, detail::kBlack);
    detail::hline(img, bar_x0, bar_x1, bar_bottom, detail::kBlack);
    detail::vline(img, bar_x0, top, bar_bottom, detail::kBlack);
    detail::vline(img, bar_x1, top, bar_bottom, detail::kBlack);
    for (std::size_t k = 0; k < ticks.size(); ++k) {
        if (ticks[k] < lo - 1e-9 * step || ticks[k] > hi + 1e-9 * step) continue;
        const int y = y_of(ticks[k]);
        detail::hline(img, bar_x1 + 1, bar_x1 + tick_len, y, detail::kBlack);
        draw_text(img, bar_x1 + tick_len + pad / 2, y - text_h / 2, labels[k], detail::kText, scale);
    }
    draw_text(img, pad, pad, spec.label, detail::kText, scale);
    return img;
}

}  // namespace oph::report
