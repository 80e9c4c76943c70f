#include "engine/mirror.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>

namespace oph {

std::string mirror_axes_name(unsigned axes) {
    std::string s;
    for (int a = 0; a < 3; ++a)
        if (axes & (1u << a)) s += static_cast<char>('x' + a);
    return s;
}

namespace {

using Cell = std::array<std::int64_t, 3>;

// Points binned on a grid of cells `tol` wide; a query looks in the 27 cells around its own.
class PointGrid {
public:
    PointGrid(const std::vector<Vec3>& points, double tol) : points_(points), tol_(tol) {
        for (int i = 0; i < static_cast<int>(points.size()); ++i) cells_.emplace(cell_of(points[i]), i);
    }
    /// The lowest index within tol of q, or -1.
    int find(const Vec3& q) const {
        const Cell c = cell_of(q);
        int best = -1;
        for (int dx = -1; dx <= 1; ++dx)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dz = -1; dz <= 1; ++dz) {
                    const auto range = cells_.equal_range(Cell{c[0] + dx, c[1] + dy, c[2] + dz});
                    for (auto it = range.first; it != range.second; ++it)
                        if ((points_[it->second] - q).norm() <= tol_ && (best < 0 || it->second < best))
                            best = it->second;
                }
        return best;
    }

private:
    Cell cell_of(const Vec3& p) const {
        return {static_cast<std::int64_t>(std::floor(p.x() / tol_)), static_cast<std::int64_t>(std::floor(p.y() / tol_)),
                static_cast<std::int64_t>(std::floor(p.z() / tol_))};
    }
    const std::vector<Vec3>& points_;
    double tol_;
    std::multimap<Cell, int> cells_;
};

std::string no_image(int i, const Vec3& p, int axis, double centre) {
    std::ostringstream o;
    o << "point " << i << " at (" << p.x() << ", " << p.y() << ", " << p.z() << ") m has no image in the plane "
      << static_cast<char>('x' + axis) << " = " << centre << " m";
    return o.str();
}

}  // namespace

std::string mirror_orbits(const std::vector<Vec3>& points, unsigned axes, double tol_m,
                          std::vector<std::vector<int>>& orbits) {
    orbits.assign(points.size(), {});
    if (points.empty()) return "";
    const Aabb box = bounds(points);
    const Vec3 centre = 0.5 * (box.lo + box.hi);
    const PointGrid grid(points, tol_m);
    for (int i = 0; i < static_cast<int>(points.size()); ++i) {
        std::vector<int>& orbit = orbits[static_cast<std::size_t>(i)];
        orbit.push_back(i);
        // the group of reflections: every subset of the chosen planes, applied together
        for (unsigned flips = 1; flips < 8; ++flips) {
            if ((flips & axes) != flips) continue;
            Vec3 q = points[i];
            for (int a = 0; a < 3; ++a)
                if (flips & (1u << a)) q[a] = 2.0 * centre[a] - q[a];
            const int j = grid.find(q);
            if (j < 0) {
                int axis = 0;
                while (!(flips & (1u << axis))) ++axis;
                return no_image(i, points[i], axis, centre[axis]);
            }
            if (std::find(orbit.begin(), orbit.end(), j) == orbit.end()) orbit.push_back(j);
        }
    }
    return "";
}

std::string mirrored_farthest_point_sample(const std::vector<Vec3>& points,
                                           const std::vector<std::vector<int>>& orbits, int n,
                                           int first, std::vector<int>& chosen) {
    const int count = static_cast<int>(points.size());
    chosen.clear();
    if (count == 0 || n <= 0) return "";
    // squared distances compared on a grid of 1e-10 of the size squared, as the plain sampling
    // does, so that the lattice's exact ties are decided by index and not by round-off
    const double L = bounds(points).diagonal();
    const double inv = L > 0.0 ? 1e10 / (L * L) : 1.0;
    const auto key = [inv](double d2) { return std::llround(d2 * inv); };
    std::vector<long long> min_d2(static_cast<std::size_t>(count), std::numeric_limits<long long>::max());
    std::vector<char> taken(static_cast<std::size_t>(count), 0);
    const auto fits = [&](int j) { return static_cast<int>(orbits[j].size()) <= n - static_cast<int>(chosen.size()); };
    int next = -1;
    for (int k = 0; k < count && next < 0; ++k)
        if (fits((first + k) % count)) next = (first + k) % count;
    while (next >= 0) {
        for (int i : orbits[static_cast<std::size_t>(next)]) {
            chosen.push_back(i);
            taken[static_cast<std::size_t>(i)] = 1;
            for (int j = 0; j < count; ++j) min_d2[j] = std::min(min_d2[j], key((points[j] - points[i]).squaredNorm()));
        }
        if (static_cast<int>(chosen.size()) == n) return "";
        next = -1;
        long long best = -1;
        for (int j = 0; j < count; ++j)
            if (!taken[j] && fits(j) && min_d2[j] > best) {
                best = min_d2[j];
                next = j;
            }
    }
    std::ostringstream o;
    o << "no mirror-symmetric set of " << n << " particles: after " << chosen.size()
      << ", every orbit left (a point and its images) is larger than the " << n - static_cast<int>(chosen.size())
      << " still wanted";
    chosen.clear();
    return o.str();
}

}  // namespace oph
