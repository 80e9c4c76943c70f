// The 6-DOF tool proxy at facet edges (haptics/tool/tool_proxy.hpp): a pad of spheres and two
// capsules sliding over a faceted convex surface, where a tick should end where the god-object
// belongs for the device's pose (a second update at the same pose then barely moves it), not
// short of it at a held plane; and a capsule across a sheet's open edge, which must rest on it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "engine/mesh.hpp"
#include "haptics/proxy/bvh.hpp"
#include "haptics/tool/segment_triangle.hpp"
#include "haptics/tool/tool_proxy.hpp"

namespace oph::haptics {
namespace {

// A UV sphere of `rings` latitude bands and `segments` longitudes (radius m, centre 0),
// wound outward: its facets meet at convex edges of up to 15° (11.25° between rings at 16,
// 15° sin θ between longitudes at 24; each quad's diagonal is flat).
TriMesh faceted_sphere(double radius_m, int rings, int segments) {
    TriMesh m;
    const double pi = std::acos(-1.0);
    m.positions.push_back(Vec3(0, radius_m, 0));
    for (int i = 1; i < rings; ++i) {
        const double th = pi * i / rings;
        for (int j = 0; j < segments; ++j) {
            const double ph = 2.0 * pi * j / segments;
            m.positions.push_back(radius_m * Vec3(std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph)));
        }
    }
    m.positions.push_back(Vec3(0, -radius_m, 0));
    const int south = static_cast<int>(m.positions.size()) - 1;
    auto at = [&](int ring, int j) { return 1 + (ring - 1) * segments + (j % segments); };
    for (int j = 0; j < segments; ++j) m.triangles.push_back({0, at(1, j + 1), at(1, j)});
    for (int i = 1; i + 1 < rings; ++i)
        for (int j = 0; j < segments; ++j) {
            m.triangles.push_back({at(i, j), at(i, j + 1), at(i + 1, j)});
            m.triangles.push_back({at(i, j + 1), at(i + 1, j + 1), at(i + 1, j)});
        }
    for (int j = 0; j < segments; ++j) m.triangles.push_back({south, at(rings - 1, j), at(rings - 1, j + 1)});
    return m;
}

ToolDesc pad() {  // 16 spheres of 1 mm on a 6 mm square, in the grip's xz plane
    ToolDesc t;
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) {
            const Vec3 c(0.002 * i - 0.003, 0.0, 0.002 * j - 0.003);
            t.parts.push_back({c, c, 0.001});
        }
    return t;
}

// The largest motion (|dx| + |dθ| extent, m) a second update at the same device pose makes,
// over a device circling the sphere's equator pressed `depth_m` in, `step_rad` a tick, with the
// tool's y axis along the sphere's normal.
double worst_second_update(const TriMesh& sphere, const ToolDesc& tool, const ToolProxySettings& settings,
                           double depth_m, double step_rad, int ticks) {
    Bvh bvh;
    bvh.build(sphere.positions, sphere.triangles);
    ToolProxy p(tool, settings);
    const double extent = tool.extent_m();
    const double r = 0.02 + 0.001 - depth_m;  // the grip's distance from the centre
    auto device = [&](int i, Vec3& x, Quat& q) {
        const double ph = step_rad * i;
        const Vec3 out = Vec3(std::cos(ph), 0.05, std::sin(ph)).normalized();
        x = r * out;
        q = Quat::FromTwoVectors(Vec3::UnitY(), out);
    };
    Vec3 x;
    Quat q;
    device(0, x, q);
    p.reset(1.2 * x, q);
    double worst = 0.0;
    for (int i = 0; i < ticks; ++i) {
        device(i, x, q);
        p.update(sphere.positions, sphere.triangles, bvh, x, q);
        const Vec3 at = p.position();
        const Quat aq = p.orientation();
        EXPECT_TRUE(p.in_contact() || i < 20) << "tick " << i;
        p.update(sphere.positions, sphere.triangles, bvh, x, q);
        const double moved = (p.position() - at).norm() + extent * p.orientation().angularDistance(aq);
        if (i >= 20) worst = std::max(worst, moved);  // once it has settled onto the surface
    }
    return worst;
}

// Slid round a 24-facet sphere at 40 mm/s, pressed 0.5 mm in: the bench's pad of spheres, a
// capsule lying on the sphere (across the path at the start, along it a quarter of the way
// round: the grip's turn from y to the normal carries its x round) and one standing on its end. With the pushing rows held at their
// planes from the second step, a tick that crosses a facet edge stops where the face's plane,
// beyond its edge, holds it, and the next tick carries it on; found afresh for the first four
// steps, the tick rolls over the edge itself.
TEST(ToolProxyFacets, RowsFoundAfreshRollOverFacetEdgesWithinTheTick) {
    const TriMesh sphere = faceted_sphere(0.02, 16, 24);
    ToolProxySettings held, fresh;  // fresh: the default, 4 steps
    held.fresh_steps = 1;
    ASSERT_EQ(fresh.fresh_steps, 4);
    ToolDesc lying, standing;
    lying.parts.push_back({Vec3(-0.008, 0, 0), Vec3(0.008, 0, 0), 0.001});
    standing.parts.push_back({Vec3(0, 0, 0), Vec3(0, 0.016, 0), 0.001});
    const struct {
        const char* name;
        ToolDesc tool;
        double bound_m;  // measured: 2.9, 3.7, 2.5 um (22, 24, 22 um held)
    } cases[] = {{"pad", pad(), 4e-6}, {"lying capsule", lying, 5e-6}, {"standing capsule", standing, 4e-6}};
    for (const auto& c : cases) {
        const double lag_held = worst_second_update(sphere, c.tool, held, 0.0005, 0.002, 1500);
        const double lag_fresh = worst_second_update(sphere, c.tool, fresh, 0.0005, 0.002, 1500);
        EXPECT_LT(lag_fresh, c.bound_m) << c.name;
        EXPECT_LT(lag_fresh, 0.25 * lag_held) << c.name;
    }
}

// A capsule tilted across the open edge of a flat sheet, its upper end over the sheet and its
// lower end beyond the edge, pressed down: it must rest on the edge. The rows at the edge (its
// closest point and its lower end) are not implied by the upper end's face row although that
// row's triangle is the same, coplanar with itself: the face row holds a point higher above
// the plane, so it says nothing of the points below it.
TEST(ToolProxyFacets, ACapsuleTiltedAcrossAnOpenEdgeRestsOnTheEdge) {
    TriMesh sheet;  // 4 cm square in y = 0, facing up; its edge x = 0.02 is open
    sheet.positions = {Vec3(-0.02, 0, -0.02), Vec3(0.02, 0, -0.02), Vec3(0.02, 0, 0.02), Vec3(-0.02, 0, 0.02)};
    sheet.triangles = {{0, 2, 1}, {0, 3, 2}};
    for (const auto& t : sheet.triangles)
        ASSERT_GT((sheet.positions[t[1]] - sheet.positions[t[0]]).cross(sheet.positions[t[2]] - sheet.positions[t[0]]).y(), 0.0);
    Bvh bvh;
    bvh.build(sheet.positions, sheet.triangles);
    ToolDesc tool;
    const double r = 0.002;
    tool.parts.push_back({Vec3(-0.008, 0, 0), Vec3(0.008, 0, 0), r});
    const ToolProxySettings settings;
    ToolProxy p(tool, settings);
    const Quat tilt(Eigen::AngleAxisd(-0.3, Vec3::UnitZ()));  // the +x end down
    p.reset(Vec3(0.02, 0.01, 0), tilt);
    double worst = INFINITY;
    for (int i = 0; i <= 300; ++i) {  // the grip from 1 cm above the edge to 2 mm below it
        const Vec3 u(0.02, 0.01 - 0.012 * std::min(1.0, i / 200.0), 0);
        p.update(sheet.positions, sheet.triangles, bvh, u, tilt);
        const Vec3 a = p.position() + p.orientation() * tool.parts[0].a_m, b = p.position() + p.orientation() * tool.parts[0].b_m;
        double d2 = INFINITY;
        for (const auto& t : sheet.triangles)
            d2 = std::min(d2, closest_segment_triangle(a, b, sheet.positions[t[0]], sheet.positions[t[1]], sheet.positions[t[2]]).distance_sq);
        worst = std::min(worst, std::sqrt(d2) - r);
    }
    EXPECT_TRUE(p.in_contact());
    EXPECT_GE(worst, 0.0);  // never inside (with the edge rows implied its axis sank onto the edge: -2 mm)
    // at rest on the edge at r + skin, pushed up by the spring's force
    const double rest = (p.position() - Vec3(0.02, 0, 0)).cross(p.orientation() * Vec3::UnitX()).norm();
    EXPECT_NEAR(rest, r + settings.skin_m, 1e-9);
}

// Behind a flat sheet (more than half a radius behind its plane: the far side of a thin part,
// which the proxy does not feel from there), a sphere slid under the sheet's inner diagonal
// is not pushed: the diagonal's edge rows are implied by the coplanar face the sphere is
// behind. Pushed by them, it would meet a ridge along the diagonal alone.
TEST(ToolProxyFacets, BehindAFlatSheetTheInnerEdgesPushNoMoreThanItsFaces) {
    TriMesh sheet;  // 4 cm square in y = 0, facing up; its diagonal x = z is an inner edge
    sheet.positions = {Vec3(-0.02, 0, -0.02), Vec3(0.02, 0, -0.02), Vec3(0.02, 0, 0.02), Vec3(-0.02, 0, 0.02)};
    sheet.triangles = {{0, 2, 1}, {0, 3, 2}};
    Bvh bvh;
    bvh.build(sheet.positions, sheet.triangles);
    ToolDesc tool;
    const double r = 0.002;
    tool.parts.push_back({Vec3::Zero(), Vec3::Zero(), r});
    ToolProxy p(tool, ToolProxySettings{});
    const Quat q = Quat::Identity();
    p.reset(Vec3(-0.005, -0.0012, 0.005), q);
    double worst_lag = 0.0;
    for (int i = 0; i <= 200; ++i) {  // 1.2 mm under the sheet, across the diagonal and back out
        const double t = -0.005 + 0.01 * i / 200.0;
        const Vec3 u(t, -0.0012, -t);
        p.update(sheet.positions, sheet.triangles, bvh, u, q);
        worst_lag = std::max(worst_lag, (p.position() - u).norm());
    }
    EXPECT_LT(worst_lag, 1e-12);  // pushed by the diagonal's rows: about 0.5 mm under it
}

}  // namespace
}  // namespace oph::haptics
