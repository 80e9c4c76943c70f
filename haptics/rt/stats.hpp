// Order statistics of timing samples. One percentile definition for the whole project, so
// "p99" means the same in the paced loop's statistics, in `simulate` and in every report.
//
// Definition (numpy's default "linear", Excel's PERCENTILE.INC, Hyndman & Fan type 7): of n
// ascending values x_0 <= ... <= x_{n-1}, the p-quantile (p in [0, 1]) sits at position
// h = p (n - 1) and is interpolated linearly between the closest ranks:
//     Q(p) = x_floor(h) + (h - floor(h)) (x_floor(h)+1 - x_floor(h)).
// So p = 0 is the minimum, p = 1 the maximum, p = 0.5 the median (the mean of the middle two
// for an even n); {1, 2, 3, 4}: Q(0.5) = 2.5, Q(0.99) = 3.97. One value is every quantile of
// itself. No values: 0. p outside [0, 1] is clamped to it; a NaN p gives NaN.
#pragma once

#include <span>

namespace oph::haptics {

/// The p-quantile of `sorted` (ascending, no NaN) by the definition above.
double percentile_sorted(std::span<const double> sorted, double p);

/// The same of `values` in any order (copied and sorted here; NaN values are left out).
double percentile(std::span<const double> values, double p);

}  // namespace oph::haptics
