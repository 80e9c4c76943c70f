// The surface coloured by displacement from rest (app::color_by_displacement), as the app's
// view, the snapshots and `demo` draw it: at rest every vertex has the scale's first colour; a
// vertex moved by half the scale, its middle; by the scale or more, its last; and the
// lockstep core colours the pressed bunny only where it was pressed. The coupling spring is
// coloured by its stretch.
#include <gtest/gtest.h>

#include <cmath>

#include "app/core/app_core.hpp"
#include "app/report/plot.hpp"
#include "tests/support/bunny_press.hpp"

namespace oph::app {
namespace {

bool same(const render::DrawList& l, std::size_t v, const report::Color& c) {
    return l.surface_colors[3 * v] == c.r / 255.0f && l.surface_colors[3 * v + 1] == c.g / 255.0f &&
           l.surface_colors[3 * v + 2] == c.b / 255.0f;
}

TEST(DisplacementColours, FollowTheDistanceFromRestOnTheScale) {
    AppCore core(Runtime::Lockstep);
    core.load(AppCore::defaults_for("bunny"));
    const Model& m = core.object().model;
    std::vector<Vec3> moved = m.rest_surface.positions;
    moved[0] += Vec3(0.0, 0.0025, 0.0);  // half of 5 mm
    moved[1] += Vec3(0.003, 0.0, 0.004);  // 5 mm
    moved[2] += Vec3(0.0, -0.02, 0.0);   // beyond
    render::DrawList l;
    color_by_displacement(l, m, moved, 0.005);
    ASSERT_EQ(l.surface_colors.size(), 3 * moved.size());
    EXPECT_TRUE(same(l, 0, report::sequential_color(0.5)));
    EXPECT_TRUE(same(l, 1, report::sequential_color(1.0)));
    EXPECT_TRUE(same(l, 2, report::sequential_color(1.0)));
    for (std::size_t v = 3; v < moved.size(); ++v) ASSERT_TRUE(same(l, v, report::sequential_color(0.0))) << v;
    EXPECT_FALSE(same(l, 0, report::sequential_color(0.0)));
}

TEST(DisplacementColours, TheCoreColoursWhatThePressMovedOnlyWhenAsked) {
    AppCore core(Runtime::Lockstep);
    core.load(test::bunny_press());
    core.advance(150);
    render::ShowFlags show;
    render::DrawList plain, coloured;
    core.fill_draw_list(plain, show);
    EXPECT_TRUE(plain.surface_colors.empty()) << "off by default: the one surface colour";
    show.displacement = true;
    core.fill_draw_list(coloured, show);
    ASSERT_EQ(coloured.surface_colors.size(), coloured.surface_positions_m.size());
    std::size_t rest = 0, moved = 0;
    for (std::size_t v = 0; 3 * v < coloured.surface_colors.size(); ++v)
        (same(coloured, v, report::sequential_color(0.0)) ? rest : moved)++;
    EXPECT_GT(moved, 5u) << "the dent is coloured";
    EXPECT_GT(rest, 0u) << "the base, held, is not";
}

// The coupling spring in the app's view: green when slack, red at the scale's stretch (5 mm)
// and beyond, in between in proportion.
TEST(SpringColour, GreenWhenSlackRedAtTheScale) {
    AppCore core(Runtime::Lockstep);
    core.load(AppCore::defaults_for("bunny"));
    const Model& m = core.object().model;
    auto colour = [&](double stretch_m) {
        render::DrawList l;
        fill_haptic_marks(l, m, HapticMarks{Vec3::Zero(), 0.001, Vec3(0.0, -stretch_m, 0.0), Vec3::Zero(), true});
        return std::vector<float>(l.spring_rgba, l.spring_rgba + 3);
    };
    auto near = [](const std::vector<float>& a, const std::vector<float>& b) {
        for (std::size_t k = 0; k < 3; ++k)
            if (std::abs(a[k] - b[k]) > 1e-6f) return false;
        return true;
    };
    EXPECT_TRUE(near(colour(0.0), {0.15f, 0.65f, 0.2f}));
    EXPECT_TRUE(near(colour(0.005), {0.9f, 0.1f, 0.1f}));
    EXPECT_TRUE(near(colour(0.05), {0.9f, 0.1f, 0.1f}));
    const std::vector<float> half = colour(0.0025);
    EXPECT_NEAR(half[0], 0.525f, 1e-6f);
    EXPECT_NEAR(half[1], 0.375f, 1e-6f);
}

}  // namespace
}  // namespace oph::app
