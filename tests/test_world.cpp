// The compiled world: only the work a scene calls for is done.
#include <gtest/gtest.h>

#include "engine/world.hpp"
#include "haptics/scene/haptic_scene.hpp"

namespace oph {
namespace {

TEST(WorldWork, AbsentEffectsAreNeverEvaluated) {
    World w = make_world(find_scene("paper-box"), false);  // no gravity, damping, planes, spheres
    const WorldStepReport r = step_world(w);
    EXPECT_EQ(r.stepped, 1);
    EXPECT_EQ(r.stats.gravity_visits, 0);
    EXPECT_EQ(r.stats.damping_visits, 0);
    EXPECT_EQ(r.stats.plane_visits, 0);
    EXPECT_EQ(r.stats.sphere_visits, 0);
    EXPECT_EQ(r.stats.force_visits, 0);
    EXPECT_EQ(r.stats.hook_calls, 0);
    EXPECT_GT(r.stats.anchor_visits, 0);  // the held bottom layer is there
}

TEST(WorldWork, PresentEffectsAreEvaluatedOncePerParticleAndPass) {
    World w = make_world(find_scene("box-drop"), false);
    const WorldObject& o = w.objects.at(0);
    const long n = o.model.num_particles();
    const long iterations = o.model.solver.iterations * o.model.solver.substeps;
    const WorldStepReport r = step_world(w);
    EXPECT_EQ(r.stats.gravity_visits, n * o.model.solver.substeps);   // in the prediction
    EXPECT_EQ(r.stats.damping_visits, n * o.model.solver.substeps);
    EXPECT_EQ(r.stats.plane_visits, n * iterations);                   // in every projection
    EXPECT_EQ(r.stats.sphere_visits, n * iterations);
    EXPECT_EQ(r.stats.anchor_visits, 0);
}

TEST(WorldWork, BlendingRunsOnlyWhenSomethingNeedsTheSurface) {
    World quiet = make_world(find_scene("paper-box"), false);
    step_world(quiet);
    EXPECT_EQ(blend_world(quiet), 0);
    World shown = make_world(find_scene("paper-box"), true);
    step_world(shown);
    EXPECT_EQ(blend_world(shown), 1);
    EXPECT_EQ(blend_world(shown), 0) << "nothing moved since the last blend";
    haptics::HapticScene recorded = haptics::find_haptic_scene("paper-box");
    recorded.record.surface = true;
    EXPECT_TRUE(haptics::make_haptic_world(recorded, false).needs_surface);
}

TEST(WorldSleep, RestingUntouchedObjectSleepsAndWakesOnContactOrChange) {
    World w = make_world(find_scene("bunny-soft"), true);
    ASSERT_TRUE(w.sleep.enabled);
    WorldObject& o = w.objects.at(0);
    int steps = 0;
    while (!o.asleep && steps < 2000) {
        step_world(w);
        ++steps;
    }
    ASSERT_TRUE(o.asleep) << "a damped bunny on a held base must come to rest within 20 s";
    const std::vector<Vec3> rested = o.state.position_m;
    WorldStepReport r = step_world(w);
    EXPECT_EQ(r.stepped, 0);
    EXPECT_EQ(r.asleep, 1);
    EXPECT_EQ(r.stats.projections, 0);
    EXPECT_EQ(o.state.position_m, rested);

    // contact: an external force is an input, and the object wakes and moves
    std::vector<Vec3> force(o.model.num_particles(), Vec3::Zero());
    force[0] = Vec3(0.0, -0.05, 0.0);
    StepInput touch;
    touch.external_force_N = force;
    r = step_world(w, std::span<const StepInput>(&touch, 1));
    EXPECT_EQ(r.stepped, 1);
    EXPECT_FALSE(o.asleep);
    EXPECT_NE(o.state.position_m, rested);

    // a parameter change wakes it too, and a bad one is refused by name
    while (!o.asleep) step_world(w);
    SolverSettings s = o.model.solver;
    s.stiffness = 0.7;
    set_solver(o, s);
    EXPECT_FALSE(o.asleep);
    s.iterations = 0;
    try {
        set_solver(o, s);
        FAIL();
    } catch (const ModelError& e) {
        EXPECT_NE(std::string(e.what()).find("solver.iterations = 0"), std::string::npos);
    }
}

TEST(WorldSleep, SleepingIsOffUnlessTheSceneAllowsIt) {
    World w = make_world(find_scene("paper-box"), false);
    for (int s = 0; s < 200; ++s) EXPECT_EQ(step_world(w).asleep, 0);
}

}  // namespace
}  // namespace oph

namespace oph {
namespace {

double test_center_y(const WorldObject& o) {
    double y = 0.0;
    for (int i = 0; i < o.model.num_particles(); ++i) y += o.model.mass_kg[i] * o.state.position_m[i].y();
    return y / o.model.total_mass_kg;
}

TEST(WorldHardCases, BoxDroppedOnABallStaysAboveTheGroundAndFinite) {
    World w = make_world(find_scene("box-drop"), false);
    const WorldObject& o = w.objects.at(0);
    double lowest = 1e9;
    for (int s = 0; s < 600; ++s) {  // 3 s at dt = 5 ms
        step_world(w);
        ASSERT_TRUE(all_finite(o.state)) << "step " << s;
        for (int i = 0; i < o.model.num_particles(); ++i) lowest = std::min(lowest, o.state.position_m[i].y());
    }
    EXPECT_GT(lowest, -1e-9) << "a particle centre went through the ground";
    // it fell 3 cm and came to rest on the ball or the ground: slow at the end
    double speed = 0.0;
    for (const Vec3& v : o.state.velocity_mps) speed = std::max(speed, v.norm());
    EXPECT_LT(speed, 0.05);
    EXPECT_LT(test_center_y(o), 0.03);
}

TEST(WorldHardCases, ClampedBarSagsDownwardAndStaysBounded) {
    World w = make_world(find_scene("bar-sag"), false);
    const WorldObject& o = w.objects.at(0);
    for (int s = 0; s < 200; ++s) step_world(w);
    ASSERT_TRUE(all_finite(o.state));
    // the free end (largest x) is below its rest height, by less than the bar's length
    int tip = 0;
    for (int i = 0; i < o.model.num_particles(); ++i)
        if (o.model.rest_position_m[i].x() > o.model.rest_position_m[tip].x()) tip = i;
    const double sag = o.model.rest_position_m[tip].y() - o.state.position_m[tip].y();
    EXPECT_GT(sag, 1e-4);
    EXPECT_LT(sag, 0.05);
    for (const Anchor& a : o.model.effects.anchors)
        EXPECT_EQ(o.state.position_m[a.particle], a.position_m) << "the clamp holds exactly";
}

}  // namespace
}  // namespace oph
