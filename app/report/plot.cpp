#include "app/report/plot.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace oph::report {

namespace {

// ------------------------------------------------------------------- font
//
// 5x7 glyphs for ASCII 32..126, one string per row, '#' = ink.

constexpr int kGlyphW = 5;
constexpr int kGlyphH = 7;       // cap height; digits and capitals fill it
constexpr int kLineH = 9;        // with two rows of descender
constexpr int kAdvance = kGlyphW + 1;

constexpr const char* kFont[95][kGlyphH] = {
    {".....", ".....", ".....", ".....", ".....", ".....", "....."},  // ' '
    {"..#..", "..#..", "..#..", "..#..", "..#..", ".....", "..#.."},  // !
    {".#.#.", ".#.#.", ".#.#.", ".....", ".....", ".....", "....."},  // "
    {".#.#.", ".#.#.", "#####", ".#.#.", "#####", ".#.#.", ".#.#."},  // #
    {"..#..", ".####", "#.#..", ".###.", "..#.#", "####.", "..#.."},  // $
    {"##...", "##..#", "...#.", "..#..", ".#...", "#..##", "...##"},  // %
    {".##..", "#..#.", "#.#..", ".#...", "#.#.#", "#..#.", ".##.#"},  // &
    {"..#..", "..#..", ".#...", ".....", ".....", ".....", "....."},  // '
    {"...#.", "..#..", ".#...", ".#...", ".#...", "..#..", "...#."},  // (
    {".#...", "..#..", "...#.", "...#.", "...#.", "..#..", ".#..."},  // )
    {".....", "..#..", "#.#.#", ".###.", "#.#.#", "..#..", "....."},  // *
    {".....", "..#..", "..#..", "#####", "..#..", "..#..", "....."},  // +
    {".....", ".....", ".....", ".....", "..##.", "...#.", "..#.."},  // ,
    {".....", ".....", ".....", ".####", ".....", ".....", "....."},  // -
    {".....", ".....", ".....", ".....", ".....", ".##..", ".##.."},  // .
    {".....", "....#", "...#.", "..#..", ".#...", "#....", "....."},  // /
    {".###.", "#...#", "#..##", "#.#.#", "##..#", "#...#", ".###."},  // 0
    {"..#..", ".##..", "..#..", "..#..", "..#..", "..#..", ".###."},  // 1
    {".###.", "#...#", "....#", "...#.", "..#..", ".#...", "#####"},  // 2
    {"#####", "...#.", "..#..", "...#.", "....#", "#...#", ".###."},  // 3
    {"...#.", "..##.", ".#.#.", "#..#.", "#####", "...#.", "...#."},  // 4
    {"#####", "#....", "####.", "....#", "....#", "#...#", ".###."},  // 5
    {"..##.", ".#...", "#....", "####.", "#...#", "#...#", ".###."},  // 6
    {"#####", "....#", "...#.", "..#..", ".#...", ".#...", ".#..."},  // 7
    {".###.", "#...#", "#...#", ".###.", "#...#", "#...#", ".###."},  // 8
    {".###.", "#...#", "#...#", ".####", "....#", "...#.", ".##.."},  // 9
    {".....", ".##..", ".##..", ".....", ".##..", ".##..", "....."},  // :
    {".....", ".##..", ".##..", ".....", ".##..", "..#..", ".#..."},  // ;
    {"...#.", "..#..", ".#...", "#....", ".#...", "..#..", "...#."},  // <
    {".....", ".....", "#####", ".....", "#####", ".....", "....."},  // =
    {".#...", "..#..", "...#.", "....#", "...#.", "..#..", ".#..."},  // >
    {".###.", "#...#", "....#", "...#.", "..#..", ".....", "..#.."},  // ?
    {".###.", "#...#", "....#", ".##.#", "#.#.#", "#.#.#", ".###."},  // @
    {".###.", "#...#", "#...#", "#####", "#...#", "#...#", "#...#"},  // A
    {"####.", "#...#", "#...#", "####.", "#...#", "#...#", "####."},  // B
    {".###.", "#...#", "#....", "#....", "#....", "#...#", ".###."},  // C
    {"###..", "#..#.", "#...#", "#...#", "#...#", "#..#.", "###.."},  // D
    {"#####", "#....", "#....", "####.", "#....", "#....", "#####"},  // E
    {"#####", "#....", "#....", "####.", "#....", "#....", "#...."},  // F
    {".###.", "#...#", "#....", "#.###", "#...#", "#...#", ".####"},  // G
    {"#...#", "#...#", "#...#", "#####", "#...#", "#...#", "#...#"},  // H
    {".###.", "..#..", "..#..", "..#..", "..#..", "..#..", ".###."},  // I
    {"..###", "...#.", "...#.", "...#.", "...#.", "#..#.", ".##.."},  // J
    {"#...#", "#..#.", "#.#..", "##...", "#.#..", "#..#.", "#...#"},  // K
    {"#....", "#....", "#....", "#....", "#....", "#....", "#####"},  // L
    {"#...#", "##.##", "#.#.#", "#.#.#", "#...#", "#...#", "#...#"},  // M
    {"#...#", "#...#", "##..#", "#.#.#", "#..##", "#...#", "#...#"},  // N
    {".###.", "#...#", "#...#", "#...#", "#...#", "#...#", ".###."},  // O
    {"####.", "#...#", "#...#", "####.", "#....", "#....", "#...."},  // P
    {".###.", "#...#", "#...#", "#...#", "#.#.#", "#..#.", ".##.#"},  // Q
    {"####.", "#...#", "#...#", "####.", "#.#..", "#..#.", "#...#"},  // R
    {".####", "#....", "#....", ".###.", "....#", "....#", "####."},  // S
    {"#####", "..#..", "..#..", "..#..", "..#..", "..#..", "..#.."},  // T
    {"#...#", "#...#", "#...#", "#...#", "#...#", "#...#", ".###."},  // U
    {"#...#", "#...#", "#...#", "#...#", "#...#", ".#.#.", "..#.."},  // V
    {"#...#", "#...#", "#...#", "#.#.#", "#.#.#", "#.#.#", ".#.#."},  // W
    {"#...#", "#...#", ".#.#.", "..#..", ".#.#.", "#...#", "#...#"},  // X
    {"#...#", "#...#", ".#.#.", "..#..", "..#..", "..#..", "..#.."},  // Y
    {"#####", "....#", "...#.", "..#..", ".#...", "#....", "#####"},  // Z
    {".###.", ".#...", ".#...", ".#...", ".#...", ".#...", ".###."},  // [
    {".....", "#....", ".#...", "..#..", "...#.", "....#", "....."},  // backslash
    {".###.", "...#.", "...#.", "...#.", "...#.", "...#.", ".###."},  // ]
    {"..#..", ".#.#.", "#...#", ".....", ".....", ".....", "....."},  // ^
    {".....", ".....", ".....", ".....", ".....", ".....", "#####"},  // _
    {".#...", "..#..", "...#.", ".....", ".....", ".....", "....."},  // `
    {".....", ".....", ".###.", "....#", ".####", "#...#", ".####"},  // a
    {"#....", "#....", "#.##.", "##..#", "#...#", "#...#", "####."},  // b
    {".....", ".....", ".###.", "#....", "#....", "#...#", ".###."},  // c
    {"....#", "....#", ".##.#", "#..##", "#...#", "#...#", ".####"},  // d
    {".....", ".....", ".###.", "#...#", "#####", "#....", ".###."},  // e
    {"..##.", ".#..#", ".#...", "###..", ".#...", ".#...", ".#..."},  // f
    {".....", ".####", "#...#", "#...#", ".####", "....#", ".###."},  // g
    {"#....", "#....", "#.##.", "##..#", "#...#", "#...#", "#...#"},  // h
    {"..#..", ".....", ".##..", "..#..", "..#..", "..#..", ".###."},  // i
    {"...#.", ".....", "..##.", "...#.", "...#.", "#..#.", ".##.."},  // j
    {"#....", "#....", "#..#.", "#.#..", "##...", "#.#..", "#..#."},  // k
    {".##..", "..#..", "..#..", "..#..", "..#..", "..#..", ".###."},  // l
    {".....", ".....", "##.#.", "#.#.#", "#.#.#", "#...#", "#...#"},  // m
    {".....", ".....", "#.##.", "##..#", "#...#", "#...#", "#...#"},  // n
    {".....", ".....", ".###.", "#...#", "#...#", "#...#", ".###."},  // o
    {".....", ".....", "####.", "#...#", "####.", "#....", "#...."},  // p
    {".....", ".....", ".####", "#...#", ".####", "....#", "....#"},  // q
    {".....", ".....", "#.##.", "##..#", "#....", "#....", "#...."},  // r
    {".....", ".....", ".###.", "#....", ".###.", "....#", "####."},  // s
    {".#...", ".#...", "###..", ".#...", ".#...", ".#..#", "..##."},  // t
    {".....", ".....", "#...#", "#...#", "#...#", "#..##", ".##.#"},  // u
    {".....", ".....", "#...#", "#...#", "#...#", ".#.#.", "..#.."},  // v
    {".....", ".....", "#...#", "#...#", "#.#.#", "#.#.#", ".#.#."},  // w
    {".....", ".....", "#...#", ".#.#.", "..#..", ".#.#.", "#...#"},  // x
    {".....", ".....", "#...#", "#...#", ".####", "....#", ".###."},  // y
    {".....", ".....", "#####", "...#.", "..#..", ".#...", "#####"},  // z
    {"...#.", "..#..", "..#..", ".#...", "..#..", "..#..", "...#."},  // {
    {"..#..", "..#..", "..#..", "..#..", "..#..", "..#..", "..#.."},  // |
    {".#...", "..#..", "..#..", "...#.", "..#..", "..#..", ".#..."},  // }
    {".....", ".....", ".#...", "#.#.#", "...#.", ".....", "....."},  // ~
};

constexpr bool font_is_well_formed() {
    for (const auto& glyph : kFont)
        for (const char* row : glyph) {
            int n = 0;
            for (; row[n] != '\0'; ++n)
                if (row[n] != '.' && row[n] != '#') return false;
            if (n != kGlyphW) return false;
        }
    return true;
}
static_assert(font_is_well_formed(), "every glyph row must be 5 characters of '.' or '#'");

// Lower-case letters that descend below the baseline, drawn over 9 rows.
struct Descender {
    char ch;
    const char* rows[kLineH];
};
constexpr Descender kDescenders[] = {
    {'g', {".....", ".....", ".####", "#...#", "#...#", "#...#", ".####", "....#", ".###."}},
    {'j', {"...#.", ".....", "..##.", "...#.", "...#.", "...#.", "...#.", "#..#.", ".##.."}},
    {'p', {".....", ".....", "####.", "#...#", "#...#", "#...#", "####.", "#....", "#...."}},
    {'q', {".....", ".....", ".####", "#...#", "#...#", "#...#", ".####", "....#", "....#"}},
    {'y', {".....", ".....", "#...#", "#...#", "#...#", "#...#", ".####", "....#", ".###."}},
    {',', {".....", ".....", ".....", ".....", ".....", "..##.", "..##.", "...#.", "..#.."}},
    {';', {".....", ".....", ".##..", ".##..", ".....", ".##..", ".##..", "..#..", ".#..."}},
};

bool glyph_ink(char ch, int col, int row) {
    for (const Descender& d : kDescenders)
        if (d.ch == ch) return d.rows[row][col] == '#';
    if (row >= kGlyphH) return false;
    int index = static_cast<unsigned char>(ch) - 32;
    if (index < 0 || index >= 95) index = '?' - 32;
    return kFont[index][row][col] == '#';
}

// ---------------------------------------------------------------- pixels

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

void fill_rect(Image& img, int x0, int y0, int x1, int y1, Color c, double alpha = 1.0) {
    for (int y = std::max(y0, 0); y <= std::min(y1, img.height - 1); ++y)
        for (int x = std::max(x0, 0); x <= std::min(x1, img.width - 1); ++x) blend_pixel(img, x, y, c, alpha);
}

void hline(Image& img, int x0, int x1, int y, Color c) {
    for (int x = std::min(x0, x1); x <= std::max(x0, x1); ++x) put_pixel(img, x, y, c);
}

void vline(Image& img, int x, int y0, int y1, Color c) {
    for (int y = std::min(y0, y1); y <= std::max(y0, y1); ++y) put_pixel(img, x, y, c);
}

// Clamps a pixel coordinate into int range before conversion.
int to_pixel(double v) {
    if (!(v > -1e6)) return -1000000;
    if (!(v < 1e6)) return 1000000;
    return static_cast<int>(std::floor(v));
}

// Anti-aliased coverage over a clip rectangle.  Shapes take the maximum
// coverage, so overlapping segments of one polyline do not darken joints.
class Coverage {
public:
    Coverage(int x0, int y0, int x1, int y1)
        : x0_(x0), y0_(y0), w_(std::max(0, x1 - x0 + 1)), h_(std::max(0, y1 - y0 + 1)),
          a_(static_cast<std::size_t>(w_) * static_cast<std::size_t>(h_), 0.0f) {}

    // A segment of width 2*half_width with round caps.
    void segment(double ax, double ay, double bx, double by, double half_width) {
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

    void disc(double cx, double cy, double radius) {
        const int xa = std::max(x0_, to_pixel(cx - radius - 1.0));
        const int xb = std::min(x0_ + w_ - 1, to_pixel(cx + radius + 1.0) + 1);
        const int ya = std::max(y0_, to_pixel(cy - radius - 1.0));
        const int yb = std::min(y0_ + h_ - 1, to_pixel(cy + radius + 1.0) + 1);
        for (int y = ya; y <= yb; ++y)
            for (int x = xa; x <= xb; ++x)
                cover(x, y, radius + 0.5 - std::hypot(x - cx, y - cy));
    }

    void composite(Image& img, Color c) const {
        for (int j = 0; j < h_; ++j)
            for (int i = 0; i < w_; ++i) {
                const float a = a_[static_cast<std::size_t>(j) * static_cast<std::size_t>(w_) +
                                   static_cast<std::size_t>(i)];
                if (a > 0.0f) blend_pixel(img, x0_ + i, y0_ + j, c, a);
            }
    }

    void clear() { std::fill(a_.begin(), a_.end(), 0.0f); }

private:
    void cover(int x, int y, double c) {
        if (c <= 0.0) return;
        float& a = a_[static_cast<std::size_t>(y - y0_) * static_cast<std::size_t>(w_) +
                      static_cast<std::size_t>(x - x0_)];
        a = std::max(a, static_cast<float>(std::min(c, 1.0)));
    }

    int x0_, y0_, w_, h_;
    std::vector<float> a_;
};

// ------------------------------------------------------------------- axes

constexpr Color kBlack{0, 0, 0};
constexpr Color kText{20, 20, 20};
constexpr Color kGridMajor{222, 222, 222};
constexpr Color kGridMinor{240, 240, 240};
constexpr Color kLegendBorder{150, 150, 150};
constexpr Color kWhite{255, 255, 255};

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

void draw_text_centered(Image& img, int cx, int y, const std::string& text, Color c, int scale) {
    draw_text(img, cx - text_width(text, scale) / 2, y, text, c, scale);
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

}  // namespace

// ------------------------------------------------------------------ public

Color palette(std::size_t i) {
    static constexpr std::array<Color, 10> kTab10 = {{
        {31, 119, 180}, {255, 127, 14}, {44, 160, 44}, {214, 39, 40}, {148, 103, 189},
        {140, 86, 75}, {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207},
    }};
    return kTab10[i % kTab10.size()];
}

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

int text_width(const std::string& text, int scale) {
    if (text.empty()) return 0;
    return (static_cast<int>(text.size()) * kAdvance - 1) * scale;
}

int text_height(int scale) { return kLineH * scale; }

void draw_text(Image& img, int x, int y, const std::string& text, Color color, int scale, bool vertical) {
    scale = std::max(1, scale);
    const int total_w = text_width(text, scale);
    for (std::size_t k = 0; k < text.size(); ++k) {
        const int gx = static_cast<int>(k) * kAdvance * scale;
        for (int row = 0; row < kLineH; ++row)
            for (int col = 0; col < kGlyphW; ++col) {
                if (!glyph_ink(text[k], col, row)) continue;
                for (int sy = 0; sy < scale; ++sy)
                    for (int sx = 0; sx < scale; ++sx) {
                        const int u = gx + col * scale + sx;  // along the text
                        const int v = row * scale + sy;       // across the text, downwards
                        if (vertical) put_pixel(img, x + v, y + total_w - 1 - u, color);
                        else put_pixel(img, x + u, y + v, color);
                    }
            }
    }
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
