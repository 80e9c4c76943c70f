#include "engine/skin_layout.hpp"

#include "engine/model.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>

namespace oph {

SkinLayoutView SkinLayout::view() const {
    SkinLayoutView v;
    v.stride = kSkinStride;
    v.vertices = vertices;
    v.batches = batch_slots.empty() ? 0 : static_cast<int>(batch_slots.size()) - 1;
    v.batch_slots = batch_slots.data();
    v.batch_full = batch_full.data();
    v.index12 = index12.data();
    v.valid = valid.data();
    v.weight = weight.data();
    v.offset = offset.data();
    return v;
}

SkinLayout make_skin_layout(int vertices, int particles, const std::vector<int>& offsets,
                            const std::vector<int>& particle, const std::vector<double>& weight,
                            const std::vector<Vec3>& offset_body_m) {
    if (static_cast<long long>(particles) * 12 > std::numeric_limits<std::int32_t>::max())
        throw std::length_error("skin layout: " + std::to_string(particles) + " particles exceed the kernels' 32-bit indices");
    constexpr int L = kSkinStride;
    SkinLayout S;
    S.vertices = vertices;
    S.particles = particles;
    S.influences = static_cast<long>(particle.size());
    const int batches = (vertices + L - 1) / L;
    const auto count = [&](int v) { return offsets[v + 1] - offsets[v]; };
    S.batch_slots.assign(1, 0);
    for (int b = 0; b < batches; ++b) {
        int slots = 0;
        for (int v = b * L; v < std::min(vertices, b * L + L); ++v) slots = std::max(slots, count(v));
        bool full = b * L + L <= vertices;
        for (int v = b * L; v < b * L + L && full; ++v) full = count(v) == slots;
        S.batch_slots.push_back(S.batch_slots.back() + slots);
        S.batch_full.push_back(full ? 1 : 0);
    }
    const std::size_t cells = static_cast<std::size_t>(S.batch_slots.back()) * L;
    S.index12.assign(cells, 0);
    S.valid.assign(cells, 0);
    S.weight.assign(cells, 0.0);
    S.offset.assign(3 * cells, 0.0);
    for (int v = 0; v < vertices; ++v) {
        const int b = v / L, l = v % L;
        for (int k = offsets[v], s = S.batch_slots[b]; k < offsets[v + 1]; ++k, ++s) {
            const std::size_t c = static_cast<std::size_t>(s) * L + static_cast<std::size_t>(l);
            S.index12[c] = 12 * particle[k];
            S.valid[c] = ~std::int64_t{0};
            S.weight[c] = weight[k];
            for (int d = 0; d < 3; ++d)
                S.offset[(static_cast<std::size_t>(s) * 3 + static_cast<std::size_t>(d)) * L + static_cast<std::size_t>(l)] =
                    offset_body_m[k][d];
        }
    }
    return S;
}

void lay_out_skin(Model& m) {
    m.skin_layout = make_skin_layout(m.num_vertices(), m.num_particles(), m.skin_offsets, m.skin_particle, m.skin_weight,
                                     m.skin_offset_body_m);
}

}  // namespace oph
