#include "engine/subdivide.hpp"

#include <cstdint>
#include <unordered_map>

namespace oph {

namespace {

TriMesh subdivide_once(const TriMesh& in) {
    TriMesh out;
    out.positions = in.positions;
    const auto n = static_cast<long long>(in.positions.size());
    std::unordered_map<std::uint64_t, int> midpoint;  // edge (lo, hi) -> its midpoint's index
    midpoint.reserve(in.triangles.size() * 2);
    const auto mid = [&](int a, int b) {
        const auto lo = static_cast<std::uint64_t>(a < b ? a : b), hi = static_cast<std::uint64_t>(a < b ? b : a);
        const auto [it, fresh] = midpoint.try_emplace((lo << 32) | hi, static_cast<int>(out.positions.size()));
        if (fresh) out.positions.push_back(0.5 * (in.positions[static_cast<std::size_t>(a)] + in.positions[static_cast<std::size_t>(b)]));
        return it->second;
    };
    out.triangles.reserve(in.triangles.size() * 4);
    for (const auto& t : in.triangles) {
        bool valid = true;
        for (int v : t) valid = valid && v >= 0 && v < n;
        if (!valid) continue;
        const int ab = mid(t[0], t[1]), bc = mid(t[1], t[2]), ca = mid(t[2], t[0]);
        out.triangles.push_back({t[0], ab, ca});
        out.triangles.push_back({ab, t[1], bc});
        out.triangles.push_back({ca, bc, t[2]});
        out.triangles.push_back({ab, bc, ca});
    }
    return out;
}

}  // namespace

TriMesh subdivide_midpoint(const TriMesh& mesh, int levels) {
    if (levels <= 0) return mesh;
    TriMesh m = subdivide_once(mesh);
    for (int k = 1; k < levels; ++k) m = subdivide_once(m);
    compute_vertex_normals(m);
    return m;
}

}  // namespace oph
