#include "engine/blend.hpp"

namespace oph {

Surface make_surface(const Model& model) {
    Surface s;
    s.positions_m = model.rest_surface.positions;
    s.normals = model.rest_surface.normals;
    s.particle_rotation.assign(static_cast<std::size_t>(model.num_particles()), Mat3::Identity());
    return s;
}

void blend(const Model& m, const State& state, Surface& out, bool with_normals) {
    const int n = m.num_particles();
    for (int j = 0; j < n; ++j) out.particle_rotation[j] = state.orientation[j].toRotationMatrix();
    const int V = m.num_vertices();
    for (int v = 0; v < V; ++v) {
        Vec3 p = Vec3::Zero();
        for (int k = m.skin_offsets[v]; k < m.skin_offsets[v + 1]; ++k) {
            const int j = m.skin_particle[k];
            // skin_offset_body = R̄_jᵀ (v̄ - x̄_j), so R_j * it = R_j R̄_jᵀ (v̄ - x̄_j)
            p += m.skin_weight[k] * (state.position_m[j] + out.particle_rotation[j] * m.skin_offset_body_m[k]);
        }
        out.positions_m[v] = p;
    }
    out.normals_current = with_normals;
    if (with_normals) compute_vertex_normals(out.positions_m, m.rest_surface.triangles, out.normals);
}

}  // namespace oph
