// The 6-DOF tool proxy on still surfaces (haptics/tool/tool_proxy.hpp): the segment-triangle
// distance against dense sampling, the box query against brute force, and the proxy's
// pose and wrench against analytic equilibria (flat, off-centre, turned, one sphere as the
// 3-DOF proxy), then a random walk of a 16-sphere tool that must never end inside the bunny.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "engine/mesh.hpp"
#include "haptics/proxy/bvh.hpp"
#include "haptics/proxy/proxy.hpp"
#include "haptics/tool/segment_triangle.hpp"
#include "haptics/tool/tool_proxy.hpp"

namespace oph::haptics {
namespace {

TriMesh asset(const char* name, double height) {
    TriMesh m = load_mesh(std::string(OPH_ASSET_DIR) + "/meshes/" + name);
    const Aabb b = bounds(m.positions);
    const double s = height / b.size().y();
    transform_mesh(m, s, -s * b.center());
    return m;
}

Vec3 random_unit(std::mt19937& rng) {
    std::normal_distribution<double> n;
    return Vec3(n(rng), n(rng), n(rng)).normalized();
}

TEST(SegmentTriangle, MatchesDenseSamplingOfTheSegment) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int trial = 0; trial < 2000; ++trial) {
        const Vec3 v0(u(rng), u(rng), u(rng)), v1(u(rng), u(rng), u(rng)), v2(u(rng), u(rng), u(rng));
        const Vec3 a(u(rng), u(rng), u(rng));
        const Vec3 b = trial % 10 == 0 ? a : Vec3(u(rng), u(rng), u(rng));
        const SegmentTriangleClosest c = closest_segment_triangle(a, b, v0, v1, v2);
        const int n = 4000;
        double sampled = INFINITY;
        for (int i = 0; i <= n; ++i) {
            const Vec3 p = a + (static_cast<double>(i) / n) * (b - a);
            sampled = std::min(sampled, std::sqrt(closest_on_triangle(p, v0, v1, v2).distance_sq));
        }
        const double exact = std::sqrt(c.distance_sq);
        // the distance is 1-Lipschitz along the segment: sampling overestimates by <= L / 2n
        ASSERT_LE(exact, sampled + 1e-12) << trial;
        ASSERT_GE(exact, sampled - (b - a).norm() / (2.0 * n) - 1e-12) << trial;
        // the reported points are that far apart, on the segment and on the triangle
        ASSERT_NEAR((c.on_segment - c.on_triangle).norm(), exact, 1e-12);
        ASSERT_NEAR((a + c.s * (b - a) - c.on_segment).norm(), 0.0, 1e-12);
        const Vec3 from_bary = c.barycentric[0] * v0 + c.barycentric[1] * v1 + c.barycentric[2] * v2;
        ASSERT_NEAR((from_bary - c.on_triangle).norm(), 0.0, 1e-12);
    }
}

TEST(SegmentTriangle, ACrossingSegmentIsAtDistanceZero) {
    const Vec3 v0(0, 0, 0), v1(1, 0, 0), v2(0, 1, 0);
    const SegmentTriangleClosest c = closest_segment_triangle(Vec3(0.2, 0.3, -1), Vec3(0.2, 0.3, 3), v0, v1, v2);
    EXPECT_EQ(c.distance_sq, 0.0);
    EXPECT_NEAR(c.s, 0.25, 1e-15);
    EXPECT_NEAR((c.on_triangle - Vec3(0.2, 0.3, 0)).norm(), 0.0, 1e-15);
}

// A segment parallel to the face over it is closest along an interval (a line contact): the
// interval is where its shadow lies on the triangle, the pair is its middle, and the mirror
// image of the input gives the mirror image of the answer (nothing depends on the order the
// candidate pairs are tried in). A tilted segment has one closest point, its lower end.
TEST(SegmentTriangle, AParallelSegmentIsALineContactOverItsShadowOnTheTriangle) {
    const Vec3 v0(-1, 0, -1), v1(1, 0, -1), v2(0, 0, 1);  // in y = 0, symmetric in x
    const Vec3 a(-3, 0.5, -0.5), b(3, 0.5, -0.5);        // above, along x, at z = -0.5
    // the triangle's width at z = -0.5 is x in [-0.75, 0.75]: s in [0.375, 0.625]
    const SegmentTriangleClosest c = closest_segment_triangle(a, b, v0, v1, v2);
    EXPECT_NEAR(c.distance_sq, 0.25, 1e-15);
    EXPECT_NEAR(c.s_lo, 0.375, 1e-12);
    EXPECT_NEAR(c.s_hi, 0.625, 1e-12);
    EXPECT_NEAR(c.s, 0.5, 1e-12);
    EXPECT_NEAR((c.on_triangle - Vec3(0, 0, -0.5)).norm(), 0.0, 1e-12);
    const auto flip = [](Vec3 p) { p.x() = -p.x(); return p; };
    const SegmentTriangleClosest m = closest_segment_triangle(flip(a), flip(b), flip(v1), flip(v0), flip(v2));
    EXPECT_LT((m.on_triangle - flip(c.on_triangle)).norm(), 1e-15);
    EXPECT_LT((m.on_segment - flip(c.on_segment)).norm(), 1e-15);
    const SegmentTriangleClosest t = closest_segment_triangle(a, b + Vec3(0, 0.01, 0), v0, v1, v2);
    EXPECT_EQ(t.s_lo, t.s_hi);
    EXPECT_EQ(t.s, t.s_lo);
    EXPECT_NEAR(t.on_segment.x(), -0.75, 0.01);  // near the lower end of its shadow
}

TEST(BvhBoxQuery, HoldsExactlyTheTrianglesWhoseBoxesOverlap) {
    const TriMesh bunny = asset("bunny.obj", 0.1);
    Bvh bvh;
    bvh.build(bunny.positions, bunny.triangles);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-0.06, 0.06), s(0.0, 0.02);
    std::vector<int> out(bunny.triangles.size());
    for (int trial = 0; trial < 200; ++trial) {
        const Vec3 lo(u(rng), u(rng), u(rng));
        const Vec3 hi = lo + Vec3(s(rng), s(rng), s(rng));
        const std::size_t n = bvh.overlap_box(bunny.positions, lo, hi, out);
        ASSERT_LE(n, out.size());
        std::vector<int> listed(out.begin(), out.begin() + static_cast<long>(n)), brute;
        for (std::size_t t = 0; t < bunny.triangles.size(); ++t) {
            const auto& tri = bunny.triangles[t];
            const Vec3 &v0 = bunny.positions[tri[0]], &v1 = bunny.positions[tri[1]], &v2 = bunny.positions[tri[2]];
            const Vec3 tl = v0.cwiseMin(v1).cwiseMin(v2), th = v0.cwiseMax(v1).cwiseMax(v2);
            if (!((tl.array() > hi.array()).any() || (th.array() < lo.array()).any())) brute.push_back(static_cast<int>(t));
        }
        std::sort(listed.begin(), listed.end());
        ASSERT_EQ(listed, brute) << "trial " << trial;
    }
}

TEST(ToolProxySettingsCheck, EachFieldOutOfRangeIsNamedWithItsValue) {
    EXPECT_EQ(tool_proxy_settings_problem(ToolProxySettings{}), "");
    const auto problem = [](auto set) {
        ToolProxySettings s;
        set(s);
        return tool_proxy_settings_problem(s);
    };
    EXPECT_EQ(problem([](ToolProxySettings& s) { s.skin_m = 0.0; }).rfind("skin_m = 0", 0), 0u);
    EXPECT_EQ(problem([](ToolProxySettings& s) { s.reach_m = 1e-6; }).rfind("reach_m = 1e-06", 0), 0u);
    EXPECT_EQ(problem([](ToolProxySettings& s) { s.first_reach_m = 0.003; }).rfind("first_reach_m = 0.003", 0), 0u);
    EXPECT_EQ(problem([](ToolProxySettings& s) { s.first_reach_m = 1e-5; }).rfind("first_reach_m = 1e-05", 0), 0u);
    EXPECT_EQ(problem([](ToolProxySettings& s) { s.first_reach_m = NAN; }).rfind("first_reach_m = nan", 0), 0u);
    EXPECT_EQ(problem([](ToolProxySettings& s) { s.first_reach_m = s.reach_m; }), "");  // the full search every tick
    EXPECT_EQ(problem([](ToolProxySettings& s) { s.k_t_Nm_per_rad = -1.0; }).rfind("k_t_Nm_per_rad = -1", 0), 0u);
    EXPECT_EQ(problem([](ToolProxySettings& s) { s.max_iterations = 0; }).rfind("max_iterations = 0", 0), 0u);
    EXPECT_EQ(problem([](ToolProxySettings& s) { s.fresh_steps = 0; }).rfind("fresh_steps = 0", 0), 0u);
    EXPECT_EQ(problem([](ToolProxySettings& s) { s.fresh_steps = 65; }).rfind("fresh_steps = 65", 0), 0u);
    ToolDesc sphere;
    sphere.parts.push_back({Vec3::Zero(), Vec3::Zero(), 0.001});
    ToolProxySettings bad;
    bad.first_reach_m = 0.01;
    EXPECT_THROW(ToolProxy(sphere, bad), std::invalid_argument);
}

// The 2 cm box of the paper, centred: its top face is y = 0.01, x and z in [-0.01, 0.01].
struct BoxFixture : ::testing::Test {
    TriMesh box = asset("box.obj", 0.02);
    Bvh bvh;
    ToolProxySettings settings;
    void SetUp() override {
        bvh.build(box.positions, box.triangles);
        settings.k_f_N_per_m = 300.0;
        settings.k_t_Nm_per_rad = 0.1;
    }
    // Runs the proxy `ticks` times towards the device pose; returns the coupling wrench on the
    // user, F = k_f (x - u), τ = k_t log(q q_u⁻¹).
    void settle(ToolProxy& p, const Vec3& u, const Quat& q, int ticks, Vec3& force, Vec3& torque) const {
        for (int i = 0; i < ticks; ++i) p.update(box.positions, box.triangles, bvh, u, q);
        force = settings.k_f_N_per_m * (p.position() - u);
        torque = settings.k_t_Nm_per_rad * quat_log_short(p.orientation() * q.conjugate());
    }
    static ToolDesc capsule(const Vec3& a, const Vec3& b, double r) {
        ToolDesc t;
        t.name = "test capsule";
        t.parts.push_back({a, b, r});
        return t;
    }
};

TEST_F(BoxFixture, ACapsulePressedFlatAndCentredFeelsNoTorque) {
    const double r = 0.003, depth = 0.002;
    ToolProxy p(capsule(Vec3(-0.008, 0, 0), Vec3(0.008, 0, 0), r), settings);
    const Vec3 above(0.0, 0.01 + r + 0.005, 0.0);
    p.reset(above, Quat::Identity());
    const Vec3 u(0.0, 0.01 + r - depth, 0.0);
    Vec3 f, tau;
    settle(p, u, Quat::Identity(), 50, f, tau);
    ASSERT_TRUE(p.in_contact());
    EXPECT_GE(p.num_pairs(), 2);
    // rests on the face at r + skin, level; the force is the spring's, the torque round-off
    EXPECT_NEAR(p.position().y(), 0.01 + r + settings.skin_m, 1e-12);
    EXPECT_NEAR(f.y(), settings.k_f_N_per_m * (depth + settings.skin_m), 1e-9);
    EXPECT_LT(tau.norm(), 1e-15);
    EXPECT_LT(quat_log_short(p.orientation()).norm(), 1e-14);
    EXPECT_NEAR(p.penetration_m(), settings.skin_m, 1e-12);
}

// The object is pushed where the tool rests on it. Four spheres flat on the face are one
// contact more than the wrench needs (a force and two torques): the active set carries the
// pad on the three it added first, but the shares are the minimum-norm spread of the same
// wrench over every touching row, a quarter each, and sum to the spring's force.
TEST_F(BoxFixture, AFlatPadIsCarriedOnAllItsSpheresNotOnTheThreeTheSolverPicked) {
    const double r = 0.001;
    ToolDesc pad;
    for (const Vec3& c : {Vec3(-0.003, 0, -0.003), Vec3(0.003, 0, -0.003), Vec3(-0.003, 0, 0.003), Vec3(0.003, 0, 0.003)})
        pad.parts.push_back({c, c, r});
    ToolProxy p(pad, settings);
    p.reset(Vec3(0.001, 0.01 + r + 0.002, 0.002), Quat::Identity());
    const Vec3 u(0.001, 0.01 + r - 0.002, 0.002);
    Vec3 f, tau;
    settle(p, u, Quat::Identity(), 50, f, tau);
    ASSERT_TRUE(p.in_contact());
    double total = 0.0;
    int pushing = 0;
    for (int i = 0; i < p.num_contacts(); ++i) pushing += p.contact(i).force_N > 0.0 ? 1 : 0;
    EXPECT_LE(pushing, 3);  // the solver's own choice: independent rows only
    for (int i = 0; i < p.num_pairs(); ++i) {
        const ToolContact c = p.merged(i);
        if (c.gap_m > settings.skin_m) continue;  // (a pair with another triangle of the face, beside)
        total += c.share;
    }
    EXPECT_NEAR(total, f.norm(), 1e-9);
    for (int k = 0; k < 4; ++k) {
        double of_sphere = 0.0;
        for (int i = 0; i < p.num_pairs(); ++i)
            if (p.merged(i).part == k) of_sphere += p.merged(i).share;
        EXPECT_NEAR(of_sphere, 0.25 * f.norm(), 1e-9) << "sphere " << k;
    }
}

TEST_F(BoxFixture, ACapsuleLeveredOnTheBoxEdgeFeelsTheTorqueOfItsContactForce) {
    // the grip beyond the box's edge x = 0.01, the capsule reaching back over the top: pressed
    // down, it pivots on the edge, and the torque about the grip is r x F of that contact
    const double r = 0.002;
    ToolProxy p(capsule(Vec3(0, 0, 0), Vec3(-0.02, 0, 0), r), settings);
    const Vec3 grip(0.015, 0.01 + r + 0.003, 0.0);
    p.reset(grip, Quat::Identity());
    const Vec3 u(0.015, 0.01 + r - 0.003, 0.0);
    Vec3 f, tau;
    settle(p, u, Quat::Identity(), 200, f, tau);
    ASSERT_TRUE(p.in_contact());
    // the contact force acts at the contact point(s): their λ-weighted point
    Vec3 point = Vec3::Zero(), contact_force = Vec3::Zero();
    for (int i = 0; i < p.num_contacts(); ++i) {
        point += p.contact(i).force_N * p.contact(i).point_m;
        contact_force += p.contact(i).force_N * p.contact(i).normal;
    }
    point /= contact_force.norm();
    ASSERT_GT(f.norm(), 0.1);
    EXPECT_LT((contact_force - f).norm(), 0.01 * f.norm());
    const Vec3 expected = (point - u).cross(f);   // about the grip
    ASSERT_GT(expected.norm(), 1e-3);
    EXPECT_LT((tau - expected).norm(), 0.01 * expected.norm()) << tau.transpose() << " vs " << expected.transpose();
    // the box pushes the far arm up: the tool (and the user's hand) is turned about -z
    EXPECT_LT(tau.z(), 0.0);
}

TEST_F(BoxFixture, TurningAPressedCapsuleGivesARestoringTorqueProportionalToTheAngle) {
    const double r = 0.003;
    double per_rad = 0.0;
    for (const double angle : {0.01, 0.02, 0.04}) {
        ToolProxy p(capsule(Vec3(-0.008, 0, 0), Vec3(0.008, 0, 0), r), settings);
        p.reset(Vec3(0, 0.01 + r + 0.002, 0), Quat::Identity());
        const Vec3 u(0.0, 0.01 + r - 0.002, 0.0);
        Vec3 f, tau;
        settle(p, u, Quat::Identity(), 20, f, tau);
        const Quat turned = quat_exp(Vec3(0, 0, angle));  // the +x end down into the box
        settle(p, u, turned, 50, f, tau);
        EXPECT_LT(tau.z(), 0.0) << angle;  // back towards level
        EXPECT_NEAR(tau.x(), 0.0, 1e-12);
        EXPECT_NEAR(tau.y(), 0.0, 1e-12);
        if (per_rad == 0.0) per_rad = tau.z() / angle;
        EXPECT_NEAR(tau.z() / angle, per_rad, 1e-6 * std::abs(per_rad)) << angle;
    }
    EXPECT_NEAR(per_rad, -settings.k_t_Nm_per_rad, 1e-9);  // held level by the rigid box: k_t φ
}

TEST_F(BoxFixture, OneSphereAtTheGripMovesAsTheThreeDofProxy) {
    const double r = 0.002;
    ToolDesc sphere;
    sphere.parts.push_back({Vec3::Zero(), Vec3::Zero(), r});
    ToolProxy tool(sphere, settings);
    ProxySettings ps;
    ps.radius_m = r;
    ps.skin_m = settings.skin_m;
    Proxy proxy(ps);
    const Vec3 start(-0.005, 0.01 + r + 0.004, 0.002);
    tool.reset(start, Quat::Identity());
    proxy.reset(start);
    double worst = 0.0;
    for (int i = 0; i < 400; ++i) {  // down into the top face, sliding across it, up again
        const double t = i / 400.0;
        const Vec3 u(-0.005 + 0.01 * t, 0.01 + r + 0.004 - 0.012 * std::sin(M_PI * t), 0.002 - 0.004 * t);
        const Quat q = quat_exp(Vec3(0.3 * t, 0.1, -0.2 * t));  // turning the grip changes nothing
        tool.update(box.positions, box.triangles, bvh, u, q);
        proxy.update(box.positions, {}, box.triangles, bvh, u);
        worst = std::max(worst, (tool.position() - proxy.position()).norm());
        ASSERT_EQ(tool.in_contact(), proxy.in_contact()) << i;
    }
    EXPECT_LT(worst, 1e-12);
}

TEST(ToolProxyBunny, ASixteenSphereToolNeverEndsInsideTheSurface) {
    const TriMesh bunny = asset("bunny.obj", 0.1);
    Bvh bvh;
    bvh.build(bunny.positions, bunny.triangles);
    ToolDesc tool;
    std::mt19937 rng(11);
    for (int k = 0; k < 16; ++k) {  // a bent comb of spheres, 2-4 mm
        const double s = k / 15.0;
        tool.parts.push_back({Vec3(0.03 * s - 0.015, 0.004 * std::sin(6 * s), 0.002 * (k % 3)), Vec3::Zero(),
                              0.002 + 0.002 * (k % 3) / 2.0});
        tool.parts.back().b_m = tool.parts.back().a_m;
    }
    ToolProxySettings settings;
    ToolProxy p(tool, settings);
    const Vec3 start(0.0, 0.12, 0.0);
    p.reset(start, Quat::Identity());
    Vec3 u = start;
    Quat q = Quat::Identity();
    std::normal_distribution<double> n(0.0, 1.0);
    int contacts = 0;
    double worst = INFINITY;
    for (int i = 0; i < 3000; ++i) {
        // a wandering hand: drifts down into the bunny and about, turning (<= 1.5 mm, 0.05 rad a tick)
        const Vec3 drift = i < 1500 ? Vec3(0, -0.0001, 0) : Vec3(0, 0.00005, 0);
        u += drift + 0.0005 * Vec3(n(rng), n(rng), n(rng));
        u = u.cwiseMax(Vec3::Constant(-0.08)).cwiseMin(Vec3::Constant(0.12));
        q = (quat_exp(0.02 * random_unit(rng)) * q).normalized();
        p.update(bunny.positions, bunny.triangles, bvh, u, q);
        contacts += p.in_contact() ? 1 : 0;
        for (const ToolPart& part : tool.parts) {  // each sphere's clearance, by the BVH's own closest point
            const Vec3 c = p.position() + p.orientation() * part.a_m;
            const ClosestHit h = bvh.closest_point(bunny.positions, c, part.radius_m + 0.01);
            if (h.found) worst = std::min(worst, h.signed_distance - part.radius_m);
        }
        ASSERT_GE(worst, -settings.skin_m) << "tick " << i;
    }
    EXPECT_GT(contacts, 500);  // it was pressed into the bunny for much of the walk
    EXPECT_EQ(p.held_ticks(), 0);
}

// A capsule (16 mm, r 2 mm) wandering over the bunny: down at 0.1 mm a tick to 8 mm inside its
// back, then about in it (0.05 mm and `turn_rad` a tick), beside the same tool searching the
// full reach every tick (where the short one widened, the full one is put at its pose and the
// walk goes on from there).
struct CapsuleWalk {
    int compared = 0, same = 0, touching = 0;
    long widened = 0, full_widened = 0;
    int widened_same = 0;          ///< widened ticks that ended where the full search did
    double worst_lost_N = 0.0;     ///< push on rows that no merged contact carries
    double worst_energy = 0.0;     ///< relative, over the compared ticks
    double worst_clearance_m = INFINITY;
    int worst_tick = -1;
    // a third proxy told the (static) surface's version, so it keeps its searches between ticks,
    // against the short first search made afresh every tick
    int kept_compared = 0, kept_same = 0;
    long kept_searches = 0;
    double kept_worst_energy = 0.0;
    double kept_worst_clearance_m = INFINITY;
    int kept_worst_tick = -1;
};
CapsuleWalk walk_capsule_over_the_bunny(double turn_rad) {
    const TriMesh bunny = asset("bunny.obj", 0.1);
    Bvh bvh;
    bvh.build(bunny.positions, bunny.triangles);
    ToolDesc tool;
    tool.parts.push_back({Vec3(-0.008, 0, 0), Vec3(0.008, 0, 0), 0.002});
    ToolProxySettings full_settings;
    full_settings.first_reach_m = full_settings.reach_m;
    const ToolProxySettings settings;
    ToolProxy short_first(tool, settings), full(tool, full_settings), kept(tool, settings);
    const Vec3 start(0.0, 0.03, 0.0);  // 1.8 cm above the bunny's back (y = 0.012 there)
    short_first.reset(start, Quat::Identity());
    full.reset(start, Quat::Identity());
    kept.reset(start, Quat::Identity());
    constexpr long kSurfaceVersion = 7;  // the bunny never moves
    Vec3 u = start;
    Quat q = Quat::Identity();
    std::mt19937 rng(5);
    std::normal_distribution<double> n(0.0, 1.0);
    // the coupling's energy at the proxy's pose (J): what the god-object minimises
    const auto energy = [&](const ToolProxy& t) {
        return 0.5 * settings.k_f_N_per_m * (t.position() - u).squaredNorm() +
               0.5 * settings.k_t_Nm_per_rad * quat_log_short(t.orientation() * q.conjugate()).squaredNorm();
    };
    std::vector<int> near(4096);
    // the capsule's signed clearance (m): the exact distance of its axis to each triangle within
    // 3 mm, less the radius; negative beyond the radius where its axis is inside the closed
    // bunny (by the winding number at the axis's middle: an axis partly inside crosses the
    // surface and is at distance 0)
    const auto clearance = [&](const ToolProxy& t) {
        const Vec3 a = t.position() + t.orientation() * tool.parts[0].a_m, b = t.position() + t.orientation() * tool.parts[0].b_m;
        const std::size_t k = bvh.overlap_box(bunny.positions, a.cwiseMin(b) - Vec3::Constant(0.003),
                                              a.cwiseMax(b) + Vec3::Constant(0.003), std::span<int>(near));
        EXPECT_LE(k, near.size());
        double d2 = 0.003 * 0.003;
        for (std::size_t c = 0; c < std::min(k, near.size()); ++c) {
            const auto& tri = bunny.triangles[static_cast<std::size_t>(near[c])];
            d2 = std::min(d2, closest_segment_triangle(a, b, bunny.positions[tri[0]], bunny.positions[tri[1]], bunny.positions[tri[2]]).distance_sq);
        }
        bool ambiguous = false;
        const bool in = bvh.winding(bunny.positions, 0.5 * (a + b), &ambiguous) != 0 && !ambiguous;
        return (in ? -std::sqrt(d2) : std::sqrt(d2)) - tool.parts[0].radius_m;
    };
    CapsuleWalk w;
    for (int i = 0; i < 4000; ++i) {
        u += (i < 260 ? Vec3(0, -1e-4, 0) : Vec3::Zero()) + 5e-5 * Vec3(n(rng), n(rng), n(rng));
        q = (quat_exp(turn_rad * random_unit(rng)) * q).normalized();
        const long widened = short_first.widened_ticks();
        short_first.update(bunny.positions, bunny.triangles, bvh, u, q);
        full.update(bunny.positions, bunny.triangles, bvh, u, q);
        const long kept_before = kept.kept_searches();
        kept.update(bunny.positions, bunny.triangles, bvh, u, q, kSurfaceVersion);
        if (const double c = clearance(kept); c < w.kept_worst_clearance_m) {
            w.kept_worst_clearance_m = c;
            w.kept_worst_tick = i;
        }
        if (kept.kept_searches() > kept_before) {
            ++w.kept_compared;
            const bool equal = (kept.position() - short_first.position()).norm() < 1e-12 &&
                               kept.orientation().angularDistance(short_first.orientation()) < 1e-12;
            w.kept_same += equal ? 1 : 0;
            w.kept_worst_energy = std::max(w.kept_worst_energy, std::abs(energy(kept) - energy(short_first)) / energy(short_first));
            if (!equal) kept.reset(short_first.position(), short_first.orientation());  // (and it searches again)
        }
        // every push a row carries reaches its pair's merged contact (the session sends only those)
        double rows = 0.0, pairs = 0.0, row_force = 0.0, pair_force = 0.0;
        for (int r = 0; r < short_first.num_contacts(); ++r) {
            rows += short_first.contact(r).share;
            row_force += short_first.contact(r).force_N;
        }
        for (int p = 0; p < short_first.num_pairs(); ++p) {
            pairs += short_first.merged(p).share;
            pair_force += short_first.merged(p).force_N;
        }
        w.worst_lost_N = std::max({w.worst_lost_N, std::abs(rows - pairs), std::abs(row_force - pair_force)});
        if (const double c = clearance(short_first); c < w.worst_clearance_m) {
            w.worst_clearance_m = c;
            w.worst_tick = i;
        }
        w.touching += short_first.in_contact() ? 1 : 0;
        if (short_first.widened_ticks() == widened) {
            ++w.compared;
            const bool equal = (short_first.position() - full.position()).norm() < 1e-12 &&
                               short_first.orientation().angularDistance(full.orientation()) < 1e-12;
            w.same += equal ? 1 : 0;
            w.worst_energy = std::max(w.worst_energy, std::abs(energy(short_first) - energy(full)) / energy(full));
        } else {
            const bool equal = (short_first.position() - full.position()).norm() < 1e-12 &&
                               short_first.orientation().angularDistance(full.orientation()) < 1e-12;
            w.widened_same += equal ? 1 : 0;
            full.reset(short_first.position(), short_first.orientation());
        }
    }
    w.widened = short_first.widened_ticks();
    w.full_widened = full.widened_ticks();
    w.kept_searches = kept.kept_searches();
    return w;
}

// The short first search (first_reach_m) is an economy, not an approximation: a row beyond the
// first reach cannot bind within its budget, so a tick that never searches farther solves the
// same problems as the full search. The two agree to round-off in almost every tick; where the
// contacts are redundant (the capsule across several faces of a curved patch) the active set
// may pick other multipliers, so other rows are held and the tick's iterations end at another
// pose of the same coupling energy.
TEST(ToolProxyBunny, TheShortFirstSearchTakesTheFullSearchsSteps) {
    const CapsuleWalk w = walk_capsule_over_the_bunny(0.005);
    EXPECT_GT(w.compared, 3900);
    EXPECT_GT(w.touching, 3500);     // pressed into the bunny for most of the walk
    EXPECT_GT(w.widened, 0);         // the fall onto it widens (0.1 mm a tick, 0.2 mm reached)
    EXPECT_EQ(w.full_widened, 0);
    EXPECT_GT(w.same, 0.95 * w.compared);  // to round-off (1e-12 m and rad)
    EXPECT_LT(w.worst_energy, 1e-3);
    EXPECT_LT(w.worst_lost_N, 1e-12);
    EXPECT_GE(w.worst_clearance_m, -ToolProxySettings{}.skin_m) << "tick " << w.worst_tick;
    // most widen at their first step, where the search is the full one from the same pose
    EXPECT_GE(w.widened_same, 0.8 * static_cast<double>(w.widened));
}

// On a surface that has not moved (its version unchanged), a tick that starts from the last
// tick's search is the same economy: every pair it left out was beyond a budget the tool has
// not used up. So it takes the fresh search's steps, to round-off, in almost every tick.
TEST(ToolProxyBunny, ASearchKeptOnAStandingSurfaceTakesTheFreshSearchsSteps) {
    const CapsuleWalk w = walk_capsule_over_the_bunny(0.005);
    EXPECT_GT(w.kept_searches, 1500);  // half the walk's ticks (0.05 mm and 0.04 mm of turn a tick, a 0.25 mm reach)
    EXPECT_GT(w.kept_same, 0.95 * w.kept_compared);  // to round-off (1e-12 m and rad)
    EXPECT_LT(w.kept_worst_energy, 1e-3);
    EXPECT_GE(w.kept_worst_clearance_m, -ToolProxySettings{}.skin_m) << "tick " << w.kept_worst_tick;
}

// Turned fast (0.02 rad a tick) across the bunny's creases, no point of the capsule's axis ends
// inside it beyond the skin: the rows at both of the axis's ends see an end turned onto a face
// beyond an edge the closest point lies across (with the farther end's row alone it ended
// 113 um inside).
TEST(ToolProxyBunny, ACapsuleTurnedFastAcrossCreasesNeverEndsInsideTheSurface) {
    const CapsuleWalk w = walk_capsule_over_the_bunny(0.02);
    EXPECT_GT(w.touching, 3500);
    EXPECT_LT(w.worst_lost_N, 1e-12);
    EXPECT_GE(w.worst_clearance_m, -ToolProxySettings{}.skin_m) << "tick " << w.worst_tick;
    EXPECT_GE(w.kept_worst_clearance_m, -ToolProxySettings{}.skin_m) << "tick " << w.kept_worst_tick;
}

// A new version of the surface is searched afresh: a ledge 0.2 mm high, out of the search's
// reach when the tool came to rest beside it, is slid under the resting sphere. Told the new
// version, the tool stands on the ledge after one tick; a search kept across the change would
// not know the ledge's triangles and leave the sphere 0.2 mm into it.
TEST(ToolProxySearch, ANewSurfaceVersionIsSearchedAfresh) {
    const double r = 0.001, ledge = 2e-4;
    // the floor y = 0 (x, z in [-1, 1] cm), and the ledge's square 5 mm to the side
    std::vector<Vec3> positions = {{-0.01, 0, -0.01}, {0.01, 0, -0.01}, {0.01, 0, 0.01}, {-0.01, 0, 0.01},
                                   {0.004, ledge, -0.002}, {0.008, ledge, -0.002}, {0.008, ledge, 0.002}, {0.004, ledge, 0.002}};
    const std::vector<std::array<int, 3>> triangles = {{0, 2, 1}, {0, 3, 2}, {4, 6, 5}, {4, 7, 6}};  // normals +y
    Bvh bvh;
    bvh.build(positions, triangles);
    ToolDesc tool;
    tool.parts.push_back({Vec3::Zero(), Vec3::Zero(), r});
    const ToolProxySettings settings;
    ToolProxy p(tool, settings);
    p.reset(Vec3(0, r + settings.skin_m, 0), Quat::Identity());
    const Vec3 device(0, r - 5e-4, 0);  // pressing 0.5 mm into the floor
    for (int i = 0; i < 5; ++i) p.update(positions, triangles, bvh, device, Quat::Identity(), 1);
    ASSERT_NEAR(p.position().y(), r + settings.skin_m, 1e-12);
    ASSERT_GT(p.kept_searches(), 0);  // it rested on its first search
    for (int v = 4; v < 8; ++v) positions[static_cast<std::size_t>(v)].x() -= 0.006;  // the ledge under the sphere
    bvh.refit(positions);
    p.update(positions, triangles, bvh, device, Quat::Identity(), 2);
    EXPECT_NEAR(p.position().y(), ledge + r + settings.skin_m, 1e-9);
    EXPECT_TRUE(p.in_contact());
}

// A step held back that is no longer than first_reach_m widens the search to twice that reach,
// not to all of reach_m: on a floor of 1 mm cells, a sphere slid 0.1 mm on a fresh search and
// then 0.2 mm on the kept one (0.15 mm of budget left) gathers the triangles within 0.5 mm,
// where the full 2 mm would have met more than the 48 kept, and ends where the device puts it.
TEST(ToolProxySearch, AShortStepHeldBackWidensTheSearchToTwiceTheFirstReach) {
    const ToolProxySettings settings;
    const double r = 0.001, cell = 1e-3;
    const int n = 12;  // cells a side: x, z in [-6, 6] mm
    std::vector<Vec3> positions;
    std::vector<std::array<int, 3>> triangles;
    for (int i = 0; i <= n; ++i)
        for (int k = 0; k <= n; ++k) positions.push_back(Vec3(cell * (i - n / 2), 0.0, cell * (k - n / 2)));
    for (int i = 0; i < n; ++i)
        for (int k = 0; k < n; ++k) {
            const int a = i * (n + 1) + k, b = a + n + 1;
            triangles.push_back({a, a + 1, b + 1});  // normals +y
            triangles.push_back({a, b + 1, b});
        }
    Bvh bvh;
    bvh.build(positions, triangles);
    ToolDesc tool;
    tool.parts.push_back({Vec3::Zero(), Vec3::Zero(), r});
    ToolProxy p(tool, settings);
    const double rest_y = r + settings.skin_m;
    p.reset(Vec3(0, rest_y, 0), Quat::Identity());
    p.update(positions, triangles, bvh, Vec3(1e-4, r - 2e-4, 0), Quat::Identity(), 1);  // 0.1 mm, fresh
    ASSERT_NEAR(p.position().x(), 1e-4, 1e-12);
    ASSERT_EQ(p.widened_ticks(), 0);
    p.update(positions, triangles, bvh, Vec3(3e-4, r - 2e-4, 0), Quat::Identity(), 1);  // 0.2 mm, kept
    EXPECT_EQ(p.kept_searches(), 1);
    EXPECT_EQ(p.widened_ticks(), 1);
    EXPECT_GT(p.num_pairs(), 8);
    EXPECT_LT(p.num_pairs(), kMaxToolContacts);  // the full reach: more than kMaxToolContacts
    EXPECT_NEAR(p.position().x(), 3e-4, 1e-12);
    EXPECT_NEAR(p.position().y(), rest_y, 1e-12);
}

// A kept search holds only what is left of its budget: a sphere slid along a floor at 0.1 mm a
// tick towards a wall 0.4 mm away (0.15 mm beyond the first search's 0.25 mm reach) searches
// again once that budget is spent (less than half of the reach left, or a step held back),
// finds the wall and stops at it. A kept search that counted a fresh budget every tick would
// never search again and slide through the wall.
TEST(ToolProxySearch, AKeptSearchCarriesWhatIsLeftOfItsBudget) {
    const ToolProxySettings settings;
    const double r = 0.001, h = 0.004, a = 0.004;
    const double wall = r + settings.skin_m + 4e-4;  // x of the wall, facing -x
    const std::vector<Vec3> positions = {{-0.01, 0, -0.01}, {0.01, 0, -0.01}, {0.01, 0, 0.01}, {-0.01, 0, 0.01},
                                         {wall, 0, -a},     {wall, 0, a},     {wall, h, a},    {wall, h, -a}};
    const std::vector<std::array<int, 3>> triangles = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}};  // +y, -x
    Bvh bvh;
    bvh.build(positions, triangles);
    ToolDesc tool;
    tool.parts.push_back({Vec3::Zero(), Vec3::Zero(), r});
    ToolProxy p(tool, settings);
    p.reset(Vec3(0, r + settings.skin_m, 0), Quat::Identity());
    for (int i = 1; i <= 30; ++i)  // the device 0.2 mm into the floor, 0.1 mm further each tick
        p.update(positions, triangles, bvh, Vec3(1e-4 * i, r - 2e-4, 0), Quat::Identity(), 1);
    EXPECT_GT(p.kept_searches(), 0);
    EXPECT_LE(p.position().x(), wall - r - settings.skin_m + 1e-9);
    EXPECT_GT(p.position().x(), wall - r - settings.skin_m - 1e-6);  // it slid up to the wall
}

}  // namespace
}  // namespace oph::haptics

#include "haptics/tool/tool_clearance.hpp"

namespace oph::haptics {
namespace {

// A 2 cm cube, its 12 triangles turned to face outwards.
struct Cube {
    std::vector<Vec3> v;
    std::vector<std::array<int, 3>> t;
    Bvh bvh;
};
Cube cube() {
    Cube c;
    for (int k = 0; k < 8; ++k) c.v.push_back(0.02 * Vec3(k & 1, (k >> 1) & 1, (k >> 2) & 1));
    const int faces[6][4] = {{0, 1, 3, 2}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 3, 7, 5}};
    const Vec3 mid = Vec3::Constant(0.01);
    for (const auto& f : faces)
        for (const std::array<int, 3> tri : {std::array<int, 3>{f[0], f[1], f[2]}, std::array<int, 3>{f[0], f[2], f[3]}}) {
            const Vec3 n = (c.v[tri[1]] - c.v[tri[0]]).cross(c.v[tri[2]] - c.v[tri[0]]);
            const Vec3 centre = (c.v[tri[0]] + c.v[tri[1]] + c.v[tri[2]]) / 3.0;
            c.t.push_back(n.dot(centre - mid) > 0.0 ? tri : std::array<int, 3>{tri[0], tri[2], tri[1]});
        }
    c.bvh.build(c.v, c.t);
    return c;
}

// The release's test: clear only when every part is farther than radius + margin from the
// surface and outside it, to the margin exactly (the capsule's axis 1 mm above the top face,
// radius 0.5 mm: clear with a margin below 0.5 mm, not above), whichever way it is turned.
TEST(ToolClearance, ClearOnlyOutsideAndBeyondTheRadiusAndMargin) {
    const Cube c = cube();
    std::array<int, 64> scratch{};
    ToolDesc stylus;
    stylus.parts.push_back({Vec3(-0.005, 0.0, 0.0), Vec3(0.005, 0.0, 0.0), 0.0005});
    const auto clear = [&](const Vec3& grip, const Quat& q, double margin) {
        return tool_clear_of_surface(stylus, grip, q, margin, c.v, c.t, c.bvh, scratch);
    };
    const Vec3 above(0.01, 0.021, 0.01);  // 1 mm over the top face's middle
    EXPECT_TRUE(clear(above, Quat::Identity(), 0.00049));
    EXPECT_FALSE(clear(above, Quat::Identity(), 0.00051));
    const Quat upright(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ()));  // its lower end 4 mm into the cube
    EXPECT_FALSE(clear(above, upright, 0.0));
    EXPECT_TRUE(clear(above + Vec3(0.0, 0.0055, 0.0), upright, 0.0));
    EXPECT_FALSE(clear(Vec3::Constant(0.01), Quat::Identity(), 0.0)) << "wholly inside: clear of the faces, not outside";
    EXPECT_TRUE(clear(Vec3(0.01, -0.01, 0.01), Quat::Identity(), 0.001)) << "below the cube";
    // along the top front edge (z), 1 mm out from it on the diagonal: the grown boxes overlap the
    // top and the side faces' triangles, so the exact distance (1 mm from the edge) decides
    ToolDesc along_z;
    along_z.parts.push_back({Vec3(0.0, 0.0, -0.005), Vec3(0.0, 0.0, 0.005), 0.0005});
    const Vec3 off_edge = Vec3(0.02, 0.02, 0.01) + 0.001 * Vec3(1.0, 1.0, 0.0).normalized();
    const auto clear_z = [&](double margin, std::span<int> s) {
        return tool_clear_of_surface(along_z, off_edge, Quat::Identity(), margin, c.v, c.t, c.bvh, s);
    };
    EXPECT_TRUE(clear_z(0.00049, scratch)) << "1 mm from the edge > 0.5 + 0.49 mm";
    EXPECT_FALSE(clear_z(0.00051, scratch));
    std::array<int, 1> tiny{};
    EXPECT_FALSE(clear_z(0.00049, tiny)) << "more candidates than the scratch holds: not proved clear";
}

}  // namespace
}  // namespace oph::haptics
