#include "engine/placement.hpp"

#include "engine/mirror.hpp"
#include "engine/particle_order.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

namespace oph {
namespace {

std::uint64_t splitmix64(std::uint64_t x) {
    x += 0x9e3779b97f4a7c15ull;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

template <class T>
std::string field_problem(const std::string& field, T value, const std::string& expected) {
    std::ostringstream o;
    o << field << " = " << value << ": " << expected;
    return o.str();
}

struct UnionFind {
    std::vector<int> parent;
    explicit UnionFind(int n) : parent(static_cast<std::size_t>(n)) {
        std::iota(parent.begin(), parent.end(), 0);
    }
    int find(int a) {
        while (parent[a] != a) a = parent[a] = parent[parent[a]];
        return a;
    }
    void unite(int a, int b) { parent[find(a)] = find(b); }
};

// Squared distances compared as integers on a grid of 1e-10 of the object's size squared:
// lattice-like placements have exact ties, and deciding them by round-off would make a
// 2 mm object and a 1 m object pick different neighbours. Ties go to the lowest index.
struct DistanceKey {
    double inv_size2 = 1.0;
    std::int64_t operator()(double d2) const {
        // std::llround for x >= 0 (half away from zero) without the library call, which took
        // half of a 117,570-vertex placement: x - trunc(x) is exact
        const double x = d2 * inv_size2 * 1e10;
        auto r = static_cast<std::int64_t>(x);
        if (x - static_cast<double>(r) >= 0.5) ++r;
        return r;
    }
};

DistanceKey key_for(const std::vector<Vec3>& points) {
    const double L = bounds(points).diagonal();
    return DistanceKey{L > 0.0 ? 1.0 / (L * L) : 1.0};
}

// Indices of the k nearest points of `points` to q (excluding `skip`), nearest first.
void nearest(const std::vector<Vec3>& points, const Vec3& q, int k, int skip, DistanceKey key,
             std::vector<std::pair<std::int64_t, int>>& scratch, std::vector<int>& out) {
    scratch.clear();
    for (int j = 0; j < static_cast<int>(points.size()); ++j)
        if (j != skip) scratch.emplace_back(key((points[j] - q).squaredNorm()), j);
    k = std::min<int>(k, static_cast<int>(scratch.size()));
    std::partial_sort(scratch.begin(), scratch.begin() + k, scratch.end());
    out.clear();
    for (int j = 0; j < k; ++j) out.push_back(scratch[j].second);
}

}  // namespace

std::string solver_problem(const SolverSettings& s) {
    if (!(std::isfinite(s.dt_s) && s.dt_s > 0.0))
        return field_problem("solver.dt_s", s.dt_s, "must be a finite time step > 0 s");
    if (s.dt_s > 1.0) return field_problem("solver.dt_s", s.dt_s, "must be at most 1 s");
    if (s.iterations < 1 || s.iterations > 10000)
        return field_problem("solver.iterations", s.iterations, "must be in [1, 10000]");
    if (s.substeps < 1 || s.substeps > 10000)
        return field_problem("solver.substeps", s.substeps, "must be in [1, 10000]");
    if (!(s.stiffness >= 0.0 && s.stiffness <= 1.0))
        return field_problem("solver.stiffness", s.stiffness, "must be in [0, 1]");
    if (s.rotation_iterations < 1 || s.rotation_iterations > 100)
        return field_problem("solver.rotation_iterations", s.rotation_iterations,
                             "must be in [1, 100]");
    return "";
}

double winding_number(const TriMesh& mesh, const Vec3& p) {
    double total = 0.0;  // Σ solid angles (Van Oosterom & Strackee 1983)
    for (const auto& t : mesh.triangles) {
        const Vec3 a = mesh.positions[t[0]] - p;
        const Vec3 b = mesh.positions[t[1]] - p;
        const Vec3 c = mesh.positions[t[2]] - p;
        const double la = a.norm(), lb = b.norm(), lc = c.norm();
        const double num = a.dot(b.cross(c));
        const double den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
        total += 2.0 * std::atan2(num, den);
    }
    return total / (4.0 * M_PI);
}

std::vector<Vec3> placement_candidates(const TriMesh& surface, int interior_cells) {
    std::vector<Vec3> points = surface.positions;
    if (interior_cells <= 0) return points;
    const Aabb box = bounds(surface.positions);
    const Vec3 size = box.size();
    const double spacing = size.maxCoeff() / interior_cells;
    Eigen::Vector3i count;
    for (int a = 0; a < 3; ++a)
        count[a] = static_cast<int>(std::floor(size[a] / spacing * (1.0 + 1e-9))) + 1;
    for (int ix = 0; ix < count.x(); ++ix)
        for (int iy = 0; iy < count.y(); ++iy)
            for (int iz = 0; iz < count.z(); ++iz) {
                const Vec3 p = box.lo + spacing * Vec3(ix, iy, iz);
                // a lattice point on a surface vertex is a candidate already (and its
                // winding number is undefined there)
                bool on_vertex = false;
                for (const Vec3& v : surface.positions)
                    on_vertex = on_vertex || (v - p).squaredNorm() < 1e-12 * spacing * spacing;
                // inside, and not on the boundary (faces give 1/2, edges 1/4)
                if (!on_vertex && winding_number(surface, p) > 0.75) points.push_back(p);
            }
    return points;
}

std::vector<int> farthest_point_sample(const std::vector<Vec3>& points, int n, std::uint64_t seed) {
    const int count = static_cast<int>(points.size());
    std::vector<int> chosen;
    if (count == 0 || n <= 0) return chosen;
    chosen.reserve(static_cast<std::size_t>(n));
    const DistanceKey key = key_for(points);
    std::vector<std::int64_t> min_d2(static_cast<std::size_t>(count),
                                     std::numeric_limits<std::int64_t>::max());
    int next = static_cast<int>(splitmix64(seed) % static_cast<std::uint64_t>(count));
    for (int s = 0; s < n; ++s) {
        chosen.push_back(next);
        const Vec3 c = points[next];
        int best = -1;
        std::int64_t best_d2 = -1;
        for (int j = 0; j < count; ++j) {
            min_d2[j] = std::min(min_d2[j], key((points[j] - c).squaredNorm()));
            if (min_d2[j] > best_d2) {  // strict: ties go to the lowest index
                best_d2 = min_d2[j];
                best = j;
            }
        }
        next = best;
    }
    return chosen;
}

namespace {

// ---- build_model, step by step ----------------------------------------------------------

[[noreturn]] void fail(const ObjectDesc& d, const std::string& problem) {
    throw ModelError(d.name + ": " + problem);
}

// The object's own fields: its surface, mass, solver and placement settings.
void check_settings(const ObjectDesc& d) {
    if (const std::string p = mesh_problem(d.surface); !p.empty()) fail(d, "surface mesh: " + p);
    if (!(std::isfinite(d.mass_kg) && d.mass_kg > 0.0))
        fail(d, field_problem("mass_kg", d.mass_kg, "must be a finite mass > 0 kg"));
    if (const std::string p = solver_problem(d.solver); !p.empty()) fail(d, p);
    const PlacementSettings& ps = d.placement;
    if (ps.group_size < 1)
        fail(d, field_problem("placement.group_size", ps.group_size, "must be at least 1"));
    if (ps.skin_influences < 1 || ps.skin_influences > 16)
        fail(d, field_problem("placement.skin_influences", ps.skin_influences, "must be in [1, 16]"));
    if (ps.interior_cells < 0 || ps.interior_cells > 200)
        fail(d, field_problem("placement.interior_cells", ps.interior_cells, "must be in [0, 200]"));
}

// N in [1, min(C, kMaxParticles)] for C candidate points.
void check_particle_count(const ObjectDesc& d, int C) {
    const PlacementSettings& ps = d.placement;
    if (ps.particles >= 1 && ps.particles <= std::min(C, kMaxParticles)) return;
    std::ostringstream o;
    o << "must be in [1, " << std::min(C, kMaxParticles) << "] (the mesh offers " << C
      << " candidate points: " << d.surface.positions.size() << " vertices";
    if (ps.interior_cells > 0) o << " + " << C - static_cast<int>(d.surface.positions.size())
                                 << " interior lattice points";
    o << ")";
    fail(d, field_problem("placement.particles", ps.particles, o.str()));
}

// The effects' parameters (anchors are checked once the particles are placed).
void check_effects(const ObjectDesc& d) {
    for (const VelocityDamping& v : d.effects.dampings)
        if (!(std::isfinite(v.rate_per_s) && v.rate_per_s >= 0.0))
            fail(d, field_problem("damping.rate_per_s", v.rate_per_s, "must be finite and >= 0 1/s"));
    for (const UniformAcceleration& a : d.effects.accelerations)
        if (!a.acceleration_mps2.allFinite()) fail(d, "gravity: acceleration must be finite");
    for (const PlaneCollider& p : d.effects.planes) {
        if (!(p.normal.allFinite() && std::abs(p.normal.norm() - 1.0) < 1e-9))
            fail(d, "plane: normal must be a finite unit vector");
        if (!std::isfinite(p.offset_m)) fail(d, field_problem("plane.offset_m", p.offset_m, "must be finite"));
        if (!(std::isfinite(p.friction) && p.friction >= 0.0))
            fail(d, field_problem("plane.friction", p.friction, "must be finite and >= 0"));
    }
    for (const SphereCollider& sp : d.effects.spheres) {
        if (!sp.center_m.allFinite()) fail(d, "sphere: center_m must be finite");
        if (!(std::isfinite(sp.radius_m) && sp.radius_m > 0.0))
            fail(d, field_problem("sphere.radius_m", sp.radius_m, "must be finite and > 0 m"));
        if (!(std::isfinite(sp.friction) && sp.friction >= 0.0))
            fail(d, field_problem("sphere.friction", sp.friction, "must be finite and >= 0"));
    }
}

// What the model takes from the description as it is: the surface (with normals), the
// solver, the effects, the mass and the object's size.
Model model_of(const ObjectDesc& d) {
    Model m;
    m.rest_surface = d.surface;
    if (m.rest_surface.normals.size() != m.rest_surface.positions.size())
        compute_vertex_normals(m.rest_surface);
    m.solver = d.solver;
    m.effects = d.effects;
    m.total_mass_kg = d.mass_kg;
    m.characteristic_length_m = bounds(d.surface.positions).diagonal();
    return m;
}

// Two candidates are one mirror image within this (m; > 0: one point repeated).
double mirror_tolerance_m(const std::vector<Vec3>& candidates) {
    return std::max(1e-6 * bounds(candidates).diagonal(), 1e-15);
}

// The particles' rest positions: farthest-point sampling of the candidates (by whole mirror
// orbits where the placement keeps mirror planes).
void sample_particles(Model& m, const std::vector<Vec3>& candidates, const ObjectDesc& d) {
    const PlacementSettings& ps = d.placement;
    const int N = ps.particles;
    std::vector<int> picked;
    if (ps.mirror_axes == 0) {
        picked = farthest_point_sample(candidates, N, ps.seed);
    } else {
        const std::string axes = mirror_axes_name(ps.mirror_axes);
        std::vector<std::vector<int>> orbits;
        const double tol_m = mirror_tolerance_m(candidates);
        std::string problem = mirror_orbits(candidates, ps.mirror_axes, tol_m, orbits);
        if (!problem.empty()) fail(d, field_problem("placement.mirror", axes, "the candidates are not symmetric: " + problem));
        const int first = static_cast<int>(splitmix64(ps.seed) % candidates.size());
        problem = mirrored_farthest_point_sample(candidates, orbits, N, first, picked);
        if (!problem.empty()) fail(d, field_problem("placement.particles", N, problem + " (placement.mirror = " + axes + ")"));
    }
    m.rest_position_m.resize(N);
    for (int i = 0; i < N; ++i) m.rest_position_m[i] = candidates[picked[i]];
}

struct Groups {
    std::vector<std::vector<int>> members;  ///< group g: particle g, then its neighbours
    std::vector<double> nearest_d;          ///< distance of each particle to its nearest (m)
};

// Each particle's group: itself and its group_size - 1 nearest neighbours, and where
// `with_ties`, every further neighbour as near as the last of those (a symmetric set has no
// symmetric way to pick some of several equidistant neighbours).
Groups nearest_groups(const std::vector<Vec3>& X, int group_size, DistanceKey key, bool with_ties) {
    const int N = static_cast<int>(X.size());
    const int k = std::min(group_size, N);
    Groups groups;
    groups.members.resize(N);
    groups.nearest_d.assign(N, 0.0);
    std::vector<std::pair<std::int64_t, int>> scratch;
    std::vector<int> near;
    for (int i = 0; i < N; ++i) {
        nearest(X, X[i], with_ties ? N - 1 : std::max(k - 1, 1), i, key, scratch, near);
        groups.nearest_d[i] = near.empty() ? 0.0 : (X[near[0]] - X[i]).norm();
        std::vector<int>& members = groups.members[i];
        members.push_back(i);
        int neighbours = std::min<int>(k - 1, static_cast<int>(near.size()));
        if (with_ties && neighbours > 0) {
            const std::int64_t cut = key((X[near[neighbours - 1]] - X[i]).squaredNorm());
            while (neighbours < static_cast<int>(near.size()) && key((X[near[neighbours]] - X[i]).squaredNorm()) == cut)
                ++neighbours;
        }
        members.insert(members.end(), near.begin(), near.begin() + neighbours);
    }
    return groups;
}

// Connects the groups' overlap graph: joins the component of particle 0 to its nearest
// other component until one remains (an unconnected cluster would drift away).
void connect_groups(const std::vector<Vec3>& X, DistanceKey key, std::vector<std::vector<int>>& members) {
    const int N = static_cast<int>(X.size());
    UnionFind uf(N);
    for (int i = 0; i < N; ++i)
        for (int j : members[i]) uf.unite(i, j);
    for (;;) {
        const int root = uf.find(0);
        std::int64_t best = std::numeric_limits<std::int64_t>::max();
        int bi = -1, bj = -1;
        for (int i = 0; i < N; ++i) {
            if (uf.find(i) != root) continue;
            for (int j = 0; j < N; ++j) {
                if (uf.find(j) == root) continue;
                const std::int64_t d2 = key((X[i] - X[j]).squaredNorm());
                if (d2 < best) { best = d2; bi = i; bj = j; }
            }
        }
        if (bi < 0) break;
        members[bi].push_back(bj);
        members[bj].push_back(bi);
        uf.unite(bi, bj);
    }
}

struct Ownership {
    /// Candidate c's owners are owner[offset[c] .. offset[c+1]), each with its share of c.
    std::vector<int> offset, owner;
    std::vector<double> share;
    std::vector<double> owned;  ///< per particle: the candidates it owns (shares summed)
};

// Every candidate belongs to its nearest particle: ties go to the lowest index, or where
// `split_ties`, the candidate is shared equally among the tied particles.
Ownership assign_candidates(const std::vector<Vec3>& candidates, const std::vector<Vec3>& X, DistanceKey key,
                            bool split_ties) {
    const int C = static_cast<int>(candidates.size());
    const int N = static_cast<int>(X.size());
    Ownership own;
    own.offset.push_back(0);
    own.owned.assign(N, 0.0);
    for (int c = 0; c < C; ++c) {
        std::int64_t best = std::numeric_limits<std::int64_t>::max();
        const std::size_t from = own.owner.size();
        for (int i = 0; i < N; ++i) {
            const std::int64_t d2 = key((candidates[c] - X[i]).squaredNorm());
            if (d2 < best) {
                best = d2;
                own.owner.resize(from);
                own.owner.push_back(i);
            } else if (d2 == best && split_ties) {
                own.owner.push_back(i);
            }
        }
        const double share = 1.0 / static_cast<double>(own.owner.size() - from);
        for (std::size_t k = from; k < own.owner.size(); ++k) {
            own.share.push_back(share);
            own.owned[own.owner[k]] += share;
        }
        own.offset.push_back(static_cast<int>(own.owner.size()));
    }
    return own;
}

// Each particle's mass (its share of the candidates), its ellipsoid (axes from the
// covariance of the candidates it owns, radii clamped to [r/2, r] with r half the distance
// to the nearest particle), its rest orientation and its body inertia.
void fit_ellipsoids(Model& m, const std::vector<Vec3>& candidates, const Ownership& own,
                    const std::vector<double>& nearest_d) {
    const int C = static_cast<int>(candidates.size());
    const std::vector<Vec3>& X = m.rest_position_m;
    const int N = static_cast<int>(X.size());  // num_particles() counts masses, set here
    std::vector<Mat3> covariance(N, Mat3::Zero());
    for (int c = 0; c < C; ++c)
        for (int k = own.offset[c]; k < own.offset[c + 1]; ++k) {
            const Vec3 y = candidates[c] - X[own.owner[k]];
            covariance[own.owner[k]] += own.share[k] * (y * y.transpose());
        }
    m.mass_kg.resize(N);
    m.radii_m.resize(N);
    m.rest_orientation.resize(N);
    m.body_inertia_kgm2.resize(N);
    for (int i = 0; i < N; ++i) {
        m.mass_kg[i] = m.total_mass_kg * own.owned[i] / C;
        // characteristic radius: half the distance to the nearest particle (a quarter of
        // the object's size for a lone particle)
        const double r = N > 1 ? 0.5 * nearest_d[i] : 0.25 * m.characteristic_length_m;
        Eigen::SelfAdjointEigenSolver<Mat3> eig(covariance[i] / (own.owned[i] > 0.0 ? own.owned[i] : 1.0));
        Mat3 axes = eig.eigenvectors();
        if (axes.determinant() < 0.0) axes.col(0) = -axes.col(0);
        for (int a = 0; a < 3; ++a) {
            const double fitted = 2.0 * std::sqrt(std::max(eig.eigenvalues()[a], 0.0));
            m.radii_m[i][a] = std::clamp(fitted, 0.5 * r, r);  // [r/2, r]
        }
        m.rest_orientation[i] = Quat(axes).normalized();
        const Vec3 r2 = m.radii_m[i].cwiseAbs2();
        m.body_inertia_kgm2[i] =
            (m.mass_kg[i] / 5.0) * Vec3(r2.y() + r2.z(), r2.x() + r2.z(), r2.x() + r2.y());
    }
}

// Every particle has a mass and an extent: a particle that owns no candidate point (more
// particles asked for than distinct points: two placed on one spot) would have mass 0 and
// radius 0, and the force path would divide by them.
void check_particles(const ObjectDesc& d, const Model& m) {
    int empty = 0;
    for (int i = 0; i < m.num_particles(); ++i)
        if (!(m.mass_kg[i] > 0.0) || !(m.radii_m[i].minCoeff() > 0.0)) ++empty;
    if (empty == 0) return;
    std::ostringstream o;
    o << "gives " << empty << " particle(s) of zero mass or radius: the mesh has only "
      << m.num_particles() - empty << " distinct candidate points for " << m.num_particles()
      << " particles (ask for fewer, or raise placement.interior_cells)";
    fail(d, field_problem("placement.particles", d.placement.particles, o.str()));
}

// The split weights w_i = m_i / n_i (n_i: the groups particle i is in) and each particle's
// rest moment (w_i/5) diag(a², b², c²) R̄_iᵀ.
void split_weights(Model& m, const std::vector<std::vector<int>>& members) {
    const int N = m.num_particles();
    std::vector<int> group_count(N, 0);
    for (int g = 0; g < N; ++g)
        for (int i : members[g]) ++group_count[i];
    m.inv_group_count.resize(N);
    m.moment_rest.resize(N);
    for (int i = 0; i < N; ++i) {
        m.inv_group_count[i] = 1.0 / group_count[i];
        const double w = m.mass_kg[i] * m.inv_group_count[i];
        m.moment_rest[i] = (w / 5.0) * m.radii_m[i].cwiseAbs2().asDiagonal() *
                           m.rest_orientation[i].toRotationMatrix().transpose();
    }
}

// The groups in CSR: members, their weights and rest offsets from the group's centre of
// mass, each group's mass and centre particle.
void compile_groups(Model& m, const std::vector<std::vector<int>>& members) {
    const int N = m.num_particles();
    const std::vector<Vec3>& X = m.rest_position_m;
    m.group_offsets.push_back(0);
    for (int g = 0; g < N; ++g) {
        double M = 0.0;
        Vec3 c = Vec3::Zero();
        for (int i : members[g]) {
            const double w = m.mass_kg[i] * m.inv_group_count[i];
            M += w;
            c += w * X[i];
        }
        c /= M;
        for (int i : members[g]) {
            m.group_members.push_back(i);
            m.member_weight_kg.push_back(m.mass_kg[i] * m.inv_group_count[i]);
            m.member_rest_offset_m.push_back(X[i] - c);
        }
        m.group_offsets.push_back(static_cast<int>(m.group_members.size()));
        m.group_center.push_back(g);
        m.group_mass_kg.push_back(M);
    }
}

// Skin weights: each surface vertex bound to its k nearest particles with the kernel
// (1 - d²/h²)³, h the distance to the first particle left out, so weights fade to zero
// where the binding changes.
void skin_surface(Model& m, int skin_influences, DistanceKey key) {
    const std::vector<Vec3>& X = m.rest_position_m;
    const int V = m.num_vertices();
    const int influences = std::min(skin_influences, m.num_particles());
    std::vector<std::pair<std::int64_t, int>> scratch;
    std::vector<int> near;
    m.skin_offsets.push_back(0);
    for (int v = 0; v < V; ++v) {
        const Vec3& pv = m.rest_surface.positions[v];
        nearest(X, pv, influences + 1, -1, key, scratch, near);
        const int used = std::min<int>(influences, static_cast<int>(near.size()));
        double h2;
        if (static_cast<int>(near.size()) > used) {
            h2 = (X[near[used]] - pv).squaredNorm();
        } else {
            h2 = 4.0 * (X[near[used - 1]] - pv).squaredNorm();
        }
        double weights[17];
        double total = 0.0;
        for (int j = 0; j < used; ++j) {
            const double d2 = (X[near[j]] - pv).squaredNorm();
            const double t = h2 > 0.0 ? std::max(0.0, 1.0 - d2 / h2) : 0.0;
            weights[j] = t * t * t;
            total += weights[j];
        }
        for (int j = 0; j < used; ++j) {
            const int p = near[j];
            const double w = total > 0.0 ? weights[j] / total : 1.0 / used;
            if (w == 0.0) continue;
            m.skin_particle.push_back(p);
            m.skin_weight.push_back(w);
            m.skin_offset_body_m.push_back(m.rest_orientation[p].conjugate() * (pv - X[p]));
        }
        m.skin_offsets.push_back(static_cast<int>(m.skin_particle.size()));
    }
}

// The particles' order along the Z curve; a mirrored placement's orbits kept together
// (engine/particle_order.hpp).
std::vector<int> memory_order(const Model& m, const std::vector<Vec3>& candidates, const ObjectDesc& d) {
    if (d.placement.mirror_axes == 0) return z_order(m.rest_position_m);
    std::vector<std::vector<int>> orbits;
    const std::string problem = mirror_orbits(m.rest_position_m, d.placement.mirror_axes, mirror_tolerance_m(candidates), orbits);
    if (!problem.empty())  // (sampled by whole orbits, so not expected)
        fail(d, field_problem("placement.mirror", mirror_axes_name(d.placement.mirror_axes), "the particles are not symmetric: " + problem));
    return z_order_of_orbits(m.rest_position_m, orbits);
}

// Fixed regions and balls become anchors; every anchor must name a particle.
void anchor_fixed(Model& m, const ObjectDesc& d) {
    const int N = m.num_particles();
    const std::vector<Vec3>& X = m.rest_position_m;
    for (const FixedRegion& f : d.fixed_regions)
        for (int i = 0; i < N; ++i)
            if (f.normal.dot(X[i]) < f.offset_m) m.effects.anchors.push_back({i, X[i]});
    for (const FixedBall& b : d.fixed_balls) {
        int held = 0;
        for (int i = 0; i < N; ++i)
            if ((X[i] - b.center_m).norm() <= b.radius_m) {
                m.effects.anchors.push_back({i, X[i]});
                ++held;
            }
        if (held == 0) {
            std::ostringstream o;
            o << "anchor at (" << b.center_m.x() << ", " << b.center_m.y() << ", " << b.center_m.z()
              << ") m with radius_m = " << b.radius_m << " holds no particle";
            fail(d, o.str());
        }
    }
    for (const Anchor& a : m.effects.anchors)
        if (a.particle < 0 || a.particle >= N)
            fail(d, field_problem("anchor.particle", a.particle, "must be a particle index"));
}

}  // namespace

Model build_model(const ObjectDesc& d) {
    check_settings(d);
    const std::vector<Vec3> candidates = placement_candidates(d.surface, d.placement.interior_cells);
    check_particle_count(d, static_cast<int>(candidates.size()));
    check_effects(d);

    Model m = model_of(d);
    sample_particles(m, candidates, d);
    const DistanceKey key = key_for(candidates);
    const bool mirrored = d.placement.mirror_axes != 0;
    Groups groups = nearest_groups(m.rest_position_m, d.placement.group_size, key, mirrored);
    connect_groups(m.rest_position_m, key, groups.members);
    fit_ellipsoids(m, candidates, assign_candidates(candidates, m.rest_position_m, key, mirrored), groups.nearest_d);
    check_particles(d, m);
    split_weights(m, groups.members);
    compile_groups(m, groups.members);
    skin_surface(m, d.placement.skin_influences, key);
    // numbered along the Z curve (engine/particle_order.hpp): sampling order scatters
    // neighbours across memory; this renames them only, the object is the same
    relabel_particles(m, memory_order(m, candidates, d));
    anchor_fixed(m, d);
    return m;
}

}  // namespace oph
