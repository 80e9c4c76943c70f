#include "haptics/rt/stats.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace oph::haptics {

double percentile_sorted(std::span<const double> sorted, double p) {
    if (std::isnan(p)) return std::numeric_limits<double>::quiet_NaN();
    if (sorted.empty()) return 0.0;
    p = std::clamp(p, 0.0, 1.0);
    const double pos = p * static_cast<double>(sorted.size() - 1);
    const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
    const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
    const double a = pos - static_cast<double>(lo);
    return a == 0.0 ? sorted[lo] : (1.0 - a) * sorted[lo] + a * sorted[hi];
}

double percentile(std::span<const double> values, double p) {
    std::vector<double> v;
    v.reserve(values.size());
    for (double x : values)
        if (!std::isnan(x)) v.push_back(x);
    std::sort(v.begin(), v.end());
    return percentile_sorted(v, p);
}

}  // namespace oph::haptics
