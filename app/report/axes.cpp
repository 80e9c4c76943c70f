#include "app/report/axes.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "app/report/draw.hpp"
#include "app/report/font.hpp"

namespace oph::report {

using namespace detail;

namespace {

bool usable(double v, bool log) { return std::isfinite(v) && (!log || v > 0.0); }

double axis_t(double v, bool log) { return log ? std::log10(v) : v; }

std::string trim_exponent(const std::string& s) {
    // "1.5e-04" -> "1.5e-4", "2e+06" -> "2e6"
    const std::size_t e = s.find('e');
    if (e == std::string::npos) return s;
    std::string mant = s.substr(0, e);
    std::string exp = s.substr(e + 1);
    if (mant.find('.') != std::string::npos) {
        while (!mant.empty() && mant.back() == '0') mant.pop_back();
        if (!mant.empty() && mant.back() == '.') mant.pop_back();
    }
    bool neg = false;
    if (!exp.empty() && (exp[0] == '+' || exp[0] == '-')) {
        neg = exp[0] == '-';
        exp.erase(0, 1);
    }
    while (exp.size() > 1 && exp[0] == '0') exp.erase(0, 1);
    return mant + "e" + (neg ? "-" : "") + exp;
}

// Smallest number of decimals that shows multiples of `step` exactly.
int decimals_for(double step) {
    step = std::fabs(step);
    if (!(step > 0.0) || !std::isfinite(step)) return 0;
    for (int d = 0; d <= 12; ++d) {
        const double r = step * std::pow(10.0, d);
        if (std::fabs(r - std::round(r)) < 1e-6 * std::max(1.0, r)) return d;
    }
    return 12;
}

std::string format_log_tick(double value) {
    const double e = std::log10(value);
    const double er = std::round(e);
    if (std::fabs(e - er) < 1e-9) {
        const int ei = static_cast<int>(er);
        if (ei >= -2 && ei <= 3) return format_tick(value, std::pow(10.0, std::min(ei, 0)));
        return "1e" + std::to_string(ei);
    }
    const int ei = static_cast<int>(std::floor(e + 1e-9));
    if (ei >= -2 && ei <= 3) return format_tick(value, std::pow(10.0, ei));
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.0e", value);
    return trim_exponent(buf);
}

void collect(const PlotSpec& spec, bool x_axis, double& lo, double& hi) {
    lo = std::numeric_limits<double>::infinity();
    hi = -std::numeric_limits<double>::infinity();
    for (const Series& s : spec.series) {
        const std::size_t n = std::min(s.x.size(), s.y.size());
        for (std::size_t i = 0; i < n; ++i) {
            // Only points that are drawable on both axes count.
            if (!usable(s.x[i], spec.log_x) || !usable(s.y[i], spec.log_y)) continue;
            const double v = x_axis ? s.x[i] : s.y[i];
            lo = std::min(lo, v);
            hi = std::max(hi, v);
        }
    }
}

Axis resolve_axis(const PlotSpec& spec, bool x_axis, int target) {
    Axis ax;
    ax.log = x_axis ? spec.log_x : spec.log_y;
    const std::optional<AxisRange>& fixed = x_axis ? spec.x_range : spec.y_range;
    double lo = 0.0, hi = 0.0;
    bool is_fixed = false;
    if (fixed && usable(fixed->lo, ax.log) && usable(fixed->hi, ax.log) && fixed->lo != fixed->hi) {
        lo = std::min(fixed->lo, fixed->hi);
        hi = std::max(fixed->lo, fixed->hi);
        is_fixed = true;
    } else {
        collect(spec, x_axis, lo, hi);
        if (fixed && usable(fixed->lo, ax.log)) lo = hi = fixed->lo;  // degenerate fixed range
        if (!(lo <= hi)) {
            lo = ax.log ? 1.0 : 0.0;
            hi = ax.log ? 10.0 : 1.0;
        }
    }

    if (ax.log) {
        if (!is_fixed) {
            double elo = std::floor(std::log10(lo) + 1e-9);
            double ehi = std::ceil(std::log10(hi) - 1e-9);
            if (ehi <= elo) {
                elo -= 1.0;
                ehi += 1.0;
            }
            lo = std::pow(10.0, elo);
            hi = std::pow(10.0, ehi);
        }
        const double tlo = std::log10(lo), thi = std::log10(hi);
        const int e0 = static_cast<int>(std::ceil(tlo - 1e-9));
        const int e1 = static_cast<int>(std::floor(thi + 1e-9));
        const int decades = e1 - e0 + 1;
        auto in_range = [&](double v) {
            const double t = std::log10(v);
            return t >= tlo - 1e-9 && t <= thi + 1e-9;
        };
        if (decades >= 2) {
            const int every = std::max(1, (decades - 1 + target - 1) / std::max(target, 1));
            for (int e = e0; e <= e1; ++e) {
                const double v = std::pow(10.0, e);
                if ((e - e0) % every == 0) ax.major.push_back(v);
                else ax.minor.push_back(v);
            }
            if (every == 1)
                for (int e = e0 - 1; e <= e1; ++e)
                    for (int m = 2; m <= 9; ++m) {
                        const double v = m * std::pow(10.0, e);
                        if (in_range(v)) ax.minor.push_back(v);
                    }
        } else {
            // Less than two decades visible: label 1, 2, 5 (or every) multiple.
            for (const std::vector<int>& mults : {std::vector<int>{1, 2, 5}, std::vector<int>{1, 2, 3, 4, 5, 6, 7, 8, 9}}) {
                ax.major.clear();
                ax.minor.clear();
                for (int e = static_cast<int>(std::floor(tlo)) ; e <= static_cast<int>(std::ceil(thi)); ++e)
                    for (int m = 1; m <= 9; ++m) {
                        const double v = m * std::pow(10.0, e);
                        if (!in_range(v)) continue;
                        if (std::find(mults.begin(), mults.end(), m) != mults.end()) ax.major.push_back(v);
                        else ax.minor.push_back(v);
                    }
                if (ax.major.size() >= 3) break;
            }
            if (ax.major.size() < 2) ax.major = {lo, hi};
        }
        for (double v : ax.major) ax.labels.push_back(format_log_tick(v));
    } else {
        if (hi - lo <= 0.0) {
            const double pad = lo == 0.0 ? 0.5 : std::fabs(lo) * 0.1;
            lo -= pad;
            hi += pad;
        }
        std::vector<double> ticks = nice_ticks(lo, hi, target);
        const double step = ticks.size() >= 2 ? ticks[1] - ticks[0] : (hi - lo);
        if (!is_fixed && step > 0.0) {
            lo = std::floor(lo / step + 1e-9) * step;
            hi = std::ceil(hi / step - 1e-9) * step;
            ticks = nice_ticks(lo, hi, target);
        }
        ax.major = ticks;
        const double label_step = ticks.size() >= 2 ? ticks[1] - ticks[0] : step;
        for (double v : ax.major) ax.labels.push_back(format_tick(v, label_step));
    }
    ax.lo = lo;
    ax.hi = hi;
    return ax;
}

int max_label_width(const Axis& ax, int scale) {
    int w = 0;
    for (const std::string& s : ax.labels) w = std::max(w, text_width(s, scale));
    return w;
}

}  // namespace

std::vector<double> nice_ticks(double lo, double hi, int target) {
    if (!std::isfinite(lo) || !std::isfinite(hi)) return {};
    if (lo > hi) std::swap(lo, hi);
    if (hi - lo <= 0.0) return {lo};
    const double raw = (hi - lo) / std::max(target, 1);
    const double mag = std::pow(10.0, std::floor(std::log10(raw)));
    const double norm = raw / mag;
    const double step = mag * (norm <= 1.0 ? 1.0 : norm <= 2.0 ? 2.0 : norm <= 2.5 ? 2.5 : norm <= 5.0 ? 5.0 : 10.0);
    const double k0 = std::ceil(lo / step - 1e-9);
    const double k1 = std::floor(hi / step + 1e-9);
    std::vector<double> ticks;
    for (double k = k0; k <= k1 && ticks.size() < 1000; k += 1.0) {
        double v = k * step;
        if (std::fabs(v) < step * 1e-9) v = 0.0;
        ticks.push_back(v);
    }
    return ticks;
}

std::string format_tick(double value, double step) {
    if (!std::isfinite(value)) return "nan";
    step = std::fabs(step);
    if (step > 0.0 && std::fabs(value) < step * 1e-9) return "0";
    const int d = decimals_for(step);
    char buf[64];
    if (std::fabs(value) >= 1e5 || d > 4) {
        const int e = static_cast<int>(std::floor(std::log10(std::fabs(value)) + 1e-12));
        const int p = std::min(6, decimals_for(step / std::pow(10.0, e)));
        std::snprintf(buf, sizeof buf, "%.*e", p, value);
        return trim_exponent(buf);
    }
    std::snprintf(buf, sizeof buf, "%.*f", d, value);
    // "-0.00" and the like print as plain zero
    bool all_zero = true;
    for (const char* c = buf; *c != '\0'; ++c)
        if (*c != '-' && *c != '0' && *c != '.') all_zero = false;
    return all_zero ? std::string(1, '0') : std::string(buf);
}

double PlotLayout::x_to_px(double v) const {
    if (!usable(v, x.log)) return std::numeric_limits<double>::quiet_NaN();
    const double t0 = axis_t(x.lo, x.log), t1 = axis_t(x.hi, x.log);
    return left + (axis_t(v, x.log) - t0) / (t1 - t0) * (right - left);
}

double PlotLayout::y_to_px(double v) const {
    if (!usable(v, y.log)) return std::numeric_limits<double>::quiet_NaN();
    const double t0 = axis_t(y.lo, y.log), t1 = axis_t(y.hi, y.log);
    return bottom - (axis_t(v, y.log) - t0) / (t1 - t0) * (bottom - top);
}

PlotLayout compute_layout(const PlotSpec& spec) {
    PlotLayout L;
    L.width = std::max(spec.width, 16);
    L.height = std::max(spec.height, 16);
    const int scale = std::max(1, spec.text_scale);
    const int th = text_height(scale);
    const int target_x = std::clamp(L.width / 120, 2, 10);
    const int target_y = std::clamp(L.height / 70, 2, 8);
    L.x = resolve_axis(spec, true, target_x);
    L.y = resolve_axis(spec, false, target_y);

    constexpr int kTick = 5;
    const int top = 12 + (spec.title.empty() ? 0 : th + 12);
    const int bottom = kTick + 5 + th + (spec.x_label.empty() ? 0 : 10 + th) + 12;
    const int left = 12 + (spec.y_label.empty() ? 0 : th + 10) + max_label_width(L.y, scale) + 5 + kTick;
    const int last_x_label = L.x.labels.empty() ? 0 : text_width(L.x.labels.back(), scale);
    const int right = std::max(18, last_x_label / 2 + 8);
    L.left = left;
    L.top = top;
    L.right = std::max(L.left + 8, L.width - 1 - right);
    L.bottom = std::max(L.top + 8, L.height - 1 - bottom);
    return L;
}

namespace detail {

void draw_legend(Image& img, const PlotLayout& L, const PlotSpec& spec) {
    if (spec.legend == LegendPosition::None) return;
    std::vector<const Series*> entries;
    for (const Series& s : spec.series)
        if (!s.label.empty()) entries.push_back(&s);
    if (entries.empty()) return;
    const int scale = std::max(1, spec.text_scale);
    const int th = text_height(scale);
    const int row_h = th + 8;
    const int sample_w = 28;
    int label_w = 0;
    for (const Series* s : entries) label_w = std::max(label_w, text_width(s->label, scale));
    const int box_w = 8 + sample_w + 8 + label_w + 10;
    const int box_h = 6 + row_h * static_cast<int>(entries.size()) + 2;
    const int inset = 10;
    auto corner = [&](LegendPosition pos, int& x0, int& y0) {
        const bool right = pos == LegendPosition::TopRight || pos == LegendPosition::BottomRight;
        const bool top = pos == LegendPosition::TopRight || pos == LegendPosition::TopLeft;
        x0 = right ? L.right - inset - box_w : L.left + inset;
        y0 = top ? L.top + inset : L.bottom - inset - box_h;
    };
    LegendPosition pos = spec.legend;
    if (pos == LegendPosition::Best) {
        // Count pixels that are neither background nor grid under each candidate box.
        auto is_background = [](const std::uint8_t* p) {
            for (Color c : {kWhite, kGridMajor, kGridMinor})
                if (p[0] == c.r && p[1] == c.g && p[2] == c.b) return true;
            return false;
        };
        long best_ink = std::numeric_limits<long>::max();
        for (LegendPosition cand : {LegendPosition::TopRight, LegendPosition::TopLeft, LegendPosition::BottomRight,
                                    LegendPosition::BottomLeft}) {
            int cx = 0, cy = 0;
            corner(cand, cx, cy);
            long ink = 0;
            for (int y = std::max(cy, L.top + 1); y <= std::min(cy + box_h, L.bottom - 1); ++y)
                for (int x = std::max(cx, L.left + 1); x <= std::min(cx + box_w, L.right - 1); ++x)
                    ink += !is_background(img.rgb.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(img.width) +
                                                            static_cast<std::size_t>(x)) * 3u);
            if (ink < best_ink) {
                best_ink = ink;
                pos = cand;
            }
        }
    }
    int x0 = 0, y0 = 0;
    corner(pos, x0, y0);
    fill_rect(img, x0, y0, x0 + box_w, y0 + box_h, kWhite, 0.88);
    hline(img, x0, x0 + box_w, y0, kLegendBorder);
    hline(img, x0, x0 + box_w, y0 + box_h, kLegendBorder);
    vline(img, x0, y0, y0 + box_h, kLegendBorder);
    vline(img, x0 + box_w, y0, y0 + box_h, kLegendBorder);
    Coverage layer(x0 + 1, y0 + 1, x0 + box_w - 1, y0 + box_h - 1);
    for (std::size_t k = 0; k < entries.size(); ++k) {
        const Series& s = *entries[k];
        const int ry = y0 + 6 + row_h * static_cast<int>(k);
        const double cy = ry + (kGlyphH * scale - 1) / 2.0;
        layer.clear();
        if (s.line) layer.segment(x0 + 8, cy, x0 + 8 + sample_w, cy, std::max(0.25, s.line_width * 0.5));
        if (s.markers) layer.disc(x0 + 8 + sample_w / 2.0, cy, s.marker_radius);
        if (!s.line && !s.markers) layer.segment(x0 + 8, cy, x0 + 8 + sample_w, cy, 1.0);
        layer.composite(img, s.color);
        draw_text(img, x0 + 8 + sample_w + 8, ry, s.label, kText, scale);
    }
}

}  // namespace detail

}  // namespace oph::report
