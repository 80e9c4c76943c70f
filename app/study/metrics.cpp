#include "app/study/metrics.hpp"

#include <cmath>
#include <stdexcept>

#include "engine/rotation.hpp"

namespace oph::study {

double shape_matching_residual(const Model& m, const State& s) {
    const int n = m.num_particles();
    if (n == 0) return 0.0;
    std::vector<Vec3> goal_sum(static_cast<std::size_t>(n), Vec3::Zero());
    for (int g = 0; g < m.num_groups(); ++g) {
        const int begin = m.group_offsets[g];
        const int end = m.group_offsets[g + 1];
        Vec3 c = Vec3::Zero();  // c = Σ w_i x_i / M (m)
        for (int k = begin; k < end; ++k) c += m.member_weight_kg[k] * s.position_m[m.group_members[k]];
        c /= m.group_mass_kg[g];
        Mat3 A = Mat3::Zero();  // A = Σ (R_i moment_rest_i + w_i (x_i - c) r_iᵀ) (kg m²)
        for (int k = begin; k < end; ++k) {
            const int i = m.group_members[k];
            A += s.orientation[i].toRotationMatrix() * m.moment_rest[i] +
                 m.member_weight_kg[k] * (s.position_m[i] - c) * m.member_rest_offset_m[k].transpose();
        }
        const Quat warm = s.group_rotation.empty() ? Quat::Identity() : s.group_rotation[g];
        const Mat3 R = extract_rotation_robust(A, warm).toRotationMatrix();
        for (int k = begin; k < end; ++k) goal_sum[m.group_members[k]] += R * m.member_rest_offset_m[k] + c;
    }
    double sum = 0.0;
    for (int i = 0; i < n; ++i) sum += (m.inv_group_count[i] * goal_sum[i] - s.position_m[i]).norm();
    return sum / n;
}

double mechanical_energy(const Model& m, const State& s) {
    double e = kinetic_energy(m, s);
    for (const UniformAcceleration& a : m.effects.accelerations)
        for (int i = 0; i < m.num_particles(); ++i) e -= m.mass_kg[i] * a.acceleration_mps2.dot(s.position_m[i]);
    return e;
}

PointError point_error(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
    if (a.size() != b.size())
        throw std::invalid_argument("point_error: " + std::to_string(a.size()) + " vs " + std::to_string(b.size()) +
                                    " points");
    PointError e;
    if (a.empty()) return e;
    double sum2 = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        const double d = (a[i] - b[i]).norm();
        sum2 += d * d;
        e.max_m = std::max(e.max_m, d);
    }
    e.rms_m = std::sqrt(sum2 / static_cast<double>(a.size()));
    return e;
}

}  // namespace oph::study
