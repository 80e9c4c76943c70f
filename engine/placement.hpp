// Compiles an object description into a Model: particle placement on the mesh, ellipsoid
// radii, shape-matching groups and skin weights (method.md sections 1-2).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/mesh.hpp"
#include "engine/model.hpp"

namespace oph {

struct PlacementSettings {
    int particles = 80;          ///< N; the paper uses 25 for its box, 80 for its bunny
    std::uint64_t seed = 1;      ///< picks the first sample; placement is deterministic
    int group_size = 9;          ///< members per group, its own particle included
    int skin_influences = 4;     ///< particles each surface vertex is bound to
    /// Candidate points inside the mesh on a lattice of this many cells along the longest
    /// bounding-box axis (0: surface vertices only). The paper's box is the 5x5x5 lattice:
    /// 98 surface vertices plus 27 interior points with interior_cells = 4.
    int interior_cells = 0;
    /// Mirror planes the model keeps (engine/mirror.hpp: kMirrorX | kMirrorY | kMirrorZ, each
    /// through the candidates' bounding-box centre; 0: none). The candidates must be symmetric
    /// in them. The particles are sampled by whole orbits, a group takes every neighbour tied
    /// at its cut-off, and a candidate equidistant to several particles is shared among them,
    /// so masses, ellipsoids, groups and skin are all symmetric.
    unsigned mirror_axes = 0;
};

/// Particles whose rest position satisfies normal . x < offset_m are anchored in place.
struct FixedRegion {
    Vec3 normal = Vec3::UnitY();
    double offset_m = 0.0;
};

/// Particles whose rest position lies within radius_m of center_m are anchored in place.
struct FixedBall {
    Vec3 center_m = Vec3::Zero();
    double radius_m = 0.0;
};

struct ObjectDesc {
    std::string name = "object";  ///< used in error messages
    TriMesh surface;              ///< the rest surface, already scaled and posed (m)
    double mass_kg = 0.1;
    PlacementSettings placement;
    SolverSettings solver;
    Effects effects;              ///< anchors here are particle indices after placement
    std::vector<FixedRegion> fixed_regions;
    std::vector<FixedBall> fixed_balls;  ///< each must hold at least one particle
};

/// Out-of-range or inconsistent input. what() names the object, the field and the value,
/// e.g. "paper-box: solver.iterations = 0: must be at least 1".
class ModelError : public std::invalid_argument {
public:
    using std::invalid_argument::invalid_argument;
};

/// Largest particle count accepted (memory and placement time stay sane).
inline constexpr int kMaxParticles = 100000;

/// Checks every field; returns "" or the first problem as "field = value: expectation".
std::string solver_problem(const SolverSettings& solver);

/// Builds the constant model. Throws ModelError (or MeshError for the surface).
Model build_model(const ObjectDesc& desc);

/// Candidate particle positions: the surface vertices, then interior lattice points.
std::vector<Vec3> placement_candidates(const TriMesh& surface, int interior_cells);

/// Generalised winding number of p with respect to a closed triangle mesh (1 inside,
/// 0 outside, 1/2 on a face).
double winding_number(const TriMesh& mesh, const Vec3& p);

/// Deterministic farthest-point sampling: indices of n candidates.
std::vector<int> farthest_point_sample(const std::vector<Vec3>& points, int n, std::uint64_t seed);

}  // namespace oph
