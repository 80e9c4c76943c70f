// Determinism of the step: a State is the whole of what persists (the Workspace is scratch
// that a step overwrites before it reads it).
#include <gtest/gtest.h>

#include <limits>

#include "tests/support/test_support.hpp"

namespace oph {
namespace {

// Every scratch value NaN: a step that read one before writing it would leave a NaN (or at
// least another hash) behind.
void poison(Workspace& w) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (Vec3& p : w.predicted.position_m) p.setConstant(nan);
    for (Quat& q : w.predicted.orientation) q.coeffs().setConstant(nan);
    for (Vec3& g : w.goal_sum_m) g.setConstant(nan);
    for (Mat3& a : w.moment) a.setConstant(nan);
}

TEST(StepDeterminism, AStateStepsAloneTheWorkspaceIsScratch) {
    ObjectDesc d = builtin_scene("box-drop").objects.at(0);  // gravity, a floor, friction
    test::Sim sim(d);
    test::squash_y(sim.model, sim.state, 0.8);
    sim.run(40);
    const State snapshot = sim.state;  // mid-motion, the workspace full of the last step
    sim.run(60);

    Workspace fresh;
    fresh.resize_for(sim.model);
    Workspace poisoned;
    poisoned.resize_for(sim.model);
    poison(poisoned);
    State a = snapshot, b = snapshot;
    for (int s = 0; s < 60; ++s) {
        step(sim.model, a, fresh, {});
        step(sim.model, b, poisoned, {});
        if (s == 0) poison(poisoned);  // and again between steps
    }
    ASSERT_TRUE(all_finite(b));
    EXPECT_EQ(state_hash(a), state_hash(sim.state));
    EXPECT_EQ(state_hash(b), state_hash(sim.state));
}

}  // namespace
}  // namespace oph
