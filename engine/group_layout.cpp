#include "engine/group_layout.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>

namespace oph {

GroupLayoutView GroupLayout::view() const {
    GroupLayoutView v;
    v.lanes = lanes;
    v.groups = groups;
    v.batches = static_cast<int>(batch_slots.size()) - 1;
    v.batch_slots = batch_slots.data();
    v.batch_full = batch_full.data();
    v.member = member.data();
    v.index3 = index3.data();
    v.index9 = index9.data();
    v.valid = valid.data();
    v.weight = weight.data();
    v.rest = rest.data();
    v.group_mass = group_mass.data();
    v.particles = particles;
    v.goal_offsets = goal_offsets.data();
    v.goal_cells = goal_cells.data();
    return v;
}

bool GroupLayout::fits(const Model& m) const {
    return particles == m.num_particles() && groups == m.num_groups() &&
           goal_cells.size() == m.group_members.size();
}

namespace {

// The slots of every batch (the longest group of its L), checked against the kernels' 32-bit
// indices: the largest are 3 x (cells = slots x L), into the rest offsets and the scratch,
// and index9 = 9 x particle (checked in fill_group_layout).
void lay_out_batches(const Model& m, GroupLayout& G) {
    const int L = G.lanes;
    const int batches = (G.groups + L - 1) / L;
    long long total = 0;
    G.max_slots = 0;
    G.batch_slots.assign(1, 0);
    for (int b = 0; b < batches; ++b) {
        int slots = 0;
        for (int l = 0; l < L && b * L + l < G.groups; ++l) {
            const int g = b * L + l;
            slots = std::max(slots, m.group_offsets[g + 1] - m.group_offsets[g]);
        }
        total += slots;
        if (total * L * 3 > std::numeric_limits<std::int32_t>::max())
            throw std::length_error("group layout: " + std::to_string(m.group_members.size()) +
                                    " group members exceed the kernels' 32-bit indices");
        G.batch_slots.push_back(static_cast<int>(total));
        G.max_slots = std::max(G.max_slots, slots);
    }
}

// Each particle's goals in group order (g = b L + l ascending), as cells of the scratch.
void lay_out_goal_gather(const Model& m, GroupLayout& G) {
    const int L = G.lanes;
    G.goal_offsets.assign(static_cast<std::size_t>(G.particles) + 1, 0);
    for (int i : m.group_members) ++G.goal_offsets[static_cast<std::size_t>(i) + 1];
    for (int i = 0; i < G.particles; ++i) G.goal_offsets[i + 1] += G.goal_offsets[i];
    G.goal_cells.assign(m.group_members.size(), 0);
    G.next_goal.assign(G.goal_offsets.begin(), G.goal_offsets.end() - 1);
    for (int g = 0; g < G.groups; ++g) {
        const int b = g / L, l = g % L;
        for (int k = m.group_offsets[g]; k < m.group_offsets[g + 1]; ++k) {
            const int s = G.batch_slots[b] + (k - m.group_offsets[g]);
            G.goal_cells[static_cast<std::size_t>(G.next_goal[static_cast<std::size_t>(m.group_members[k])]++)] = s * 3 * L + l;
        }
    }
}

}  // namespace

void fill_group_layout(const Model& m, int lanes, GroupLayout& G) {
    G.lanes = std::max(1, lanes);
    const int L = G.lanes;
    G.groups = m.num_groups();
    G.particles = m.num_particles();
    if (9LL * G.particles > std::numeric_limits<std::int32_t>::max())
        throw std::length_error("group layout: " + std::to_string(G.particles) +
                                " particles exceed the kernels' 32-bit indices");
    lay_out_batches(m, G);
    const int batches = static_cast<int>(G.batch_slots.size()) - 1;
    const auto cells = static_cast<std::size_t>(G.batch_slots.back()) * static_cast<std::size_t>(L);
    G.member.assign(cells, 0);
    G.valid.assign(cells, 0);
    G.weight.assign(cells, 0.0);
    G.rest.assign(3 * cells, 0.0);
    G.group_mass.assign(static_cast<std::size_t>(batches) * static_cast<std::size_t>(L), 1.0);
    G.batch_full.assign(static_cast<std::size_t>(batches), 1);
    for (int g = 0; g < G.groups; ++g) {
        const int b = g / L, l = g % L;
        G.group_mass[static_cast<std::size_t>(b * L + l)] = m.group_mass_kg[g];
        const int count = m.group_offsets[g + 1] - m.group_offsets[g];
        if (count < G.batch_slots[b + 1] - G.batch_slots[b]) G.batch_full[static_cast<std::size_t>(b)] = 0;
        for (int k = m.group_offsets[g]; k < m.group_offsets[g + 1]; ++k) {
            const int s = G.batch_slots[b] + (k - m.group_offsets[g]);
            const auto cell = static_cast<std::size_t>(s * L + l);
            G.member[cell] = m.group_members[k];
            G.valid[cell] = ~std::int64_t{0};
            G.weight[cell] = m.member_weight_kg[k];
            for (int d = 0; d < 3; ++d) G.rest[static_cast<std::size_t>((s * 3 + d) * L + l)] = m.member_rest_offset_m[k](d);
        }
    }
    if (G.groups % L != 0 && batches > 0) G.batch_full.back() = 0;  // empty lanes at the end
    lay_out_goal_gather(m, G);
    G.index3.resize(cells);
    G.index9.resize(cells);
    for (std::size_t c = 0; c < cells; ++c) {
        G.index3[c] = 3 * G.member[c];
        G.index9[c] = 9 * G.member[c];
    }
}

GroupLayout make_group_layout(const Model& m, int lanes) {
    GroupLayout G;
    fill_group_layout(m, lanes, G);
    return G;
}

}  // namespace oph
