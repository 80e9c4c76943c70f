// The shape-matching groups laid out for a kernel's lane width (engine/group_kernel.hpp):
// structure of arrays, L groups a batch, members slot by slot, padded to the longest group
// of each batch. Built once per model and path (Workspace::resize_for), read every projection.
#pragma once

#include <cstdint>
#include <vector>

#include "engine/group_kernel.hpp"
#include "engine/model.hpp"

namespace oph {

struct GroupLayout {
    int lanes = 1;
    int groups = 0;
    int max_slots = 0;  ///< the most slots of one batch
    int particles = 0;
    std::vector<int> batch_slots;
    std::vector<std::uint8_t> batch_full;
    std::vector<int> member;
    std::vector<std::int32_t> index3, index9;
    std::vector<std::int64_t> valid;
    std::vector<double> weight, rest, group_mass;
    std::vector<int> goal_offsets, goal_cells;
    /// Doubles of scratch the group solve needs (every member's goal).
    std::size_t scratch_size() const { return member.size() * 3; }

    std::vector<int> next_goal;  ///< scratch of fill_group_layout

    GroupLayoutView view() const;
    /// Laid out for a model of this shape (particles, groups, members): the step's guard
    /// against a Workspace sized for another model.
    bool fits(const Model& model) const;
};

/// The model's groups for `lanes` lanes (>= 1), into `layout`, reusing its storage (no
/// allocation when it was laid out for a model of the same size). Throws std::length_error
/// when the layout would outgrow the kernels' 32-bit indices (about 715 million cells, or
/// 238 million particles).
void fill_group_layout(const Model& model, int lanes, GroupLayout& layout);
/// The same into a new layout.
GroupLayout make_group_layout(const Model& model, int lanes);

}  // namespace oph
