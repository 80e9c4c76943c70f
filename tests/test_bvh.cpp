// The haptic BVH: refit against fresh builds and brute force, the continuous sphere sweep
// against analytic times of impact, closest points and signed distances, overlap queries.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "engine/mesh.hpp"
#include "haptics/proxy/bvh.hpp"
#include "haptics/proxy/proxy.hpp"

namespace oph::haptics {
namespace {

using Tris = std::vector<std::array<int, 3>>;

// Square z = 0, x and y in [-h, h], two triangles facing +z.
TriMesh square_patch(double h) {
    TriMesh m;
    m.positions = {Vec3(-h, -h, 0), Vec3(h, -h, 0), Vec3(h, h, 0), Vec3(-h, h, 0)};
    m.triangles = {{0, 1, 2}, {0, 2, 3}};
    return m;
}

TriMesh asset(const char* name, double height) {
    TriMesh m = load_mesh(std::string(OPH_ASSET_DIR) + "/meshes/" + name);
    const Aabb b = bounds(m.positions);
    const double s = height / b.size().y();
    transform_mesh(m, s, -s * b.center());
    return m;
}

// Brute-force references.
SweepHit brute_sweep(const TriMesh& m, const Vec3& a, const Vec3& b, double r) {
    SweepHit best;
    for (std::size_t i = 0; i < m.triangles.size(); ++i) {
        SweepHit h;
        const auto& t = m.triangles[i];
        if (sweep_sphere_triangle(a, b - a, r, m.positions[t[0]], m.positions[t[1]], m.positions[t[2]], best.t, h) &&
            (!best.hit || h.t < best.t)) {
            best = h;
            best.triangle = static_cast<int>(i);
        }
    }
    return best;
}

double brute_distance(const TriMesh& m, const Vec3& p) {
    double best = INFINITY;
    for (const auto& t : m.triangles)
        best = std::min(best, closest_on_triangle(p, m.positions[t[0]], m.positions[t[1]], m.positions[t[2]]).distance_sq);
    return std::sqrt(best);
}

std::vector<int> brute_overlap(const TriMesh& m, const Vec3& c, double r) {
    std::vector<int> ids;
    for (std::size_t i = 0; i < m.triangles.size(); ++i) {
        const auto& t = m.triangles[i];
        if (closest_on_triangle(c, m.positions[t[0]], m.positions[t[1]], m.positions[t[2]]).distance_sq <= r * r)
            ids.push_back(static_cast<int>(i));
    }
    return ids;
}

TEST(BvhTriangle, ClosestPointRegions) {
    const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
    TriClosest f = closest_on_triangle(Vec3(0.25, 0.25, 0.7), a, b, c);
    EXPECT_EQ(f.feature, TriFeature::Face);
    EXPECT_NEAR((f.point - Vec3(0.25, 0.25, 0)).norm(), 0.0, 1e-15);
    EXPECT_NEAR((f.barycentric - Vec3(0.5, 0.25, 0.25)).norm(), 0.0, 1e-15);
    EXPECT_NEAR(f.distance_sq, 0.49, 1e-15);
    TriClosest e = closest_on_triangle(Vec3(1, 1, 0.5), a, b, c);  // hypotenuse midpoint
    EXPECT_EQ(e.feature, TriFeature::Edge);
    EXPECT_NEAR((e.point - Vec3(0.5, 0.5, 0)).norm(), 0.0, 1e-15);
    EXPECT_NEAR(e.distance_sq, 0.5 + 0.25, 1e-15);
    TriClosest v = closest_on_triangle(Vec3(-1, -2, 0), a, b, c);
    EXPECT_EQ(v.feature, TriFeature::Vertex);
    EXPECT_EQ(v.barycentric, Vec3(1, 0, 0));
    EXPECT_NEAR(v.distance_sq, 5.0, 1e-15);
}

TEST(BvhSweep, TimeOfImpactOnTwoTrianglePlane) {
    const TriMesh m = square_patch(1.0);
    Bvh bvh;
    bvh.build(m.positions, m.triangles);
    const double r = 0.1, d = 0.5;
    // perpendicular: t = (d - r) / |b - a|, also exactly over the shared diagonal
    for (const Vec3& xy : {Vec3(0.3, -0.2, 0), Vec3(0.4, 0.4, 0), Vec3(-0.7, 0.1, 0)}) {
        const Vec3 a = xy + Vec3(0, 0, d), b = xy + Vec3(0, 0, -0.75);
        const SweepHit h = bvh.sweep_sphere(m.positions, a, b, r);
        ASSERT_TRUE(h.hit);
        EXPECT_NEAR(h.t, (d - r) / (b - a).norm(), 1e-15);
        EXPECT_NEAR((h.point - xy).norm(), 0.0, 1e-15);
        EXPECT_NEAR((h.normal - Vec3::UnitZ()).norm(), 0.0, 1e-15);
        EXPECT_NEAR((h.center - Vec3(xy.x(), xy.y(), r)).norm(), 0.0, 1e-15);
    }
    // oblique: only the normal component counts
    const Vec3 a(0.1, 0.2, 0.3), v(0.3, -0.2, -0.8);
    const SweepHit h = bvh.sweep_sphere(m.positions, a, a + v, r);
    ASSERT_TRUE(h.hit);
    EXPECT_NEAR(h.t, (0.3 - r) / 0.8, 1e-15);
    EXPECT_EQ(h.feature, TriFeature::Face);
    // too short, moving away, or coming from behind: no hit
    EXPECT_FALSE(bvh.sweep_sphere(m.positions, a, a + 0.2 * v, r).hit);
    EXPECT_FALSE(bvh.sweep_sphere(m.positions, a, a - v, r).hit);
    EXPECT_FALSE(bvh.sweep_sphere(m.positions, Vec3(0, 0, -0.5), Vec3(0, 0, 0.5), r).hit);
}

TEST(BvhSweep, EdgeAndVertexFeatures) {
    const TriMesh m = square_patch(1.0);
    Bvh bvh;
    bvh.build(m.positions, m.triangles);
    const double r = 0.1;
    // along the plane into the edge x = 1 from outside: contact when the centre is r away
    SweepHit e = bvh.sweep_sphere(m.positions, Vec3(2, 0.3, 0.06), Vec3(0, 0.3, 0.06), r);
    ASSERT_TRUE(e.hit);
    EXPECT_EQ(e.feature, TriFeature::Edge);
    const double dx = std::sqrt(r * r - 0.06 * 0.06);  // centre at x = 1 + dx
    EXPECT_NEAR(e.t, (1.0 - dx) / 2.0, 1e-14);
    EXPECT_NEAR((e.point - Vec3(1, 0.3, 0)).norm(), 0.0, 1e-14);
    EXPECT_NEAR((e.normal - Vec3(dx, 0, 0.06) / r).norm(), 0.0, 1e-13);
    // diagonally into the corner (1, 1, 0)
    const Vec3 dir = Vec3(1, 1, 1).normalized();
    const Vec3 a = Vec3(1, 1, 0) + 0.5 * dir;
    SweepHit v = bvh.sweep_sphere(m.positions, a, a - dir, r);
    ASSERT_TRUE(v.hit);
    EXPECT_EQ(v.feature, TriFeature::Vertex);
    EXPECT_NEAR(v.t, 0.5 - r, 1e-14);
    EXPECT_NEAR((v.normal - dir).norm(), 0.0, 1e-13);
    EXPECT_NEAR((v.point - Vec3(1, 1, 0)).norm(), 0.0, 1e-15);
    // parallel to the edge x = 1 just outside the square: the corner (1, -1, 0) stops it
    const SweepHit pv = bvh.sweep_sphere(m.positions, Vec3(1.09, -2, 0.01), Vec3(1.09, 2, 0.01), r);
    ASSERT_TRUE(pv.hit);
    EXPECT_EQ(pv.feature, TriFeature::Vertex);
    EXPECT_NEAR(pv.t, (1.0 - std::sqrt(r * r - 0.09 * 0.09 - 0.01 * 0.01)) / 4.0, 1e-14);
    // passing by more than r (0.1004 from the edge): no hit
    EXPECT_FALSE(bvh.sweep_sphere(m.positions, Vec3(1.0999, -2, 0.01), Vec3(1.0999, 2, 0.01), r).hit);
}

TEST(BvhSweep, FastMotionThroughThinBoxStopsAtNearFace) {
    const TriMesh box = load_mesh(std::string(OPH_ASSET_DIR) + "/meshes/box.obj");  // 2 cm cube at the origin
    Bvh bvh;
    bvh.build(box.positions, box.triangles);
    const double r = 0.001;
    // 10 cm in one call, straight through the cube
    const Vec3 a(0.0013, -0.0021, 0.06), b(0.0013, -0.0021, -0.04);
    const SweepHit h = bvh.sweep_sphere(box.positions, a, b, r);
    ASSERT_TRUE(h.hit);
    EXPECT_NEAR(h.t, (0.06 - 0.01 - r) / 0.1, 1e-14);
    EXPECT_NEAR(h.point.z(), 0.01, 1e-15);
    EXPECT_NEAR((h.normal - Vec3::UnitZ()).norm(), 0.0, 1e-12);
    const SweepHit hb = brute_sweep(box, a, b, r);
    EXPECT_EQ(h.t, hb.t);
    EXPECT_EQ(h.triangle, hb.triangle);
    // sideways through a corner region at 50 m per call: still the first contact
    const Vec3 c(-30, 0.0105, 0.0105), d(20, 0.0105, 0.0105);
    const SweepHit g = bvh.sweep_sphere(box.positions, c, d, r);
    const SweepHit gb = brute_sweep(box, c, d, r);
    ASSERT_TRUE(g.hit);
    EXPECT_EQ(g.t, gb.t);
    EXPECT_EQ(g.feature, TriFeature::Vertex);  // the corner (-0.01, 0.01, 0.01) comes first
    EXPECT_NEAR(g.center.x(), -0.01 - std::sqrt(r * r - 2 * 0.0005 * 0.0005), 1e-12);
    // from inside, moving out: one-sided, the box does not stop it
    EXPECT_FALSE(bvh.sweep_sphere(box.positions, Vec3(0, 0, 0), Vec3(0, 0, 0.1), r).hit);
}

TEST(BvhRefit, MovedVerticesGiveSameAnswersAsFreshBuildAndBruteForce) {
    TriMesh m = asset("bunny.obj", 0.08);
    Bvh refitted;
    refitted.build(m.positions, m.triangles);
    // move every vertex (a non-rigid wobble of up to ~5 mm), then refit
    for (Vec3& p : m.positions)
        p += Vec3(0.004 * std::sin(80 * p.y()), 0.003 * std::cos(60 * p.x()), 0.002 * std::sin(90 * p.x() + 40 * p.z()));
    refitted.refit(m.positions);
    Bvh fresh;
    fresh.build(m.positions, m.triangles);
    Vec3 lo, hi, flo, fhi;
    refitted.root_bounds(lo, hi);
    fresh.root_bounds(flo, fhi);
    EXPECT_EQ(lo, flo);
    EXPECT_EQ(hi, fhi);
    const Aabb bb = bounds(m.positions);
    EXPECT_EQ(lo, bb.lo);
    EXPECT_EQ(hi, bb.hi);

    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-0.06, 0.06);
    int sweeps_hit = 0;
    std::vector<int> buf(4096);
    for (int q = 0; q < 300; ++q) {
        const Vec3 p(u(rng), u(rng), u(rng));
        const Vec3 p2(u(rng), u(rng), u(rng));
        // closest point
        const ClosestHit c1 = refitted.closest_point(m.positions, p, 1.0);
        const ClosestHit c2 = fresh.closest_point(m.positions, p, 1.0);
        ASSERT_TRUE(c1.found && c2.found);
        EXPECT_EQ(c1.distance, c2.distance);
        EXPECT_EQ(c1.signed_distance, c2.signed_distance);
        EXPECT_NEAR(c1.distance, brute_distance(m, p), 1e-15);
        // sweep
        const SweepHit s1 = refitted.sweep_sphere(m.positions, p, p2, 0.002);
        const SweepHit s2 = fresh.sweep_sphere(m.positions, p, p2, 0.002);
        const SweepHit sb = brute_sweep(m, p, p2, 0.002);
        ASSERT_EQ(s1.hit, sb.hit);
        ASSERT_EQ(s2.hit, sb.hit);
        if (sb.hit) {
            ++sweeps_hit;
            EXPECT_EQ(s1.t, sb.t);
            EXPECT_EQ(s2.t, sb.t);
            EXPECT_NEAR((s1.center - sb.center).norm(), 0.0, 1e-15);
        }
        // overlap
        const double rad = 0.004;
        std::vector<int> want = brute_overlap(m, p, rad);
        const std::size_t n1 = refitted.overlap_sphere(m.positions, p, rad, buf);
        std::vector<int> got(buf.begin(), buf.begin() + static_cast<long>(n1));
        std::sort(got.begin(), got.end());
        EXPECT_EQ(got, want);
        const std::size_t n2 = fresh.overlap_sphere(m.positions, p, rad, buf);
        EXPECT_EQ(n2, want.size());
    }
    EXPECT_GT(sweeps_hit, 50);  // the random segments do cross the bunny
}

// The proxy's regime: points about a radius off the surface, short sweeps along it, reach
// queries at the threshold. The culls (a triangle's own box before the exact tests, the plane
// slab before the edges) must change no answer: every query equals brute force.
TEST(BvhQueries, NearTheSurfaceShortSweepsOverlapsAndReachMatchBruteForce) {
    const TriMesh m = asset("bunny.obj", 0.08);
    Bvh bvh;
    bvh.build(m.positions, m.triangles);
    std::mt19937 rng(11);
    std::uniform_int_distribution<int> pick(0, static_cast<int>(m.triangles.size()) - 1);
    std::uniform_real_distribution<double> u(0.0, 1.0), off(0.9e-3, 1.8e-3), step(-1.5e-3, 1.5e-3);
    const double r = 1e-3;
    std::vector<int> buf(256);
    int hits = 0, within = 0;
    for (int q = 0; q < 2000; ++q) {
        const auto& t = m.triangles[static_cast<std::size_t>(pick(rng))];
        const Vec3 &v0 = m.positions[t[0]], &v1 = m.positions[t[1]], &v2 = m.positions[t[2]];
        double b1 = u(rng), b2 = u(rng);
        if (b1 + b2 > 1.0) b1 = 1.0 - b1, b2 = 1.0 - b2;
        const Vec3 n = (v1 - v0).cross(v2 - v0).normalized();
        const Vec3 p = v0 + b1 * (v1 - v0) + b2 * (v2 - v0) + off(rng) * n;
        const Vec3 p2 = p + Vec3(step(rng), step(rng), step(rng));
        const SweepHit s = bvh.sweep_sphere(m.positions, p, p2, r);
        const SweepHit sb = brute_sweep(m, p, p2, r);
        ASSERT_EQ(s.hit, sb.hit) << "query " << q;
        if (sb.hit) {
            ++hits;
            EXPECT_EQ(s.t, sb.t);
            // at a shared edge or vertex either triangle may report the point; at t = 0 (the
            // sphere starts touching several) the first found in each order
            if (sb.t > 0.0) {
                EXPECT_NEAR((s.point - sb.point).norm(), 0.0, 1e-15) << "query " << q;
            }
        }
        std::vector<int> want = brute_overlap(m, p, r);
        const std::size_t k = bvh.overlap_sphere(m.positions, p, r, buf);
        ASSERT_LE(k, buf.size());
        std::vector<int> got(buf.begin(), buf.begin() + static_cast<long>(k));
        std::sort(got.begin(), got.end());
        EXPECT_EQ(got, want) << "query " << q;
        // any_within answers as closest_point's `found`, on both sides of the distance
        const double d = brute_distance(m, p);
        for (const double reach : {d * (1.0 - 1e-6), d * (1.0 + 1e-6), 0.5 * d, 2.0 * d}) {
            const bool any = bvh.any_within(m.positions, p, reach);
            EXPECT_EQ(any, bvh.closest_point(m.positions, p, reach).found) << "query " << q << " reach " << reach;
            within += any;
        }
    }
    EXPECT_GT(hits, 200);     // many sweeps do reach the surface
    EXPECT_GT(within, 3000);  // and the reach queries fall on both sides
    EXPECT_LT(within, 6000);
}

TEST(BvhTree, DepthBoundAndDeterminism) {
    const TriMesh m = asset("bunny.obj", 0.08);
    Bvh a, b;
    a.build(m.positions, m.triangles);
    b.build(m.positions, m.triangles);
    const int n = static_cast<int>(m.triangles.size());
    const int leaves = (n + Bvh::kLeafSize - 1) / Bvh::kLeafSize;
    EXPECT_LE(a.depth(), static_cast<int>(std::ceil(std::log2(leaves))) + 1);
    EXPECT_EQ(a.num_triangles(), m.triangles.size());
    EXPECT_EQ(a.num_nodes(), b.num_nodes());
    const Vec3 p(0.01, 0.02, 0.05);
    const SweepHit s1 = a.sweep_sphere(m.positions, p, -p, 0.001), s2 = b.sweep_sphere(m.positions, p, -p, 0.001);
    EXPECT_EQ(s1.triangle, s2.triangle);
    EXPECT_EQ(s1.t, s2.t);
    EXPECT_THROW(a.build(m.positions, Tris{{0, 1, 99999}}), std::invalid_argument);
}

TEST(BvhClosest, SignedDistanceOfBoxAndRadiusLimit) {
    const TriMesh box = load_mesh(std::string(OPH_ASSET_DIR) + "/meshes/box.obj");
    Bvh bvh;
    bvh.build(box.positions, box.triangles);
    const ClosestHit in = bvh.closest_point(box.positions, Vec3(0.002, 0.001, 0.007), 1.0);
    ASSERT_TRUE(in.found);
    EXPECT_NEAR(in.signed_distance, -0.003, 1e-15);  // below the top face
    // outside a convex edge and a convex vertex: positive, measured to the edge / corner
    const ClosestHit edge = bvh.closest_point(box.positions, Vec3(0.013, 0.002, 0.014), 1.0);
    EXPECT_NEAR(edge.signed_distance, 0.005, 1e-15);
    const ClosestHit corner = bvh.closest_point(box.positions, Vec3(0.012, -0.012, 0.012), 1.0);
    EXPECT_NEAR(corner.signed_distance, std::sqrt(3.0) * 0.002, 1e-15);
    // inside, nearest to an edge's two faces at once
    const ClosestHit mid = bvh.closest_point(box.positions, Vec3(0.008, 0.0, 0.008), 1.0);
    EXPECT_NEAR(mid.signed_distance, -0.002, 1e-15);
    // the radius limit
    EXPECT_FALSE(bvh.closest_point(box.positions, Vec3(0, 0, 0.02), 0.0099).found);
    EXPECT_TRUE(bvh.closest_point(box.positions, Vec3(0, 0, 0.02), 0.0101).found);
}

TEST(BvhOverlap, FixedCapacityBufferReportsTotal) {
    const TriMesh m = square_patch(1.0);
    Bvh bvh;
    bvh.build(m.positions, m.triangles);
    int one[1] = {-1};
    EXPECT_EQ(bvh.overlap_sphere(m.positions, Vec3(0, 0, 0.05), 0.1, one), 2u);  // both, one written
    EXPECT_TRUE(one[0] == 0 || one[0] == 1);
    int two[2] = {-1, -1};
    EXPECT_EQ(bvh.overlap_sphere(m.positions, Vec3(0.5, -0.5, 0.05), 0.1, two), 1u);
    EXPECT_EQ(two[0], 0);  // the triangle (0, 1, 2) holds (0.5, -0.5)
    EXPECT_EQ(bvh.overlap_sphere(m.positions, Vec3(0, 0, 0.1001), 0.1, two), 0u);
    EXPECT_EQ(bvh.overlap_sphere(m.positions, Vec3(0, 0, 0.0999), 0.1, two), 2u);
}

}  // namespace
}  // namespace oph::haptics

namespace oph::haptics {
namespace {

// The winding number along a ray: 1 inside a closed surface, 0 outside, whatever the ray's
// direction; 2 inside two nested copies of the same orientation, 0 between a box and an
// inverted copy inside it (a fold: the surface doubles back over itself).
TEST(BvhWinding, InsideOutsideNestedAndInverted) {
    const TriMesh box = load_mesh(std::string(OPH_ASSET_DIR) + "/meshes/box.obj");  // 2 cm cube at the origin
    ASSERT_TRUE(closed_surface(box.triangles));
    Bvh bvh;
    bvh.build(box.positions, box.triangles);
    const Vec3 dirs[] = {Vec3(0.2113, 0.9561, 0.2031).normalized(), Vec3(-0.6737, 0.3119, 0.6699).normalized(),
                         Vec3(0.5378, -0.7423, -0.3997).normalized()};
    const Vec3 inside[] = {Vec3(0.0013, 0.0021, -0.0007), Vec3(0.0093, -0.0091, 0.0089)};
    const Vec3 outside[] = {Vec3(0.0013, 0.0121, -0.0007), Vec3(0.0, -0.05, 0.0), Vec3(0.3, 0.2, 0.1)};
    for (const Vec3& d : dirs) {
        bool ambiguous = true;
        for (const Vec3& p : inside) {
            EXPECT_EQ(bvh.ray_winding(box.positions, p, d, ambiguous), 1) << p.transpose();
            EXPECT_FALSE(ambiguous);
        }
        for (const Vec3& p : outside) EXPECT_EQ(bvh.ray_winding(box.positions, p, d, ambiguous), 0) << p.transpose();
    }
    // a half-size copy inside, first the same way round, then turned inside out
    TriMesh two = box;
    const int n = static_cast<int>(box.positions.size());
    for (const Vec3& v : box.positions) two.positions.push_back(0.5 * v);
    for (const auto& t : box.triangles) two.triangles.push_back({t[0] + n, t[1] + n, t[2] + n});
    Bvh nested;
    nested.build(two.positions, two.triangles);
    bool ambiguous = false;
    EXPECT_EQ(nested.ray_winding(two.positions, inside[0], dirs[0], ambiguous), 2);
    EXPECT_EQ(nested.ray_winding(two.positions, inside[1], dirs[0], ambiguous), 1);
    TriMesh folded = two;
    for (std::size_t i = box.triangles.size(); i < folded.triangles.size(); ++i) std::swap(folded.triangles[i][1], folded.triangles[i][2]);
    Bvh fold;
    fold.build(folded.positions, folded.triangles);
    EXPECT_EQ(fold.ray_winding(folded.positions, inside[0], dirs[1], ambiguous), 0);
    EXPECT_EQ(fold.ray_winding(folded.positions, inside[1], dirs[1], ambiguous), 1);
    // a ray through a vertex is flagged
    bvh.ray_winding(box.positions, Vec3::Zero(), Vec3(1, 1, 1).normalized(), ambiguous);
    EXPECT_TRUE(ambiguous);
}

TEST(BvhWinding, ClosedSurfaceNeedsEveryEdgeTwiceInOppositeDirections) {
    const TriMesh box = load_mesh(std::string(OPH_ASSET_DIR) + "/meshes/box.obj");
    EXPECT_TRUE(closed_surface(box.triangles));
    auto open = box.triangles;
    open.pop_back();
    EXPECT_FALSE(closed_surface(open));
    auto flipped = box.triangles;
    std::swap(flipped[3][1], flipped[3][2]);
    EXPECT_FALSE(closed_surface(flipped));
    EXPECT_FALSE(closed_surface({}));
}

}  // namespace
}  // namespace oph::haptics
