#include "app/core/scene_marks.hpp"

#include <algorithm>
#include <cmath>

namespace oph::app {

namespace {

render::F3 f3(const Vec3& v) { return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())}; }

}  // namespace

void fill_group_goals(render::DrawList& out, const Model& m, const std::vector<Vec3>& x,
                      const std::vector<Quat>& group_rotations) {
    out.goals.clear();
    out.goal_links.clear();
    if (x.size() != static_cast<std::size_t>(m.num_particles()) ||
        group_rotations.size() != static_cast<std::size_t>(m.num_groups()))
        return;
    for (int g = 0; g < m.num_groups(); ++g) {
        const auto gi = static_cast<std::size_t>(g);
        const int begin = m.group_offsets[gi], end = m.group_offsets[gi + 1];
        Vec3 c = Vec3::Zero();  // c = Σ w_i x_i / M
        for (int k = begin; k < end; ++k)
            c += m.member_weight_kg[static_cast<std::size_t>(k)] * x[static_cast<std::size_t>(m.group_members[static_cast<std::size_t>(k)])];
        c /= m.group_mass_kg[gi];
        const Mat3 R = group_rotations[gi].normalized().toRotationMatrix();
        for (int k = begin; k < end; ++k) {
            const auto ki = static_cast<std::size_t>(k);
            const Vec3 goal = R * m.member_rest_offset_m[ki] + c;
            out.goals.push_back(f3(goal));
            out.goal_links.push_back({f3(x[static_cast<std::size_t>(m.group_members[ki])]), f3(goal)});
        }
    }
}

void fill_ground(render::DrawList& out, const Model& m, const Aabb& b) {
    out.has_ground = true;
    double y = b.lo.y();
    for (const PlaneCollider& p : m.effects.planes)
        if (p.normal.y() > 0.99) {  // an upward plane: the object rests on it
            y = p.offset_m / p.normal.y();
            break;
        }
    const double size = std::max(b.diagonal(), 1e-3);
    out.ground_y_m = static_cast<float>(y - 1e-4 * size);  // a hair below: no z-fighting with a resting face
    const Vec3 centre = 0.5 * (b.lo + b.hi);
    out.ground_center_m = {static_cast<float>(centre.x()), out.ground_y_m, static_cast<float>(centre.z())};
    out.ground_half_m = static_cast<float>(1.5 * size);
    out.ground_grid_m = static_cast<float>(std::pow(10.0, std::round(std::log10(0.1 * size))));
}

}  // namespace oph::app
