#include "engine/blend.hpp"

#include <stdexcept>
#include <string>

#include "engine/group_kernel.hpp"

namespace oph {

Surface make_surface(const Model& model, SimdPath path) {
    if (!simd_path_supported(path))
        throw std::invalid_argument(std::string("make_surface: SIMD path ") + simd_path_name(path) +
                                    " is not supported by this CPU");
    Surface s;
    s.positions_m = model.rest_surface.positions;
    s.normals = model.rest_surface.normals;
    s.particle_rotation.assign(static_cast<std::size_t>(model.num_particles()), Mat3::Identity());
    s.frames.assign(12 * static_cast<std::size_t>(model.num_particles()), 0.0);
    s.path = path;
    return s;
}

namespace {

// The layout was made from this model's skin (build_model, or lay_out_skin after an edit);
// a model put together by hand has none of its sizes and is blended by the plain loop.
bool layout_matches(const Model& m) {
    const SkinLayout& S = m.skin_layout;
    return S.vertices == m.num_vertices() && S.particles == m.num_particles() &&
           S.influences == static_cast<long>(m.skin_particle.size()) && !S.batch_slots.empty();
}

// The kernels' operations one vertex at a time, written out (not Eigen's product, whose
// order of the three terms differs between rows): row i of R_j o_k as
// (R_i0 o_0 + R_i1 o_1) + R_i2 o_2, then x_j + that, times w_k, added into p from 0.
void blend_plain(const Model& m, const State& state, Surface& out) {
    const int V = m.num_vertices();
    for (int v = 0; v < V; ++v) {
        double p[3] = {0.0, 0.0, 0.0};
        for (int k = m.skin_offsets[v]; k < m.skin_offsets[v + 1]; ++k) {
            const int j = m.skin_particle[k];
            // skin_offset_body = R̄_jᵀ (v̄ - x̄_j), so R_j * it = R_j R̄_jᵀ (v̄ - x̄_j)
            const Mat3& R = out.particle_rotation[j];
            const Vec3& o = m.skin_offset_body_m[k];
            for (int i = 0; i < 3; ++i) {
                const double t = (R(i, 0) * o[0] + R(i, 1) * o[1]) + R(i, 2) * o[2];
                p[i] = p[i] + m.skin_weight[k] * (state.position_m[j][i] + t);
            }
        }
        out.positions_m[v] = Vec3(p[0], p[1], p[2]);
    }
}

}  // namespace

void blend(const Model& m, const State& state, Surface& out, bool with_normals) {
    const int n = m.num_particles();
    if (out.positions_m.size() != static_cast<std::size_t>(m.num_vertices()) ||
        out.frames.size() != 12 * static_cast<std::size_t>(n))
        throw std::logic_error("blend: the Surface was made for another model");
    for (int j = 0; j < n; ++j) {
        const Mat3 R = state.orientation[j].toRotationMatrix();
        out.particle_rotation[j] = R;
        double* f = out.frames.data() + 12 * static_cast<std::size_t>(j);
        for (int c = 0; c < 3; ++c)
            for (int r = 0; r < 3; ++r) f[3 * c + r] = R(r, c);
        for (int d = 0; d < 3; ++d) f[9 + d] = state.position_m[j][d];
    }
    const GroupKernel& kernel = group_kernel(out.path);
    if (layout_matches(m) && kernel.skin != nullptr) {
        kernel.skin(m.skin_layout.view(), out.frames.data(), out.positions_m.data()->data());
    } else {
        blend_plain(m, state, out);
    }
    out.normals_current = with_normals;
    if (!with_normals) return;
    sum_face_normals(out.positions_m, m.rest_surface.triangles, out.normals);
    if (kernel.normalize != nullptr) {
        kernel.normalize(static_cast<int>(out.normals.size()), out.normals.data()->data());
    } else {
        normalize_or_up(out.normals);
    }
}

}  // namespace oph
