// Shared helpers for the engine tests: objects built through the scene library, and
// shape measures that do not depend on the code under test.
#pragma once

#include <Eigen/SVD>
#include <vector>

#include "engine/blend.hpp"
#include "engine/scenes.hpp"
#include "engine/simd_path.hpp"
#include "engine/step.hpp"

namespace oph::test {

/// The SIMD paths this CPU runs (engine/simd_path.hpp), scalar first.
inline std::vector<SimdPath> supported_paths() {
    std::vector<SimdPath> out;
    for (SimdPath p : kSimdPaths)
        if (simd_path_supported(p)) out.push_back(p);
    return out;
}

/// The highest particle at rest (ties: the lowest index).
inline int top_particle(const Model& m) {
    int top = 0;
    for (int i = 1; i < m.num_particles(); ++i)
        if (m.rest_position_m[i].y() > m.rest_position_m[top].y()) top = i;
    return top;
}

/// A built-in scene's first object with every optional effect removed (no gravity, no
/// anchors, no planes, no damping): plain OP.
inline ObjectDesc plain_object(const std::string& scene) {
    ObjectDesc d = builtin_scene(scene).objects.at(0);
    d.effects = {};
    d.fixed_regions.clear();
    return d;
}

struct Sim {
    Model model;
    State state;
    Workspace workspace;
    Surface surface;
    explicit Sim(const ObjectDesc& d) : model(build_model(d)) {
        state = make_rest_state(model);
        workspace.resize_for(model);
        surface = make_surface(model);
    }
    void run(int steps) {
        for (int s = 0; s < steps; ++s) step(model, state, workspace);
    }
};

/// Best rigid fit (Kabsch, mass weighted) of rest -> current: current ≈ R rest + t.
struct RigidFit {
    Mat3 R = Mat3::Identity();
    Vec3 t = Vec3::Zero();
    double rms_residual = 0.0;  ///< mass-weighted RMS distance after the fit (m)
};

inline RigidFit rigid_fit(const std::vector<Vec3>& rest, const std::vector<Vec3>& cur,
                          const std::vector<double>& w) {
    double W = 0.0;
    Vec3 cr = Vec3::Zero(), cc = Vec3::Zero();
    for (std::size_t i = 0; i < rest.size(); ++i) {
        W += w[i];
        cr += w[i] * rest[i];
        cc += w[i] * cur[i];
    }
    cr /= W;
    cc /= W;
    Mat3 H = Mat3::Zero();
    for (std::size_t i = 0; i < rest.size(); ++i) H += w[i] * (cur[i] - cc) * (rest[i] - cr).transpose();
    Eigen::JacobiSVD<Mat3> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Mat3 D = Mat3::Identity();
    D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
    RigidFit f;
    f.R = svd.matrixU() * D * svd.matrixV().transpose();
    f.t = cc - f.R * cr;
    double e = 0.0;
    for (std::size_t i = 0; i < rest.size(); ++i) e += w[i] * (cur[i] - (f.R * rest[i] + f.t)).squaredNorm();
    f.rms_residual = std::sqrt(e / W);
    return f;
}

/// Non-rigid shape error of the particles (m): RMS residual after the best rigid fit.
inline double shape_error(const Model& m, const State& s) {
    return rigid_fit(m.rest_position_m, s.position_m, m.mass_kg).rms_residual;
}

inline Vec3 center_of_mass(const Model& m, const std::vector<Vec3>& x) {
    Vec3 c = Vec3::Zero();
    for (int i = 0; i < m.num_particles(); ++i) c += m.mass_kg[i] * x[i];
    return c / m.total_mass_kg;
}

/// Squashes the particles along y about the centre of mass by `factor` (zero velocity):
/// a deformation with no linear or angular momentum.
inline void squash_y(const Model& m, State& s, double factor) {
    const Vec3 c = center_of_mass(m, s.position_m);
    for (Vec3& x : s.position_m) x.y() = c.y() + factor * (x.y() - c.y());
}

}  // namespace oph::test
