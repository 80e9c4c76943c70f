// The blend's skinning weights laid out for the SIMD kernels (engine/group_kernel.hpp,
// GroupKernel::skin): structure of arrays, kSkinStride vertices a batch, each vertex's
// influences slot by slot in the model's order, padded to the batch's most influences. Laid
// out once, when the model is built (Model::skin_layout), for the widest path's 8 lanes;
// a narrower path reads each batch as 8 / L blocks of L, so every path reads the same one.
#pragma once

#include <cstdint>
#include <vector>

#include "engine/group_kernel.hpp"
#include "engine/math.hpp"

namespace oph {

inline constexpr int kSkinStride = 8;  ///< vertices per batch (the AVX-512 path's lanes)

struct SkinLayout {
    int vertices = 0;
    int particles = 0;
    long influences = 0;                ///< entries of the model's skin it holds
    std::vector<int> batch_slots;
    std::vector<std::uint8_t> batch_full;
    std::vector<std::int32_t> index12;  ///< 12 j: particle j's frame (R_j, x_j) in the frames array
    std::vector<std::int64_t> valid;
    std::vector<double> weight, offset;

    SkinLayoutView view() const;
};

/// The skin (CSR over `vertices` vertices: offsets, particle, weight, body offset) laid out
/// for kSkinStride lanes. Throws std::length_error when the frames array of `particles`
/// particles would outgrow the kernels' 32-bit indices.
SkinLayout make_skin_layout(int vertices, int particles, const std::vector<int>& offsets,
                            const std::vector<int>& particle, const std::vector<double>& weight,
                            const std::vector<Vec3>& offset_body_m);

}  // namespace oph
