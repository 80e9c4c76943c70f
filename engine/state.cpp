#include "engine/state.hpp"

#include "engine/rotation.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

namespace oph {

State make_rest_state(const Model& model) {
    const auto n = static_cast<std::size_t>(model.num_particles());
    State s;
    s.position_m = model.rest_position_m;
    s.velocity_mps.assign(n, Vec3::Zero());
    s.orientation = model.rest_orientation;
    s.angular_velocity.assign(n, Vec3::Zero());
    s.group_rotation.assign(static_cast<std::size_t>(model.num_groups()), Quat::Identity());
    return s;
}

void Workspace::resize_for(const Model& model, SimdPath simd) {
    if (!simd_path_supported(simd))
        throw std::invalid_argument(std::string("Workspace: the SIMD path '") + simd_path_name(simd) +
                                    "' cannot run on this CPU or build");
    const auto n = static_cast<std::size_t>(model.num_particles());
    path = simd;
    fill_group_layout(model, group_kernel(simd).lanes, groups);
    group_scratch.assign(groups.scratch_size(), 0.0);
    predicted.position_m = model.rest_position_m;
    predicted.orientation = model.rest_orientation;
    moment.assign(n, Mat3::Zero());
}

namespace {

struct Fnv1a {
    std::uint64_t h = 1469598103934665603ull;
    void bytes(const void* data, std::size_t size) {
        const auto* p = static_cast<const unsigned char*>(data);
        for (std::size_t i = 0; i < size; ++i) {
            h ^= p[i];
            h *= 1099511628211ull;
        }
    }
    template <class T>
    void array(const std::vector<T>& v) {
        const std::uint64_t n = v.size();
        bytes(&n, sizeof n);
        if (!v.empty()) bytes(v.data(), v.size() * sizeof(T));
    }
};

}  // namespace

std::uint64_t state_hash(const State& s) {
    Fnv1a f;
    f.array(s.position_m);
    f.array(s.velocity_mps);
    f.array(s.orientation);
    f.array(s.angular_velocity);
    f.array(s.group_rotation);
    f.bytes(&s.time_s, sizeof s.time_s);
    f.bytes(&s.steps, sizeof s.steps);
    return f.h;
}

Vec3 linear_momentum(const Model& m, const State& s) {
    Vec3 p = Vec3::Zero();
    for (int i = 0; i < m.num_particles(); ++i) p += m.mass_kg[i] * s.velocity_mps[i];
    return p;
}

Vec3 angular_momentum(const Model& m, const State& s) {
    Vec3 L = Vec3::Zero();
    for (int i = 0; i < m.num_particles(); ++i) {
        L += m.mass_kg[i] * s.position_m[i].cross(s.velocity_mps[i]);
        const Mat3 R = s.orientation[i].toRotationMatrix();
        L += R * m.body_inertia_kgm2[i].cwiseProduct(R.transpose() * s.angular_velocity[i]);
    }
    return L;
}

double kinetic_energy(const Model& m, const State& s) {
    double e = 0.0;
    for (int i = 0; i < m.num_particles(); ++i) {
        e += 0.5 * m.mass_kg[i] * s.velocity_mps[i].squaredNorm();
        const Vec3 wb = s.orientation[i].conjugate() * s.angular_velocity[i];
        e += 0.5 * wb.dot(m.body_inertia_kgm2[i].cwiseProduct(wb));
    }
    return e;
}

double max_displacement(const Model& m, const State& s) {
    double d = 0.0;
    for (int i = 0; i < m.num_particles(); ++i)
        d = std::max(d, (s.position_m[i] - m.rest_position_m[i]).norm());
    return d;
}

double max_deformation(const Model& m, const State& s) {
    Vec3 c = Vec3::Zero(), c0 = Vec3::Zero();
    double mass = 0.0;
    for (int i = 0; i < m.num_particles(); ++i) {
        if (!s.position_m[i].allFinite()) return std::numeric_limits<double>::infinity();
        c += m.mass_kg[i] * s.position_m[i];
        c0 += m.mass_kg[i] * m.rest_position_m[i];
        mass += m.mass_kg[i];
    }
    if (!(mass > 0.0)) return 0.0;
    c /= mass;
    c0 /= mass;
    Mat3 A = Mat3::Zero();  // Σ m (x - c)(x̄ - c̄)ᵀ
    for (int i = 0; i < m.num_particles(); ++i)
        A += m.mass_kg[i] * (s.position_m[i] - c) * (m.rest_position_m[i] - c0).transpose();
    const Mat3 R = polar_rotation_svd(A);
    double d = 0.0;
    for (int i = 0; i < m.num_particles(); ++i)
        d = std::max(d, (s.position_m[i] - c - R * (m.rest_position_m[i] - c0)).norm());
    return d;
}

bool all_finite(const State& s) {
    for (const Vec3& v : s.position_m) if (!v.allFinite()) return false;
    for (const Vec3& v : s.velocity_mps) if (!v.allFinite()) return false;
    for (const Quat& q : s.orientation) if (!q.coeffs().allFinite()) return false;
    for (const Vec3& v : s.angular_velocity) if (!v.allFinite()) return false;
    return true;
}

}  // namespace oph

#include "engine/rotation.hpp"

namespace oph {

void reset_group_rotations(const Model& m, State& s) {
    for (int g = 0; g < m.num_groups(); ++g) {
        const int begin = m.group_offsets[g], end = m.group_offsets[g + 1];
        Vec3 c = Vec3::Zero();
        for (int k = begin; k < end; ++k) c += m.member_weight_kg[k] * s.position_m[m.group_members[k]];
        c /= m.group_mass_kg[g];
        Mat3 A = Mat3::Zero();
        for (int k = begin; k < end; ++k) {
            const int i = m.group_members[k];
            A += s.orientation[i].toRotationMatrix() * m.moment_rest[i];
            A += (m.member_weight_kg[k] * (s.position_m[i] - c)) * m.member_rest_offset_m[k].transpose();
        }
        s.group_rotation[g] = extract_rotation_robust(A, s.group_rotation[g]);
    }
}

}  // namespace oph
