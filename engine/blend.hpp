// Skinning the rendered surface to the particles (method.md section 2).
#pragma once

#include <vector>

#include "engine/model.hpp"
#include "engine/state.hpp"

namespace oph {

/// The blended surface of one step. Sized once (make_surface); blend() then allocates nothing.
struct Surface {
    std::vector<Vec3> positions_m;
    std::vector<Vec3> normals;
    std::vector<Mat3> particle_rotation;  ///< scratch: R_j of each particle
};

Surface make_surface(const Model& model);

/// v = Σ_j w_j (x_j + R_j R̄_jᵀ (v̄ - x̄_j)); normals recomputed from the blended triangles.
void blend(const Model& model, const State& state, Surface& surface);

}  // namespace oph
