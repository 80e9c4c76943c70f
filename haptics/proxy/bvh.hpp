// A refittable axis-aligned bounding-box tree over the triangles of a deforming surface,
// for the haptic proxy (method.md section 3). Units: metres.
//
// build() allocates once (the topology never changes); refit() recomputes every box
// bottom-up in O(n) without allocating, and is the normal per-physics-step path because the
// surface deforms but keeps its triangles. Queries allocate nothing: traversal is iterative
// with a fixed-size stack (kStackSize entries; the tree is split at the object median, so its
// depth is at most ceil(log2(ceil(n / kLeafSize))) + 1, which build() checks against
// kMaxDepth). Everything is deterministic: the same input gives the same tree and answers.
//
// Positions are passed to every call (the same std::vector<Vec3> as oph::TriMesh::positions
// or oph::Surface::positions_m); the triangles are copied at build() time.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "engine/math.hpp"

namespace oph::haptics {

/// Which part of a triangle a closest point or a contact lies on.
enum class TriFeature : std::uint8_t { Face, Edge, Vertex };

/// Closest point on one triangle to a point (Ericson, Real-Time Collision Detection, 5.1.5).
struct TriClosest {
    Vec3 point = Vec3::Zero();
    Vec3 barycentric = Vec3::Zero();  ///< point = b0 v0 + b1 v1 + b2 v2, all >= 0, sum 1
    TriFeature feature = TriFeature::Face;
    double distance_sq = 0.0;         ///< m^2
};
TriClosest closest_on_triangle(const Vec3& p, const Vec3& v0, const Vec3& v1, const Vec3& v2);

/// First contact of a sphere of radius r whose centre moves c(t) = a + t (b - a), t in [0, 1].
struct SweepHit {
    bool hit = false;
    double t = 1.0;                   ///< time of impact as a fraction of the motion a -> b
    int triangle = -1;                ///< the triangle's index in the build() array
    TriFeature feature = TriFeature::Face;
    Vec3 point = Vec3::Zero();        ///< contact point on the triangle (m)
    Vec3 barycentric = Vec3::Zero();  ///< of the contact point
    Vec3 normal = Vec3::Zero();       ///< unit, from the contact point towards the centre
    Vec3 center = Vec3::Zero();       ///< sphere centre at impact, a + t (b - a)
};

/// Continuous sphere sweep against one triangle (face, then its three edges as capsules,
/// then its three vertices). One-sided: the sphere is stopped only by the front (outer,
/// counter-clockwise) side, and only while it moves closer. A sphere that already overlaps
/// the triangle at t = 0 and moves closer gets t = 0.
bool sweep_sphere_triangle(const Vec3& a, const Vec3& d, double r, const Vec3& v0, const Vec3& v1,
                           const Vec3& v2, double t_max, SweepHit& hit);

/// Closest point on the surface to a point.
struct ClosestHit {
    bool found = false;
    int triangle = -1;
    TriFeature feature = TriFeature::Face;
    Vec3 point = Vec3::Zero();
    Vec3 barycentric = Vec3::Zero();
    double distance = 0.0;            ///< unsigned (m)
    double signed_distance = 0.0;     ///< negative behind the closest triangle (m)
};

class Bvh {
public:
    static constexpr int kLeafSize = 4;    ///< triangles per leaf at most
    static constexpr int kMaxDepth = 60;   ///< build() throws for a deeper tree
    static constexpr int kStackSize = 64;  ///< traversal stack entries (>= kMaxDepth + 1)

    /// Builds the tree (allocates). Throws std::invalid_argument for an index out of range.
    void build(const std::vector<Vec3>& positions, const std::vector<std::array<int, 3>>& triangles);
    /// Recomputes all boxes for moved vertices: O(n), bottom-up, no allocation. The vertex
    /// count must be the one build() saw.
    void refit(const std::vector<Vec3>& positions);

    /// First time of impact of a sphere of radius r moving a -> b (see sweep_sphere_triangle).
    /// Continuous: nothing is skipped however far the sphere moves in one call.
    SweepHit sweep_sphere(const std::vector<Vec3>& positions, const Vec3& a, const Vec3& b, double r) const;

    /// Closest point on the surface within max_distance of p (found = false beyond it).
    /// signed_distance is negative inside: its sign is that of (p - point) . N, with N the
    /// angle-weighted pseudo-normal of the closest feature (Baerentzen & Aanaes 2005: the face
    /// normal, the sum of the normals at an edge, the angle-weighted sum at a vertex), which
    /// is correct for a closed, consistently oriented surface.
    ClosestHit closest_point(const std::vector<Vec3>& positions, const Vec3& p, double max_distance) const;

    /// Whether closest_point(positions, p, max_distance) would find a point: the same
    /// tolerance, stopping at the first triangle within reach (cheaper: no closest search).
    bool any_within(const std::vector<Vec3>& positions, const Vec3& p, double max_distance) const;

    /// Triangles overlapping the sphere (center, radius), in traversal order
    /// (deterministic). Writes at most out.size() ids and returns how many overlap in all:
    /// a return value above out.size() means the buffer was too small.
    std::size_t overlap_sphere(const std::vector<Vec3>& positions, const Vec3& center, double radius,
                               std::span<int> out) const;

    /// Triangles whose own box overlaps the box [lo, hi], in traversal order (deterministic).
    /// Writes at most out.size() ids and returns how many there are in all.
    std::size_t overlap_box(const std::vector<Vec3>& positions, const Vec3& lo, const Vec3& hi, std::span<int> out) const;

    /// Winding number of the surface about p, counted along one ray from p: the sum over the
    /// triangles the ray p + s dir (s > 0) crosses of +1 where it leaves through the front
    /// (outer) side and -1 where it enters. For a closed, consistently oriented surface this is
    /// the generalised winding number, exact even where the surface folds over itself: 1 inside,
    /// 0 outside. `ambiguous` is set when the ray passes within round-off of an edge or a vertex
    /// (the count may then be off by one: cast another direction). No allocation.
    int ray_winding(const std::vector<Vec3>& positions, const Vec3& p, const Vec3& dir, bool& ambiguous) const;
    /// The winding number about p from ray_winding along up to three generic directions (an
    /// axis-aligned or diagonal ray would run along a box's edges), the first that passes clear
    /// of every edge and vertex: 0 outside a closed surface. When all three were ambiguous the
    /// last count is returned and `*ambiguous` (if given) is set. No allocation.
    int winding(const std::vector<Vec3>& positions, const Vec3& p, bool* ambiguous = nullptr) const;

    bool empty() const { return nodes_.empty(); }
    std::size_t num_nodes() const { return nodes_.size(); }
    std::size_t num_triangles() const { return tris_.size(); }
    std::size_t num_vertices() const { return num_vertices_; }
    int depth() const { return depth_; }
    /// Box of the whole surface (after the last build or refit).
    void root_bounds(Vec3& lo, Vec3& hi) const;

private:
    struct alignas(64) Node {  // one cache line each (a query reads about 40)
        double lo[3];
        double hi[3];
        std::int32_t first = 0;  ///< leaf: first slot in tris_; internal: index of the right child
        std::int32_t count = 0;  ///< leaf: triangles (> 0); internal: 0 (left child = this + 1)
        std::int32_t vfirst = 0; ///< leaf: first entry of its distinct vertices in leaf_vertices_
        std::int32_t vcount = 0; ///< leaf: how many (its triangles share about half their corners)
    };
    int build_node(int begin, int end, int depth, std::vector<int>& order,
                   const std::vector<Vec3>& centroids);
    template <class Visit>
    bool visit_near(const std::vector<Vec3>& positions, const Vec3& p, double r2, double box_tol, Visit&& visit) const;
    void list_leaf_vertices();
    void fit_leaf(Node& n, const std::vector<Vec3>& positions) const;

    std::vector<Node> nodes_;                 ///< depth-first pre-order: children after parents
    std::vector<std::array<int, 3>> tris_;    ///< triangles in leaf order
    std::vector<int> tri_id_;                 ///< original id of each slot of tris_
    std::vector<int> leaf_vertices_;          ///< each leaf's distinct vertices, leaf by leaf (refit reads these)
    std::size_t num_vertices_ = 0;
    int depth_ = 0;
};

}  // namespace oph::haptics
