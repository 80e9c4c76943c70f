#include "app/core/image_compare.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace oph::app {

std::string compare_options_problem(const CompareOptions& o) {
    char buf[128];
    if (o.tolerance < 0 || o.tolerance > 255) {
        std::snprintf(buf, sizeof buf, "tolerance = %d: must be in [0, 255]", o.tolerance);
        return buf;
    }
    if (!(o.max_differing_share >= 0.0 && o.max_differing_share <= 1.0)) {
        std::snprintf(buf, sizeof buf, "max differing share = %g: must be in [0, 1]", o.max_differing_share);
        return buf;
    }
    return "";
}

CompareResult compare_images(const report::Image& a, const report::Image& g, const CompareOptions& o) {
    if (const std::string p = compare_options_problem(o); !p.empty()) throw std::invalid_argument(p);
    CompareResult r;
    char buf[256];
    r.same_size = a.width == g.width && a.height == g.height;
    // the diff has the golden's size; where the image does not cover it (sizes differ), the
    // pixel counts as differing by 255
    r.pixels = static_cast<long>(g.width) * g.height;
    r.diff = report::make_image(g.width, g.height);
    for (long i = 0; i < r.pixels; ++i) {
        const std::size_t k = 3 * static_cast<std::size_t>(i);
        const int x = static_cast<int>(i % g.width), y = static_cast<int>(i / g.width);
        int d = 255;
        if (x < a.width && y < a.height) {
            const std::size_t ka = 3 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(a.width) + static_cast<std::size_t>(x));
            d = 0;
            for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(int(a.rgb[ka + c]) - int(g.rgb[k + c])));
        }
        r.max_channel_difference = std::max(r.max_channel_difference, d);
        if (d > o.tolerance) {
            ++r.differing_pixels;
            r.diff.rgb[k] = static_cast<std::uint8_t>(std::min(255, 128 + d));
            r.diff.rgb[k + 1] = 0;
            r.diff.rgb[k + 2] = 0;
        } else {
            // the golden's luminance, faded towards white
            const int lum = (int(g.rgb[k]) * 3 + int(g.rgb[k + 1]) * 6 + int(g.rgb[k + 2])) / 10;
            const auto v = static_cast<std::uint8_t>(160 + lum * 95 / 255);
            r.diff.rgb[k] = r.diff.rgb[k + 1] = r.diff.rgb[k + 2] = v;
        }
    }
    r.differing_share = r.pixels ? static_cast<double>(r.differing_pixels) / static_cast<double>(r.pixels) : 0.0;
    r.pass = r.same_size && r.differing_share <= o.max_differing_share;
    if (!r.same_size) {
        std::snprintf(buf, sizeof buf, "fail: the image is %dx%d, the golden %dx%d (the diff marks the golden's pixels "
                      "the image does not cover as differing)", a.width, a.height, g.width, g.height);
        r.summary = buf;
        return r;
    }
    std::snprintf(buf, sizeof buf, "%s: %ld of %ld pixels differ by more than %d (%.4f %%, allowed %.4f %%), max difference %d",
                  r.pass ? "pass" : "fail", r.differing_pixels, r.pixels, o.tolerance, 100.0 * r.differing_share,
                  100.0 * o.max_differing_share, r.max_channel_difference);
    r.summary = buf;
    return r;
}

}  // namespace oph::app
