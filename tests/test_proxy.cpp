// The god-object proxy against analytic surfaces: a plane, a concave edge and corner, a
// convex edge and vertex, a moving floor, force shading, the friction cone, teleports and
// the Stanford bunny.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "engine/mesh.hpp"
#include "haptics/proxy/bvh.hpp"
#include "haptics/proxy/proxy.hpp"

namespace oph::haptics {
namespace {

constexpr double kR = 0.001;   // proxy radius (m)
constexpr double kSkin = 1e-5; // default skin (m)
constexpr double kRest = kR + kSkin;

// A surface with its tree, rebuilt or refitted by the tests.
struct Scene {
    TriMesh mesh;
    Bvh bvh;
    void add_quad(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {  // CCW from outside
        const int o = static_cast<int>(mesh.positions.size());
        mesh.positions.insert(mesh.positions.end(), {a, b, c, d});
        mesh.triangles.push_back({o, o + 1, o + 2});
        mesh.triangles.push_back({o, o + 2, o + 3});
    }
    void build() {
        compute_vertex_normals(mesh);
        bvh.build(mesh.positions, mesh.triangles);
    }
    void tick(Proxy& p, const Vec3& u) const { p.update(mesh.positions, mesh.normals, mesh.triangles, bvh, u); }
    double penetration(const Proxy& p) const { return p.penetration(mesh.positions, bvh); }
};

// Floor z = 0 over x, y in [-h, h].
Scene floor_patch(double h = 0.05) {
    Scene s;
    s.add_quad(Vec3(-h, -h, 0), Vec3(h, -h, 0), Vec3(h, h, 0), Vec3(-h, h, 0));
    s.build();
    return s;
}

Scene box_asset() {  // 2 cm cube centred at the origin, 192 triangles
    Scene s;
    s.mesh = load_mesh(std::string(OPH_ASSET_DIR) + "/meshes/box.obj");
    s.build();
    return s;
}

Scene bunny(const char* file) {
    Scene s;
    s.mesh = load_mesh(std::string(OPH_ASSET_DIR) + "/meshes/" + file);
    const Aabb b = bounds(s.mesh.positions);
    const double k = 0.08 / b.size().y();  // 8 cm tall, feet at y = 0
    transform_mesh(s.mesh, k, Vec3(-k * b.center().x(), -k * b.lo.y(), -k * b.center().z()));
    s.build();
    return s;
}

void expect_vec(const Vec3& got, const Vec3& want, double tol) {
    EXPECT_NEAR((got - want).norm(), 0.0, tol) << "got (" << got.transpose() << "), want (" << want.transpose() << ")";
}

TEST(ProxySettings, Validation) {
    EXPECT_EQ(proxy_settings_problem({}), "");
    ProxySettings s;
    s.radius_m = -1;
    EXPECT_EQ(proxy_settings_problem(s), "radius_m = -1: expected a finite value > 0 (m)");
    s = {};
    s.skin_m = 0.002;
    EXPECT_EQ(proxy_settings_problem(s), "skin_m = 0.002: expected a finite value > 0 and < radius_m (m)");
    s = {};
    s.friction_static = 0.2;
    s.friction_dynamic = 0.3;
    EXPECT_EQ(proxy_settings_problem(s), "friction_dynamic = 0.3: expected a finite value >= 0 and <= friction_static");
    s = {};
    s.max_iterations = 0;
    EXPECT_EQ(proxy_settings_problem(s), "max_iterations = 0: expected an integer in 1..64");
}

TEST(ProxyPlane, PushedIntoFlatPatchRestsAtRadiusPlusSkinOverTheDevice) {
    const Scene s = floor_patch();
    Proxy p;
    p.reset(Vec3(0.001, 0.002, 0.01));
    s.tick(p, Vec3(0.001, 0.002, 0.01));
    EXPECT_FALSE(p.in_contact());
    // device 5 mm below and 3 mm sideways in one tick: sweep, then slide on the plane
    const Vec3 u(0.004, -0.003, -0.005);
    s.tick(p, u);
    ASSERT_TRUE(p.in_contact());
    EXPECT_EQ(p.num_constraints(), 1);
    expect_vec(p.position(), Vec3(u.x(), u.y(), kRest), 1e-15);  // the projection of u
    expect_vec(p.primary_contact().normal, Vec3::UnitZ(), 1e-15);
    EXPECT_NEAR(p.primary_contact().depth_m, kRest - u.z(), 1e-15);
    EXPECT_NEAR(s.penetration(p), kSkin, 1e-15);
    // further ticks hold it there; pulling the device out frees it at the device
    for (int i = 0; i < 3; ++i) s.tick(p, u);
    expect_vec(p.position(), Vec3(u.x(), u.y(), kRest), 1e-15);
    s.tick(p, Vec3(0.004, -0.003, 0.003));
    EXPECT_FALSE(p.in_contact());
    expect_vec(p.position(), Vec3(0.004, -0.003, 0.003), 1e-15);
}

TEST(ProxyPlane, DeviceAtTheProxyGivesNoNaN) {
    const Scene s = floor_patch();
    ProxySettings set;
    set.friction_static = 0.5;
    set.friction_dynamic = 0.3;
    Proxy p(set);
    p.reset(Vec3(0, 0, kRest));
    s.tick(p, Vec3(0, 0, kRest));  // d = 0, resting on the surface
    EXPECT_TRUE(p.position().allFinite());
    expect_vec(p.position(), Vec3(0, 0, kRest), 0.0);
    s.tick(p, Vec3(0, 0, -0.002));
    s.tick(p, p.position());  // d = 0 while in contact, friction on
    EXPECT_TRUE(p.position().allFinite());
    expect_vec(p.position(), Vec3(0, 0, kRest), 1e-15);
    s.tick(p, Vec3(NAN, 0, 0));  // a lost reading: stays
    expect_vec(p.position(), Vec3(0, 0, kRest), 1e-15);
}

TEST(ProxyConcave, NinetyDegreeEdgeEndsOnTheEdgeLine) {
    Scene s;  // floor z = 0 (x >= 0) and wall x = 0 (z >= 0): the air is x > 0, z > 0
    const double L = 0.05;
    s.add_quad(Vec3(0, -L, 0), Vec3(L, -L, 0), Vec3(L, L, 0), Vec3(0, L, 0));
    s.add_quad(Vec3(0, -L, 0), Vec3(0, L, 0), Vec3(0, L, L), Vec3(0, -L, L));
    s.build();
    Proxy p;
    p.reset(Vec3(0.01, 0.003, 0.01));
    const Vec3 u(-0.004, 0.007, -0.006);
    s.tick(p, u);
    EXPECT_EQ(p.num_constraints(), 2);
    expect_vec(p.position(), Vec3(kRest, u.y(), kRest), 1e-14);
    EXPECT_NEAR(s.penetration(p), kSkin, 1e-14);
}

TEST(ProxyConcave, CornerOfThreePlanesEndsAtTheCornerPoint) {
    Scene s;  // floor z = 0, walls x = 0 and y = 0: the air is the positive octant
    const double L = 0.05;
    s.add_quad(Vec3(0, 0, 0), Vec3(L, 0, 0), Vec3(L, L, 0), Vec3(0, L, 0));
    s.add_quad(Vec3(0, 0, 0), Vec3(0, L, 0), Vec3(0, L, L), Vec3(0, 0, L));
    s.add_quad(Vec3(0, 0, 0), Vec3(0, 0, L), Vec3(L, 0, L), Vec3(L, 0, 0));
    s.build();
    Proxy p;
    p.reset(Vec3(0.02, 0.015, 0.01));
    // with the default bound of 4 iterations a tick, the three planes are picked up over
    // two ticks of a held device (one sweep per new plane)
    s.tick(p, Vec3(-0.004, -0.003, -0.006));
    s.tick(p, Vec3(-0.004, -0.003, -0.006));
    EXPECT_EQ(p.num_constraints(), 3);
    expect_vec(p.position(), Vec3(kRest, kRest, kRest), 1e-14);
    // the goal moves out of one wall: that constraint is dropped
    s.tick(p, Vec3(0.01, -0.003, -0.006));
    s.tick(p, Vec3(0.01, -0.003, -0.006));
    EXPECT_EQ(p.num_constraints(), 2);
    expect_vec(p.position(), Vec3(0.01, kRest, kRest), 1e-14);
}

TEST(ProxyConvex, SlidesOffAnEdgeOntoTheSideFace) {
    const Scene s = box_asset();
    Proxy p;
    p.reset(Vec3(0.006, 0.001, 0.015));
    s.tick(p, Vec3(0.006, 0.001, 0.0));  // onto the top face
    expect_vec(p.position(), Vec3(0.006, 0.001, 0.01 + kRest), 1e-15);
    // the device goes round the edge and just inside the side face x = 0.01
    const Vec3 u(0.0103, 0.001, 0.004);
    for (int i = 0; i < 10; ++i) {
        s.tick(p, u);
        EXPECT_GE(s.penetration(p), -kSkin);
    }
    ASSERT_TRUE(p.in_contact());
    expect_vec(p.position(), Vec3(0.01 + kRest, 0.001, 0.004), 1e-12);
    expect_vec(p.primary_contact().normal, Vec3::UnitX(), 1e-12);
    // beyond the rounded edge: free, at the device
    s.tick(p, Vec3(0.02, 0.001, 0.004));
    EXPECT_FALSE(p.in_contact());
    expect_vec(p.position(), Vec3(0.02, 0.001, 0.004), 1e-15);
}

TEST(ProxyConvex, WrapsRoundAnEdgeAndAVertexAtRadiusPlusSkin) {
    const Scene s = box_asset();
    Proxy p;
    // the device just outside the vertical edge x = y = 0.01 (0.57 mm from it)
    p.reset(Vec3(0.005, 0.005, 0.015));
    s.tick(p, Vec3(0.005, 0.005, 0.0));
    const Vec3 ue(0.0104, 0.0104, 0.002);
    for (int i = 0; i < 20; ++i) s.tick(p, ue);
    ASSERT_TRUE(p.in_contact());
    const Vec3 edge_pt(0.01, 0.01, 0.002);
    const Vec3 want_e = edge_pt + kRest * Vec3(1, 1, 0).normalized();
    expect_vec(p.position(), want_e, 2e-6);  // the closest point outside the rounded edge
    EXPECT_NEAR((p.position() - edge_pt).norm(), kRest, kSkin);
    EXPECT_GE(s.penetration(p), 0.0);
    // and the corner
    const Vec3 corner(0.01, 0.01, 0.01);
    const Vec3 uv = corner + 0.0004 * Vec3(1, 2, 3).normalized();
    for (int i = 0; i < 30; ++i) s.tick(p, uv);
    ASSERT_TRUE(p.in_contact());
    expect_vec(p.position(), corner + kRest * Vec3(1, 2, 3).normalized(), 2e-6);
    EXPECT_NEAR((p.position() - corner).norm(), kRest, kSkin);
    EXPECT_GE(s.penetration(p), 0.0);
}

// A convex crease: the floor z = 0 over x <= 0 and, past the edge x = 0, a face sloping down
// by `angle` (its normal (sin angle, 0, cos angle)).
constexpr double kCrease = 0.15;  // rad
Scene crease(double angle = kCrease, double h = 0.02) {
    Scene s;
    const double drop = h * std::tan(angle);
    s.add_quad(Vec3(-h, -h, 0), Vec3(0, -h, 0), Vec3(0, h, 0), Vec3(-h, h, 0));
    s.add_quad(Vec3(0, -h, 0), Vec3(h, -h, -drop), Vec3(h, h, -drop), Vec3(0, h, 0));
    s.build();
    return s;
}
Vec3 slope_normal(double angle) { return Vec3(std::sin(angle), 0.0, std::cos(angle)); }

// The device slides slowly (10 um a tick) across a crease 1.4 mm below the floor: once it is
// past the edge, the god-object's answer is the device pushed out along the slope's normal to
// r + skin in front of it (its foot is on the slope). The proxy is there at every tick from
// the one that crosses the edge, and never below its skin; after the crossing, in one move
// and a check. Returns how many ticks were checked.
int slide_deep_over_a_crease(double angle) {
    const Scene s = crease(angle);
    Proxy p;
    p.reset(Vec3(-0.0003, 0.0, 0.005));
    s.tick(p, Vec3(-0.0003, 0.0, -0.0014));
    expect_vec(p.position(), Vec3(-0.0003, 0.0, kRest), 1e-15);
    int checked = 0;
    for (int i = 0; i <= 70; ++i) {
        const Vec3 u(1e-5 * (i - 30), 0.0, -0.0014);
        s.tick(p, u);
        EXPECT_GE(s.penetration(p), -kSkin) << "tick " << i;
        if (i < 30) continue;  // under the floor (checked by the tests above); then under the edge
        if (u.x() > 1.5e-5) {
            EXPECT_LE(p.last_iterations(), 2) << "tick " << i;
        }
        const Vec3 n = slope_normal(angle);
        expect_vec(p.position(), u + (kRest - n.dot(u)) * n, 1e-12);
        ++checked;
    }
    return checked;
}

TEST(ProxyConvex, SlidingDeepOverACreaseIsOnTheNextFaceAtEveryTick) {
    EXPECT_EQ(slide_deep_over_a_crease(kCrease), 41);
}

// Creases of 0.5 and 1 rad: the straight way from the edge to the slope would cut the
// edge's cylinder (the sweep would stop it at the edge), so the sphere rolls round in chords.
TEST(ProxyConvex, SlidingDeepOverASharpCreaseIsOnTheNextFaceAtEveryTick) {
    EXPECT_EQ(slide_deep_over_a_crease(0.5), 41);
    EXPECT_EQ(slide_deep_over_a_crease(1.0), 41);
}

// Onto the floor, slid to the crease's edge, then held just outside it in the middle of the
// wedge: the proxy rests on the edge, at r + skin from it.
void put_on_the_edge(const Scene& s, double angle, Proxy& p) {
    p.reset(Vec3(-0.0005, 0.0, 0.005));
    s.tick(p, Vec3(-0.0005, 0.0, 0.0005));
    s.tick(p, Vec3(-1e-5, 0.0, 0.5 * kRest));
    for (int i = 0; i < 3; ++i) s.tick(p, 0.5 * kRest * slope_normal(0.5 * angle));
}

// One iteration a tick: at the edge, a device over the floor within r + skin of the edge (and
// above the floor by less) is answered on the floor's plane, not on the edge's cylinder: the
// cylinder's point nearest it lies over the floor, inside the floor's r + skin.
TEST(ProxyConvex, ATargetOverAFaceNearItsEdgeIsAnsweredOnTheFaceNotTheCylinder) {
    const Scene s = crease();
    ProxySettings one;
    one.max_iterations = 1;
    Proxy p(one);
    put_on_the_edge(s, kCrease, p);
    ASSERT_TRUE(p.in_contact());
    ASSERT_EQ(p.primary_contact().feature, TriFeature::Edge);
    const Vec3 u(-0.5 * kR, 0.0, 0.1 * kR);
    s.tick(p, u);
    EXPECT_GE(s.penetration(p), -kSkin);
    expect_vec(p.position(), Vec3(u.x(), 0.0, kRest), 1e-12);
}

// From the edge, a device far down the slope (2 mm along it, 1.4 mm under it) is reached in
// one move: round the edge onto the slope's plane, then straight along it.
TEST(ProxyConvex, FromTheEdgeADeviceFarDownTheSlopeIsReachedInOneMove) {
    for (const double angle : {0.12, 0.17, 0.5}) {
        const Scene s = crease(angle);
        ProxySettings two;
        two.max_iterations = 2;  // the move, and the check that it is done
        Proxy p(two);
        put_on_the_edge(s, angle, p);
        ASSERT_TRUE(p.in_contact());
        ASSERT_EQ(p.primary_contact().feature, TriFeature::Edge);
        const Vec3 n = slope_normal(angle);
        const Vec3 along(std::cos(angle), 0.0, -std::sin(angle));
        const Vec3 u = 0.002 * along - 0.0014 * n;
        s.tick(p, u);
        EXPECT_GE(s.penetration(p), -kSkin) << angle;
        expect_vec(p.position(), u + (kRest - n.dot(u)) * n, 1e-12);
    }
}

// The device just outside the crease, inside the cylinder of radius r + skin round its edge,
// in the wedge between the faces' normals: the answer is the device pushed radially out from
// the edge to r + skin, found in the tick (the tangent planes halve the error an iteration).
TEST(ProxyConvex, ADeviceOverTheCreasesEdgeIsPushedRadiallyOutInOneTick) {
    const Scene s = crease();
    Proxy p;
    p.reset(Vec3(-0.0005, 0.0, 0.005));
    s.tick(p, Vec3(-0.0005, 0.0, 0.0005));
    for (int i = 0; i <= 30; ++i) {
        const double theta = kCrease * (0.1 + 0.8 * i / 30.0);
        const Vec3 dir(std::sin(theta), 0.0, std::cos(theta));
        // sliding onto the edge from over the floor first
        const Vec3 u = i == 0 ? Vec3(-1e-5, 0.0, 0.5 * kRest) : Vec3(0.5 * kRest * dir);
        s.tick(p, u);
        ASSERT_GE(s.penetration(p), -kSkin) << "tick " << i;
        if (i == 0) continue;
        expect_vec(p.position(), kRest * dir, 1e-12);  // (r + skin) from the edge x = z = 0
    }
}

TEST(ProxyMoving, RidesATranslatedFloorByExactlyTheTranslation) {
    Scene s = floor_patch();
    ProxySettings set;
    set.friction_static = 1.0;  // sticks, so the barycentric contact alone moves it
    set.friction_dynamic = 1.0;
    Proxy p(set);
    p.reset(Vec3(0.001, 0.002, 0.01));
    const Vec3 u(0.001, 0.002, -0.005);
    s.tick(p, u);
    const Vec3 before = p.position();
    const Vec3 bary = p.primary_contact().barycentric;
    const int tri = p.primary_contact().triangle;
    expect_vec(before, Vec3(0.001, 0.002, kRest), 1e-15);
    const Vec3 delta(0.0021, -0.0013, 0.0007);
    for (Vec3& v : s.mesh.positions) v += delta;
    s.bvh.refit(s.mesh.positions);
    s.tick(p, u);  // device held still
    ASSERT_TRUE(p.in_contact());
    expect_vec(p.position(), before + delta, 1e-15);
    EXPECT_EQ(p.primary_contact().triangle, tri);
    expect_vec(p.primary_contact().barycentric, bary, 1e-12);
    // a tilted, shifted floor: rides on its contact point along the new normal
    const Vec3 pivot = s.mesh.positions[0];
    const Mat3 rot = Eigen::AngleAxisd(0.05, Vec3::UnitY()).toRotationMatrix();
    for (Vec3& v : s.mesh.positions) v = pivot + rot * (v - pivot);
    s.bvh.refit(s.mesh.positions);
    const Vec3 q = pivot + rot * (before + delta - Vec3(0, 0, kRest) - pivot);
    s.tick(p, u);
    expect_vec(p.position(), q + kRest * (rot * Vec3::UnitZ()), 1e-12);
    // frictionless, the floor moved straight up: still exactly the translation
    Scene f = floor_patch();
    Proxy g;
    g.reset(Vec3(0, 0, 0.01));
    f.tick(g, u);
    for (Vec3& v : f.mesh.positions) v.z() += 0.0013;
    f.bvh.refit(f.mesh.positions);
    f.tick(g, u);
    expect_vec(g.position(), Vec3(u.x(), u.y(), kRest + 0.0013), 1e-15);
}

TEST(ProxyShading, NormalIsTheNormalisedBarycentricBlendOfVertexNormals) {
    Scene s = floor_patch(0.01);
    // tilt the vertex normals differently at each corner
    s.mesh.normals = {Vec3(0.3, 0.1, 1).normalized(), Vec3(-0.2, 0.2, 1).normalized(),
                      Vec3(0.1, -0.3, 1).normalized(), Vec3(0.0, 0.25, 1).normalized()};
    ProxySettings set;
    set.force_shading = true;
    Proxy p(set);
    const Vec3 start(0.004, -0.002, kRest);  // in the triangle (0, 1, 2): x > y
    p.reset(start + Vec3(0, 0, 0.003));
    s.tick(p, Vec3(start.x(), start.y(), kRest + 0.001));  // free, above
    const auto blend = [&](const Vec3& at) {
        // barycentric of (x, y) in the triangle (-h,-h), (h,-h), (h,h), h = 0.01
        const double h = 0.01;
        const double b2 = (at.y() + h) / (2 * h), b1 = (at.x() + h) / (2 * h) - b2, b0 = 1 - b1 - b2;
        return Vec3(b0 * s.mesh.normals[0] + b1 * s.mesh.normals[1] + b2 * s.mesh.normals[2]).normalized();
    };
    // push straight down. The landing tick stops the sweep half a skin early, at l_hit, and
    // shades from there: sub-goal = u projected on the plane through l_hit normal to the blended
    // normal ns, then projected on the true face
    const Vec3 u(start.x(), start.y(), -0.002);
    s.tick(p, u);
    ASSERT_TRUE(p.in_contact());
    const Vec3 l_hit(start.x(), start.y(), kR + 0.5 * kSkin);
    Vec3 ns = blend(l_hit);
    Vec3 sub = u - (u - l_hit).dot(ns) * ns;
    const Vec3 p1(sub.x(), sub.y(), kRest);
    expect_vec(p.position(), p1, 1e-15);
    expect_vec(p.primary_contact().normal, blend(p1), 1e-15);
    EXPECT_NEAR(s.penetration(p), kSkin, 1e-15);
    EXPECT_GT((p1 - start).norm(), 1e-4);  // shading did move it
    // the next tick, from p1
    ns = blend(p1);
    sub = u - (u - p1).dot(ns) * ns;
    s.tick(p, u);
    const Vec3 p2(sub.x(), sub.y(), kRest);
    expect_vec(p.position(), p2, 1e-15);
    expect_vec(p.primary_contact().normal, blend(p2), 1e-15);
    // without shading the normal is the face's
    Proxy flat;
    flat.reset(start + Vec3(0, 0, 0.003));
    s.tick(flat, u);
    expect_vec(flat.primary_contact().normal, Vec3::UnitZ(), 1e-15);
    expect_vec(flat.position(), start, 1e-15);
}

TEST(ProxyFriction, SticksInsideTheConeAndSlidesWithDynamicFrictionOutside) {
    const Scene s = floor_patch();
    ProxySettings set;
    set.friction_static = 0.5;
    set.friction_dynamic = 0.3;
    Proxy p(set);
    p.reset(Vec3(0, 0, 0.01));
    s.tick(p, Vec3(0, 0, -0.004));
    const Vec3 rest(0, 0, kRest);
    expect_vec(p.position(), rest, 1e-15);
    const double depth = 0.004;  // the device below the proxy's plane
    // tangential offset 0.45 depth < 0.5 depth: stays exactly
    s.tick(p, rest + Vec3(0.45 * depth * 0.6, 0.45 * depth * 0.8, -depth));
    EXPECT_FALSE(p.sliding());
    expect_vec(p.position(), rest, 0.0);
    // 0.55 depth > 0.5 depth: slides, lagging mu_d * depth behind the device
    const Vec3 t(0.6, 0.8, 0);
    s.tick(p, rest + 0.55 * depth * t + Vec3(0, 0, -depth));
    EXPECT_TRUE(p.sliding());
    expect_vec(p.position(), rest + (0.55 - 0.3) * depth * t, 1e-15);
    // the device stops: the offset is now mu_d * depth, so it sticks again
    const Vec3 here = p.position();
    s.tick(p, rest + 0.55 * depth * t + Vec3(0, 0, -depth));
    EXPECT_FALSE(p.sliding());
    expect_vec(p.position(), here, 1e-15);  // carried by its barycentric contact: round-off only
}

// A proxy held by friction keeps its contact planes (and the depth from the frictionless
// solve with the real device target) while the device is below the surface: callers couple
// to the model only while in_contact().
TEST(ProxyFriction, KeepsItsContactWhileStickingAndWhileSliding) {
    // z = 0 as one quad, and as four quads meeting under the press point (a vertex contact)
    Scene quads;
    const double h = 0.05;
    quads.add_quad(Vec3(-h, -h, 0), Vec3(0, -h, 0), Vec3(0, 0, 0), Vec3(-h, 0, 0));
    quads.add_quad(Vec3(0, -h, 0), Vec3(h, -h, 0), Vec3(h, 0, 0), Vec3(0, 0, 0));
    quads.add_quad(Vec3(0, 0, 0), Vec3(h, 0, 0), Vec3(h, h, 0), Vec3(0, h, 0));
    quads.add_quad(Vec3(-h, 0, 0), Vec3(0, 0, 0), Vec3(0, h, 0), Vec3(-h, h, 0));
    quads.build();
    const Scene one = floor_patch();
    for (int variant = 0; variant < 4; ++variant) {
        const Scene& s = variant < 2 ? one : quads;
        const bool shade = variant % 2 == 1;
        SCOPED_TRACE(variant < 2 ? "one quad" : "four quads");
        SCOPED_TRACE(shade ? "force shading" : "no shading");
        ProxySettings set;
        set.friction_static = 0.3;
        set.friction_dynamic = 0.2;
        set.force_shading = shade;
        Proxy p(set);
        p.reset(Vec3(0, 0, 0.01));
        const Vec3 rest(0, 0, kRest);
        // pressed straight in, deeper every tick: sticks at the first touch point
        int sticking = 0;
        for (int i = 1; i <= 40; ++i) {
            const double depth = 1e-4 * i;
            s.tick(p, Vec3(0, 0, -depth));
            ASSERT_TRUE(p.in_contact()) << "tick " << i;
            ASSERT_GE(p.num_constraints(), 1) << "tick " << i;
            EXPECT_NEAR(p.primary_contact().depth_m, kRest + depth, 1e-12) << "tick " << i;
            EXPECT_NEAR(p.position().z(), kRest, 1e-12);
            if (!p.sliding()) ++sticking;
        }
        EXPECT_EQ(sticking, 40);
        expect_vec(p.position(), rest, 1e-12);
        // a small tangential offset inside the cone: still sticking, still in contact
        const double depth = 0.004;
        for (int i = 0; i < 5; ++i) {
            s.tick(p, rest + Vec3(0.2 * depth, 0, -depth));
            EXPECT_FALSE(p.sliding());
            ASSERT_TRUE(p.in_contact());
            ASSERT_GE(p.num_constraints(), 1);
            EXPECT_NEAR(p.primary_contact().depth_m, depth, 1e-12);
            expect_vec(p.position(), rest, 1e-12);
        }
        // dragged sideways below the surface: slides, lagging, and stays in contact
        bool slid = false;
        for (int i = 1; i <= 50; ++i) {
            const Vec3 u = rest + Vec3(0.2 * depth + 2e-4 * i, 0, -depth);
            s.tick(p, u);
            slid = slid || p.sliding();
            ASSERT_TRUE(p.in_contact()) << "slide tick " << i;
            ASSERT_GE(p.num_constraints(), 1) << "slide tick " << i;
            EXPECT_NEAR(p.primary_contact().depth_m, depth, 1e-9) << "slide tick " << i;
            EXPECT_NEAR(p.position().z(), kRest, 1e-12);
            EXPECT_LE(p.position().x(), u.x() + 1e-12);
        }
        EXPECT_TRUE(slid);
        EXPECT_TRUE(p.sliding());
        EXPECT_GT(p.position().x(), 0.2 * depth);
        // the device leaves the surface: contact is lost
        s.tick(p, p.position() + Vec3(0, 0, 0.005));
        EXPECT_FALSE(p.in_contact());
        EXPECT_EQ(p.num_constraints(), 0);
    }
}

TEST(ProxyTeleport, DeviceTenCentimetresInsideLeavesProxyOnTheSurface) {
    const Scene s = box_asset();
    Proxy p;
    p.reset(Vec3(0.002, 0.003, 0.02));
    // 10 cm down in one tick: through the 2 cm cube and out below it
    s.tick(p, Vec3(0.002, 0.003, -0.08));
    ASSERT_TRUE(p.in_contact());
    expect_vec(p.position(), Vec3(0.002, 0.003, 0.01 + kRest), 1e-15);
    EXPECT_NEAR(s.penetration(p), kSkin, 1e-15);
    // back inside, then 10 cm sideways to beside the cube: it goes over the edge and round
    // to the device, never through the cube
    s.tick(p, Vec3(0.002, 0.003, 0.0));
    const Vec3 beside(-0.098, 0.003, -0.005);
    for (int i = 0; i < 5; ++i) {
        s.tick(p, beside);
        EXPECT_GE(s.penetration(p), -kSkin);
    }
    EXPECT_FALSE(p.in_contact());
    expect_vec(p.position(), beside, 1e-15);
}

TEST(ProxyRandom, RandomDevicePathNeverPenetratesTheBox) {
    const Scene s = box_asset();
    Proxy p;
    p.reset(Vec3(0, 0, 0.03));
    std::mt19937 rng(3);
    std::normal_distribution<double> step(0.0, 0.002);
    Vec3 u(0, 0, 0.03);
    double worst = 1.0;
    for (int i = 0; i < 4000; ++i) {
        u += Vec3(step(rng), step(rng), step(rng));
        u = u.cwiseMax(Vec3::Constant(-0.03)).cwiseMin(Vec3::Constant(0.03));
        s.tick(p, u);
        worst = std::min(worst, s.penetration(p));
        ASSERT_TRUE(p.position().allFinite());
    }
    EXPECT_GE(worst, -kSkin);
}

TEST(ProxyBunny, PressedThreeCentimetresNeverSinksBelowSkinNorPopsThrough) {
    const Scene s = bunny("bunny.obj");
    // the back of the bunny: the highest surface point under (x, z)
    const double x = 0.012, z = 0.0;
    const SweepHit top = s.bvh.sweep_sphere(s.mesh.positions, Vec3(x, 0.2, z), Vec3(x, -0.1, z), kR);
    ASSERT_TRUE(top.hit);
    const double y_touch = top.center.y();
    Proxy p;
    p.reset(Vec3(x, y_touch + 0.005, z));
    double worst = 1.0;
    int in_contact = 0;
    const int n = 4000;  // 3.5 cm of travel in 8.75 um steps, with a 1 mm wobble
    for (int i = 0; i <= n; ++i) {
        const double f = static_cast<double>(i) / n;
        const Vec3 u(x + 0.001 * std::sin(20 * f), y_touch + 0.005 - 0.035 * f, z + 0.001 * std::cos(17 * f));
        s.tick(p, u);
        const double pen = s.penetration(p);
        worst = std::min(worst, pen);
        ASSERT_GT(pen + kR, 0.0) << "pop-through at tick " << i;  // the centre stays outside
        in_contact += p.in_contact();
    }
    EXPECT_GE(worst, -kSkin);
    EXPECT_GT(in_contact, n * 8 / 10);
}

// penetration() bounds its closest-point search by the nearest contact point: over a
// sliding, pressing path on the bunny (crossing creases, in and out of contact) it gives
// the unbounded search's signed distance exactly, tick by tick.
TEST(ProxyBunny, PenetrationBoundedByTheContactsEqualsTheUnboundedSearch) {
    const Scene s = bunny("bunny.obj");
    Proxy p;
    p.set_closed_surface(closed_surface(s.mesh.triangles));
    const double x0 = 0.012, z0 = 0.0;
    const SweepHit top = s.bvh.sweep_sphere(s.mesh.positions, Vec3(x0, 0.2, z0), Vec3(x0, -0.1, z0), kR);
    ASSERT_TRUE(top.hit);
    p.reset(top.center + Vec3(0, 0.004, 0));
    int in_contact = 0;
    for (int i = 0; i < 3000; ++i) {
        const double a = 2.0 * M_PI * i / 1000.0;
        const double depth = 0.003 * (0.5 - 0.5 * std::cos(a / 3.0)) - 0.001;  // above, then 2 mm in
        s.tick(p, Vec3(x0 + 0.008 * std::cos(a), top.center.y() - depth, z0 + 0.008 * std::sin(a)));
        const ClosestHit h = s.bvh.closest_point(s.mesh.positions, p.position(), Proxy::kPenetrationReach * kR);
        ASSERT_TRUE(h.found);
        ASSERT_EQ(s.penetration(p), h.signed_distance - kR) << "tick " << i;
        in_contact += p.in_contact();
    }
    EXPECT_GT(in_contact, 1000);
    EXPECT_LT(in_contact, 3000);  // some ticks out of contact, where the bound is the full reach
}

}  // namespace
}  // namespace oph::haptics
