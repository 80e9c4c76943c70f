// What the view draws to explain the simulation (app/core/scene_marks.hpp, the contact
// normal of haptics::TickRecord): each group's goals coincide with its members at rest and
// under any rigid motion (shape matching's fixed point); a pressed group's goals differ;
// the ground lies on the scene's upward plane or under the rest bounds; the contact normal on the paper box's flat top points up.
#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Geometry>

#include "app/core/app_core.hpp"
#include "app/core/scene_marks.hpp"
#include "engine/scenes.hpp"
#include "tests/support/bunny_press.hpp"

namespace oph::app {
namespace {

Model bunny_model() { return build_models(find_scene("bunny")).front(); }

double longest_link_m(const render::DrawList& l) {
    double m = 0.0;
    for (const render::Segment& s : l.goal_links)
        m = std::max(m, std::sqrt(std::pow(s.a[0] - s.b[0], 2) + std::pow(s.a[1] - s.b[1], 2) + std::pow(s.a[2] - s.b[2], 2)));
    return m;
}

TEST(SceneMarks, GoalsSitOnTheirMembersAtRestAndUnderARigidMotion) {
    const Model m = bunny_model();
    render::DrawList l;
    std::vector<Quat> identity(static_cast<std::size_t>(m.num_groups()), Quat::Identity());
    fill_group_goals(l, m, m.rest_position_m, identity);
    ASSERT_EQ(l.goals.size(), m.group_members.size()) << "one goal per membership";
    EXPECT_LT(longest_link_m(l), 1e-6);

    const Quat q(Eigen::AngleAxisd(0.9, Vec3(0.3, 1.0, -0.2).normalized()));
    std::vector<Vec3> moved;
    for (const Vec3& x : m.rest_position_m) moved.push_back(q * x + Vec3(0.05, -0.02, 0.3));
    fill_group_goals(l, m, moved, std::vector<Quat>(identity.size(), q));
    EXPECT_LT(longest_link_m(l), 1e-6) << "a rigid motion is shape matching's fixed point";
    // the wrong rotation: the goals leave the members
    fill_group_goals(l, m, moved, identity);
    EXPECT_GT(longest_link_m(l), 1e-3);
}

TEST(SceneMarks, APressedGroupsGoalsLeaveItsMembers) {
    AppCore core(Runtime::Lockstep);
    core.load(test::bunny_press());
    render::ShowFlags show;
    show.goals = true;
    render::DrawList l;
    core.fill_draw_list(l, show);
    EXPECT_LT(longest_link_m(l), 1e-6) << "at rest";
    core.advance(150);
    core.fill_draw_list(l, show);
    EXPECT_GT(longest_link_m(l), 1e-4) << "pressed: shape matching pulls the dented members back";
}

TEST(SceneMarks, TheGroundLiesOnTheScenesPlaneOrUnderTheRestBounds) {
    const Model m = bunny_model();
    const Aabb b = bounds(m.rest_surface.positions);
    render::DrawList l;
    fill_ground(l, m, b);
    EXPECT_TRUE(l.has_ground);
    EXPECT_NEAR(l.ground_y_m, b.lo.y(), 1e-4 * b.diagonal() + 1e-7);
    EXPECT_LE(l.ground_y_m, b.lo.y());
    EXPECT_FLOAT_EQ(l.ground_grid_m, 0.01f) << "1 cm on the 8 cm bunny";
    EXPECT_GT(l.ground_half_m, b.diagonal());
    Model with_plane = m;
    with_plane.effects.planes.push_back({Vec3::UnitX(), 0.5, 0.0});  // a wall: not a ground
    with_plane.effects.planes.push_back({Vec3::UnitY(), -0.01, 0.0});
    fill_ground(l, with_plane, b);
    EXPECT_NEAR(l.ground_y_m, -0.01, 1e-4 * b.diagonal() + 1e-7) << "the scene's upward plane";
}

TEST(SceneMarks, TheContactNormalOnThePaperBoxsFlatTopPointsUp) {
    AppCore core(Runtime::Lockstep);
    AppParams p = AppCore::defaults_for("paper-box");
    p.device = "trajectory";
    p.trajectory = "press";
    p.press_depth_m = 0.002;
    core.load(p);
    render::DrawList l;
    core.fill_draw_list(l, render::ShowFlags{});
    EXPECT_FALSE(l.has_contact_normal) << "not yet in contact";
    core.advance(100);
    core.fill_draw_list(l, render::ShowFlags{});
    ASSERT_TRUE(l.has_contact_normal);
    EXPECT_GT(l.contact_normal[1], 0.99f) << l.contact_normal[0] << " " << l.contact_normal[1] << " " << l.contact_normal[2];
    EXPECT_NEAR(std::hypot(l.contact_normal[0], l.contact_normal[1], l.contact_normal[2]), 1.0, 1e-5);
    // the point is on the surface under the proxy: within a radius and the skin of it
    EXPECT_NEAR(l.contact_point_m[1], l.proxy_m[1] - l.proxy_radius_m, 0.2e-3);
}

}  // namespace
}  // namespace oph::app
