#include "haptics/proxy/contact_binding.hpp"

namespace oph::haptics {

ContactBinding bind_contact(const Model& m, int triangle, const Vec3& bary) {
    ContactBinding b;
    const auto& tri = m.rest_surface.triangles[triangle];
    Vec3 rest_point = Vec3::Zero();
    for (int c = 0; c < 3; ++c) rest_point += bary[c] * m.rest_surface.positions[tri[c]];
    for (int c = 0; c < 3; ++c) {
        const int v = tri[c];
        for (int k = m.skin_offsets[v]; k < m.skin_offsets[v + 1]; ++k) {
            const int p = m.skin_particle[k];
            const double w = bary[c] * m.skin_weight[k];
            if (w <= 0.0) continue;
            int slot = 0;
            while (slot < b.count && b.particle[slot] != p) ++slot;
            if (slot == b.count) {
                if (b.count == kMaxBoundParticles) continue;  // cannot happen: 3 x 16 influences
                b.particle[slot] = p;
                b.weight[slot] = 0.0;
                b.offset_body_m[slot] =
                    m.rest_orientation[p].conjugate() * (rest_point - m.rest_position_m[p]);
                ++b.count;
            }
            b.weight[slot] += w;
        }
    }
    double total = 0.0;
    for (int s = 0; s < b.count; ++s) total += b.weight[s];
    for (int s = 0; s < b.count; ++s) b.weight[s] /= total;
    return b;
}

namespace {

Vec3 carried_point(const ContactBinding& b, const std::vector<Vec3>& x, const std::vector<Quat>& q) {
    Vec3 point = Vec3::Zero();
    for (int k = 0; k < b.count; ++k) {
        const int p = b.particle[k];
        point += b.weight[k] * (x[p] + q[p] * b.offset_body_m[k]);
    }
    return point;
}

}  // namespace

Vec3 bound_point(const ContactBinding& b, const State& s) {
    return carried_point(b, s.position_m, s.orientation);
}

Vec3 bound_point(const ContactBinding& b, const Predicted& p) {
    return carried_point(b, p.position_m, p.orientation);
}

}  // namespace oph::haptics
