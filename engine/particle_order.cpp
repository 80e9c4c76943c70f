#include "engine/particle_order.hpp"

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

namespace oph {

namespace {

constexpr int kBitsPerAxis = 21;  // 3 x 21 = 63 bits of key

/// The low 21 bits of v spread to every third bit (bit b to bit 3b).
std::uint64_t spread_bits(std::uint64_t v) {
    std::uint64_t r = 0;
    for (int b = 0; b < kBitsPerAxis; ++b) r |= ((v >> b) & 1u) << (3 * b);
    return r;
}

/// x's cell among 2^21 across [lo, lo + size] (0 where the box is flat along this axis).
std::uint64_t cell_of(double x, double lo, double size) {
    if (!(size > 0.0)) return 0;
    const double top = static_cast<double>((1u << kBitsPerAxis) - 1);
    const double u = std::clamp((x - lo) / size, 0.0, 1.0) * top;  // (NaN: clamp keeps it, cast below)
    return u >= 0.0 ? static_cast<std::uint64_t>(u) : 0;
}

template <class V>
V permuted(const V& values, const std::vector<int>& order, const char* field) {
    if (values.size() != order.size())
        throw std::invalid_argument(std::string("relabel_particles: ") + field + " has " +
                                    std::to_string(values.size()) + " entries for " + std::to_string(order.size()) +
                                    " particles");
    V out;
    out.reserve(order.size());
    for (int old : order) out.push_back(values[static_cast<std::size_t>(old)]);
    return out;
}

void check_permutation(const std::vector<int>& order, int n) {
    if (static_cast<int>(order.size()) != n)
        throw std::invalid_argument("relabel_particles: order has " + std::to_string(order.size()) +
                                    " entries for " + std::to_string(n) + " particles");
    std::vector<char> seen(static_cast<std::size_t>(n), 0);
    for (int old : order) {
        if (old < 0 || old >= n || seen[static_cast<std::size_t>(old)])
            throw std::invalid_argument("relabel_particles: order is not a permutation (entry " + std::to_string(old) +
                                        ")");
        seen[static_cast<std::size_t>(old)] = 1;
    }
}

/// Particle j's new index; std::invalid_argument naming the field where j is no particle.
int renamed(const std::vector<int>& new_of, int j, const char* field) {
    if (j < 0 || j >= static_cast<int>(new_of.size()))
        throw std::invalid_argument(std::string("relabel_particles: ") + field + " = " + std::to_string(j) +
                                    " is not a particle index");
    return new_of[static_cast<std::size_t>(j)];
}

/// The group arrays' CSR consistent (std::invalid_argument otherwise).
void check_groups(const Model& m) {
    const std::size_t groups = m.group_center.size(), members = m.group_members.size();
    bool ok = m.group_offsets.size() == groups + 1 && m.group_mass_kg.size() == groups &&
              m.member_rest_offset_m.size() == members && m.member_weight_kg.size() == members &&
              m.group_offsets.front() == 0 && m.group_offsets.back() == static_cast<int>(members);
    for (std::size_t g = 0; ok && g < groups; ++g) ok = m.group_offsets[g] <= m.group_offsets[g + 1];
    if (!ok) throw std::invalid_argument("relabel_particles: the group arrays (group_offsets, group_members, ...) disagree in size");
}

/// The groups in the order of their centres' new indices, members renamed, in place.
void reorder_groups(Model& m, const std::vector<int>& new_of) {
    check_groups(m);
    const int groups = m.num_groups();
    for (int& c : m.group_center) c = renamed(new_of, c, "group_center");
    for (int& j : m.group_members) j = renamed(new_of, j, "group_members");
    std::vector<int> by_centre(static_cast<std::size_t>(groups));
    std::iota(by_centre.begin(), by_centre.end(), 0);
    std::stable_sort(by_centre.begin(), by_centre.end(),
                     [&](int a, int b) { return m.group_center[a] < m.group_center[b]; });
    Model r;
    r.group_offsets.push_back(0);
    for (int g : by_centre) {
        for (int k = m.group_offsets[g]; k < m.group_offsets[g + 1]; ++k) {
            r.group_members.push_back(m.group_members[k]);
            r.member_rest_offset_m.push_back(m.member_rest_offset_m[k]);
            r.member_weight_kg.push_back(m.member_weight_kg[k]);
        }
        r.group_offsets.push_back(static_cast<int>(r.group_members.size()));
        r.group_center.push_back(m.group_center[g]);
        r.group_mass_kg.push_back(m.group_mass_kg[g]);
    }
    m.group_offsets = std::move(r.group_offsets);
    m.group_members = std::move(r.group_members);
    m.member_rest_offset_m = std::move(r.member_rest_offset_m);
    m.member_weight_kg = std::move(r.member_weight_kg);
    m.group_center = std::move(r.group_center);
    m.group_mass_kg = std::move(r.group_mass_kg);
}

std::vector<std::uint64_t> z_keys(const std::vector<Vec3>& points) {
    Vec3 lo = Vec3::Constant(0.0), hi = Vec3::Constant(0.0);
    if (!points.empty()) lo = hi = points[0];
    for (const Vec3& p : points) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    const Vec3 size = hi - lo;
    std::vector<std::uint64_t> keys;
    keys.reserve(points.size());
    for (const Vec3& p : points)
        keys.push_back(spread_bits(cell_of(p.x(), lo.x(), size.x())) | spread_bits(cell_of(p.y(), lo.y(), size.y())) << 1 |
                       spread_bits(cell_of(p.z(), lo.z(), size.z())) << 2);
    return keys;
}

}  // namespace

std::vector<int> z_order(const std::vector<Vec3>& points) {
    const std::vector<std::uint64_t> keys = z_keys(points);
    std::vector<int> order(points.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return keys[a] < keys[b]; });
    return order;
}

std::vector<int> z_order_of_orbits(const std::vector<Vec3>& points, const std::vector<std::vector<int>>& orbits) {
    const int n = static_cast<int>(points.size());
    if (static_cast<int>(orbits.size()) != n)
        throw std::invalid_argument("z_order_of_orbits: " + std::to_string(orbits.size()) + " orbits for " +
                                    std::to_string(n) + " points");
    const std::vector<std::uint64_t> keys = z_keys(points);
    // each orbit once, by its lowest index, keyed by its members' lowest Z key
    std::vector<std::pair<std::uint64_t, int>> firsts;
    for (int i = 0; i < n; ++i) {
        int lowest = i;
        std::uint64_t key = keys[i];
        for (int j : orbits[i]) {
            if (j < 0 || j >= n)
                throw std::invalid_argument("z_order_of_orbits: orbit of point " + std::to_string(i) + " names point " +
                                            std::to_string(j));
            lowest = std::min(lowest, j);
            key = std::min(key, keys[j]);
        }
        if (lowest == i) firsts.emplace_back(key, i);
    }
    std::sort(firsts.begin(), firsts.end());
    std::vector<int> order;
    order.reserve(points.size());
    std::vector<char> placed(points.size(), 0);
    for (const auto& [key, first] : firsts) {
        std::vector<int> members = orbits[first];
        std::sort(members.begin(), members.end());
        for (int j : members)
            if (!placed[j]) {
                placed[j] = 1;
                order.push_back(j);
            }
    }
    if (static_cast<int>(order.size()) != n)
        throw std::invalid_argument("z_order_of_orbits: the orbits do not partition the points");
    return order;
}

void relabel_particles(Model& model, const std::vector<int>& order) {
    Model m = model;  // renamed whole, or (an index that is no particle) not at all
    const int n = m.num_particles();
    check_permutation(order, n);
    std::vector<int> new_of(static_cast<std::size_t>(n));
    for (int k = 0; k < n; ++k) new_of[static_cast<std::size_t>(order[k])] = k;
    m.mass_kg = permuted(m.mass_kg, order, "mass_kg");
    m.rest_position_m = permuted(m.rest_position_m, order, "rest_position_m");
    m.rest_orientation = permuted(m.rest_orientation, order, "rest_orientation");
    m.radii_m = permuted(m.radii_m, order, "radii_m");
    m.body_inertia_kgm2 = permuted(m.body_inertia_kgm2, order, "body_inertia_kgm2");
    m.inv_group_count = permuted(m.inv_group_count, order, "inv_group_count");
    m.moment_rest = permuted(m.moment_rest, order, "moment_rest");
    reorder_groups(m, new_of);
    for (int& j : m.skin_particle) j = renamed(new_of, j, "skin_particle");
    for (Anchor& a : m.effects.anchors) a.particle = renamed(new_of, a.particle, "anchor.particle");
    lay_out_skin(m);
    model = std::move(m);
}

}  // namespace oph
