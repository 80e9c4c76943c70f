// Determinism of the step: a State is the whole of what persists (the Workspace is scratch
// that a step overwrites before it reads it), and fixed runs of the shipped scenes end on
// committed state hashes (like Box2D's determinism test), so any change to the physics'
// arithmetic shows.
#include <gtest/gtest.h>

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/group_layout.hpp"
#include "engine/simd_path.hpp"
#include "haptics/coupling/haptic_constraint.hpp"
#include "tests/support/test_support.hpp"

namespace oph {
namespace {

// Every scratch value NaN: a step that read one before writing it would leave a NaN (or at
// least another hash) behind.
void poison(Workspace& w) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (Vec3& p : w.predicted.position_m) p.setConstant(nan);
    for (Quat& q : w.predicted.orientation) q.coeffs().setConstant(nan);
    for (double& x : w.group_scratch) x = nan;
    for (Mat3& a : w.moment) a.setConstant(nan);
}

TEST(StepDeterminism, AStateStepsAloneTheWorkspaceIsScratch) {
    ObjectDesc d = builtin_scene("box-drop").objects.at(0);  // gravity, a floor, friction
    test::Sim sim(d);
    test::squash_y(sim.model, sim.state, 0.8);
    sim.run(40);
    const State snapshot = sim.state;  // mid-motion, the workspace full of the last step
    sim.run(60);

    for (SimdPath path : kSimdPaths) {  // every path's scratch, its group solve's among it
        if (!simd_path_supported(path)) continue;
        SCOPED_TRACE(simd_path_name(path));
        Workspace fresh;
        fresh.resize_for(sim.model, path);
        Workspace poisoned;
        poisoned.resize_for(sim.model, path);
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
}

// A Workspace sized for another model is refused, not stepped out of bounds; resizing it
// for the model reuses its storage.
TEST(StepDeterminism, AWorkspaceSizedForAnotherModelIsRefused) {
    test::Sim box(builtin_scene("paper-box").objects.at(0));
    test::Sim bunny(builtin_scene("bunny").objects.at(0));
    EXPECT_THROW(step(bunny.model, bunny.state, box.workspace, {}), std::logic_error);
    box.workspace.resize_for(bunny.model);
    EXPECT_NO_THROW(step(bunny.model, bunny.state, box.workspace, {}));
    const double* before = box.workspace.groups.weight.data();
    box.workspace.resize_for(bunny.model);
    EXPECT_EQ(box.workspace.groups.weight.data(), before) << "resized again: the layout's storage reused";
}

// ---- committed hashes ---------------------------------------------------------------------
//
// The constants hold for Release (-O3) and Debug (-O0) builds alike with GCC 12 on x86-64
// as the project builds it (no -march). Not because of the ISO mode: GCC contracts a * b + c
// into an FMA in C++ even with -std=c++20 (-ffp-contract=fast; only ISO C turns it off), but
// baseline x86-64 has no FMA instruction to contract into, and doubles use SSE2 (no x87
// excess precision). A build with -mfma (-march=haswell, x86-64-v3, native) or another libm
// (exp, pow, sin, cos) may end on other hashes.

constexpr int kSteps = 300;

/// The SIMD path the cases below step on (each supported one in turn).
SimdPath g_path = default_simd_path();

/// The first object of a shipped scene, compiled by the scene library, at rest.
struct SceneObject {
    Model model;
    State state;
    Workspace workspace;
    explicit SceneObject(const std::string& scene) : model(build_models(find_scene(scene)).at(0)) {
        state = make_rest_state(model);
        workspace.resize_for(model, g_path);
    }
};

using test::top_particle;

/// What a fixed run ends on.
struct Outcome {
    std::uint64_t hash = 0;
    double max_displacement_m = 0.0;  ///< shows the run did something
    bool finite = false;
};

Outcome outcome(const SceneObject& o) {
    return {state_hash(o.state), max_displacement(o.model, o.state), all_finite(o.state)};
}

/// The scene's own effects only, from rest (box-drop: gravity, damping, the floor and the
/// ball, both with friction).
Outcome scene_effects_only(const std::string& scene) {
    SceneObject o(scene);
    for (int s = 0; s < kSteps; ++s) step(o.model, o.state, o.workspace);
    return outcome(o);
}

/// A fixed force of (1, -4, 2) mN on each particle within 2 mm of the top, every step.
Outcome fixed_force_on_top(const std::string& scene) {
    SceneObject o(scene);
    const double top_y = o.model.rest_position_m[top_particle(o.model)].y();
    std::vector<Vec3> force(static_cast<std::size_t>(o.model.num_particles()), Vec3::Zero());
    for (int i = 0; i < o.model.num_particles(); ++i)
        if (o.model.rest_position_m[i].y() > top_y - 0.002) force[i] = Vec3(0.001, -0.004, 0.002);
    StepInput in;
    in.external_force_N = force;
    for (int s = 0; s < kSteps; ++s) step(o.model, o.state, o.workspace, in);
    return outcome(o);
}

/// A press with no hook: the top particle anchored and moved down 10 µm a step for 150
/// steps (1.5 mm), then held.
Outcome anchor_press(const std::string& scene) {
    SceneObject o(scene);
    const int top = top_particle(o.model);
    const Vec3 start = o.model.rest_position_m[top];
    o.model.effects.anchors.push_back({top, start});
    for (int s = 0; s < kSteps; ++s) {
        o.model.effects.anchors.back().position_m = start - Vec3(0.0, 1e-5 * std::min(s + 1, 150), 0.0);
        step(o.model, o.state, o.workspace);
    }
    return outcome(o);
}

/// The haptic constraint (or its XPBD form) as a ProjectionHook: the device goes 10 µm a
/// step for 150 steps into the triangle with the highest centroid, at its centroid, then
/// holds.
Outcome coupled_press(const std::string& scene, haptics::CouplingConstraint::Kind kind) {
    SceneObject o(scene);
    const TriMesh& surface = o.model.rest_surface;
    auto centroid = [&](int t) {
        const auto& v = surface.triangles[t];
        return Vec3((surface.positions[v[0]] + surface.positions[v[1]] + surface.positions[v[2]]) / 3.0);
    };
    int tri = 0;
    for (int t = 1; t < static_cast<int>(surface.triangles.size()); ++t)
        if (centroid(t).y() > centroid(tri).y()) tri = t;
    const auto& v = surface.triangles[tri];
    const Vec3 normal = (surface.positions[v[1]] - surface.positions[v[0]])
                            .cross(surface.positions[v[2]] - surface.positions[v[0]])
                            .normalized();
    haptics::CouplingConstraint c;
    c.kind = kind;
    c.active = true;
    c.binding = haptics::bind_contact(o.model, tri, Vec3::Constant(1.0 / 3.0));
    c.proxy_offset_m = 0.001 * normal;
    c.dt_s = o.model.solver.dt_s / o.model.solver.substeps;
    StepInput in;
    in.hook = haptics::coupling_hook(c);
    for (int s = 0; s < kSteps; ++s) {
        c.device_m = centroid(tri) + c.proxy_offset_m - 1e-5 * std::min(s + 1, 150) * normal;
        step(o.model, o.state, o.workspace, in);
    }
    return outcome(o);
}

std::string hex(std::uint64_t h) {
    char buf[24];
    std::snprintf(buf, sizeof buf, "0x%016" PRIx64, h);
    return buf;
}

struct HashCase {
    const char* name;
    Outcome (*run)();
    // A change to the physics updates this constant on purpose; say so in the commit.
    std::uint64_t expected;
};

TEST(StepDeterminism, FixedRunsOfTheShippedScenesEndOnTheCommittedHashes) {
    using Kind = haptics::CouplingConstraint::Kind;
    // A change to the physics updates these constants on purpose; say so in the commit.
    const HashCase cases[] = {
        {"paper-box, its bottom held, a fixed force on the top",
         [] { return fixed_force_on_top("paper-box"); }, 0x306422d5815a04c2ull},
        {"bunny, its base held, a fixed force on the top",
         [] { return fixed_force_on_top("bunny"); }, 0xb30a5a53318ff769ull},
        {"paper-box, the top particle pressed by a moving anchor",
         [] { return anchor_press("paper-box"); }, 0x333867268774a7dcull},
        {"bunny, the top particle pressed by a moving anchor",
         [] { return anchor_press("bunny"); }, 0x9774b0b6a670da9cull},
        {"bunny, pressed through the haptic constraint hook",
         [] { return coupled_press("bunny", Kind::HapticConstraint); }, 0xe9d7580da6caba5cull},
        {"paper-box, pressed through the XPBD coupling hook",
         [] { return coupled_press("paper-box", Kind::Xpbd); }, 0x1a8dd8ae70ab2519ull},
        {"box-drop, gravity onto the ball and the floor",
         [] { return scene_effects_only("box-drop"); }, 0x5b0465cab2e1a40dull},
    };
    // every path this CPU has ends on the same committed hashes (engine/simd_path.hpp: each
    // lane performs the scalar path's operations in its order)
    for (SimdPath path : kSimdPaths) {
      if (!simd_path_supported(path)) continue;
      g_path = path;
      SCOPED_TRACE(simd_path_name(path));
      for (const HashCase& c : cases) {
        const Outcome first = c.run(), second = c.run();
        EXPECT_TRUE(first.finite) << c.name;
        EXPECT_GT(first.max_displacement_m, 1e-4) << c.name << ": the run moved nothing";
        EXPECT_EQ(first.hash, second.hash) << c.name << ": not reproducible within one run ("
                                           << hex(first.hash) << " then " << hex(second.hash) << ")";
        EXPECT_EQ(first.hash, c.expected) << c.name << ": state_hash after " << kSteps << " steps is "
                                          << hex(first.hash) << ", committed " << hex(c.expected);
      }
    }
    g_path = default_simd_path();
}

// The cases above include groups of unequal size, so the wide paths' padded slots (a
// lane past its group's last member) are exercised, not only full batches.
TEST(StepDeterminism, TheHashCasesIncludePaddedBatches) {
    // for every lane width of a path: both full batches (the unmasked branch) and batches
    // with padding occur among the cases' scenes
    for (int lanes : {2, 4, 8}) {
        int full = 0, padded = 0;
        for (const char* scene : {"paper-box", "bunny", "box-drop"}) {
            const GroupLayout G = make_group_layout(build_models(find_scene(scene)).at(0), lanes);
            for (std::uint8_t f : G.batch_full) (f ? full : padded) += 1;
        }
        EXPECT_GT(full, 0) << lanes << " lanes: no full batch";
        EXPECT_GT(padded, 0) << lanes << " lanes: no padded batch";
    }
}

}  // namespace
}  // namespace oph
