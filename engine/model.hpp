// The constant model of one soft object: compiled once from a description, never changed
// by stepping (MuJoCo's mjModel, Jolt's shared settings). Everything that changes lives in
// State (engine/state.hpp). Arrays are indexed by particle, group or surface vertex.
#pragma once

#include <cstdint>
#include <vector>

#include "engine/math.hpp"
#include "engine/mesh.hpp"
#include "engine/skin_layout.hpp"

namespace oph {

/// Solver settings (method.md section 1).
struct SolverSettings {
    double dt_s = 0.01;           ///< physics step (s); the paper uses a fixed 0.01 s
    int iterations = 10;          ///< n_s: constraint projection iterations per substep
    int substeps = 1;             ///< substeps per step, each of dt_s / substeps
    double stiffness = 1.0;       ///< k in [0, 1]; linearised as k' = 1 - (1 - k)^(1/n_s)
    /// Bound on the warm-started rotation-extraction iterations per group and projection.
    /// One suffices: each is a Newton step, and the n_s projections refine it further.
    int rotation_iterations = 1;
};

/// k' = 1 - (1 - k)^(1/n): the per-iteration stiffness that makes n iterations act like k
/// (Mueller et al. 2007; the paper uses it for k_c too).
double linearised_stiffness(double k, int iterations);

// ---- Effects: each kind its own array; an empty array costs nothing --------------------

/// A uniform acceleration of every particle (gravity): v += h a.
struct UniformAcceleration {
    Vec3 acceleration_mps2 = Vec3(0.0, -9.81, 0.0);
};

/// Velocity damping: v <- v exp(-rate h), omega <- omega exp(-rate h).
struct VelocityDamping {
    double rate_per_s = 0.0;
};

/// A half-space the particles' ellipsoids stay out of: n . x >= offset_m.
struct PlaneCollider {
    Vec3 normal = Vec3::UnitY();  ///< unit outward normal
    double offset_m = 0.0;        ///< plane at n . x = offset_m
    double friction = 0.0;        ///< Coulomb coefficient of the positional friction
};

/// A solid sphere the particles' ellipsoids stay out of (bounding-sphere test per particle).
struct SphereCollider {
    Vec3 center_m = Vec3::Zero();
    double radius_m = 0.01;
    double friction = 0.0;  ///< Coulomb coefficient of the positional friction
};

/// A particle held at a fixed position (kinematic pin).
struct Anchor {
    int particle = 0;
    Vec3 position_m = Vec3::Zero();
};

struct Effects {
    std::vector<UniformAcceleration> accelerations;
    std::vector<VelocityDamping> dampings;
    std::vector<PlaneCollider> planes;
    std::vector<SphereCollider> spheres;
    std::vector<Anchor> anchors;
};

struct Model {
    // ---- particles (size n) ----
    std::vector<double> mass_kg;
    std::vector<Vec3> rest_position_m;    ///< x̄_i
    std::vector<Quat> rest_orientation;   ///< R̄_i (body frame -> world at rest)
    std::vector<Vec3> radii_m;            ///< ellipsoid semi-axes (a, b, c) in the body frame
    std::vector<Vec3> body_inertia_kgm2;  ///< I0 = (m/5) diag(b²+c², a²+c², a²+b²)
    std::vector<double> inv_group_count;  ///< 1 / (number of groups containing i)
    /// (w_i / 5) diag(a², b², c²) R̄_iᵀ with w_i = m_i / n_i: the constant factor of the
    /// ellipsoid moment A_i = R_i * moment_rest_i (method.md section 1).
    std::vector<Mat3> moment_rest;

    // ---- shape-matching groups, CSR: members of group g are
    //      group_members[group_offsets[g] .. group_offsets[g+1]) ----
    std::vector<int> group_offsets;
    std::vector<int> group_members;
    std::vector<Vec3> member_rest_offset_m;  ///< x̄_i - c̄_g, aligned with group_members
    std::vector<double> member_weight_kg;    ///< w_i = m_i / n_i, aligned with group_members
    std::vector<int> group_center;           ///< the particle whose orientation g drives
    std::vector<double> group_mass_kg;       ///< sum of member weights

    // ---- surface skinning (method.md section 2), CSR over surface vertices ----
    TriMesh rest_surface;
    std::vector<int> skin_offsets;
    std::vector<int> skin_particle;
    std::vector<double> skin_weight;          ///< >= 0, summing to 1 per vertex
    std::vector<Vec3> skin_offset_body_m;     ///< R̄_jᵀ (v̄ - x̄_j)
    /// The same skin laid out for the blend's SIMD kernels, made by build_model. Whoever edits
    /// the skin arrays above in place calls lay_out_skin() after; a model whose skin arrays
    /// differ in size from it (put together by hand) is blended by the plain loop.
    SkinLayout skin_layout;

    SolverSettings solver;
    Effects effects;
    double total_mass_kg = 0.0;
    double characteristic_length_m = 0.0;  ///< rest bounding-box diagonal

    int num_particles() const { return static_cast<int>(mass_kg.size()); }
    int num_groups() const { return static_cast<int>(group_center.size()); }
    int num_vertices() const { return static_cast<int>(rest_surface.positions.size()); }
};

/// Model::skin_layout from the model's skin arrays (after editing them in place).
void lay_out_skin(Model& model);

}  // namespace oph
