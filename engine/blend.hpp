// Skinning the rendered surface to the particles (method.md section 2).
#pragma once

#include <vector>

#include "engine/model.hpp"
#include "engine/simd_path.hpp"
#include "engine/state.hpp"

namespace oph {

/// The blended surface of one step. Sized once (make_surface); blend() then allocates nothing.
struct Surface {
    std::vector<Vec3> positions_m;
    std::vector<Vec3> normals;
    std::vector<Mat3> particle_rotation;  ///< scratch: R_j of each particle
    std::vector<double> frames;           ///< scratch: 12 doubles a particle, R_j column-major then x_j
    SimdPath path = SimdPath::Scalar;     ///< the kernel that blends it (make_surface)
    /// The normals are those of positions_m (the last blend computed them); false after a
    /// blend without normals, whose consumers then must not read them.
    bool normals_current = true;
};

/// Sized for the model; blended on `path` (default_simd_path(): OPH_SIMD or the widest this
/// CPU runs). Throws std::invalid_argument for a path this CPU cannot run.
Surface make_surface(const Model& model, SimdPath path = default_simd_path());

/// v = Σ_j w_j (x_j + R_j R̄_jᵀ (v̄ - x̄_j)), by the surface's SIMD path from the model's
/// skin layout, L vertices at a time, each lane the scalar loop's operations in its order
/// (every path gives the same bits; a model whose layout does not match its skin takes the
/// scalar loop); with_normals: the normals recomputed from the
/// blended triangles (area-weighted), else left as they were and marked not current: a
/// consumer that reads no normals (no force shading, nothing drawn) skips their cost, which
/// on the 117,570-vertex bunny-dense is about a third of the blend.
void blend(const Model& model, const State& state, Surface& surface, bool with_normals = true);

}  // namespace oph
