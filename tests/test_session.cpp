// The haptic session's hard cases: everything stays finite and the force bounded.
#include <gtest/gtest.h>

#include "haptics/session/metrics.hpp"
#include "haptics/session/session.hpp"
#include "haptics/devices/trajectory_device.hpp"

namespace oph::haptics {
namespace {

struct PlayedRun {
    std::vector<TickRecord> records;
    bool finite = true;
};

// Plays `path` on the paper box with the given coupling.
PlayedRun play(const Trajectory& path, CouplingDesc::Kind kind, double k_c, int iterations = 10, double dt_s = 0.01) {
    Scene scene = find_scene("paper-box");
    scene.objects[0].solver.iterations = iterations;
    scene.objects[0].solver.dt_s = dt_s;
    World world = make_world(scene, true);
    DeviceCapabilities caps;
    caps.max_force_N = 20.0;
    TrajectoryDevice device(path, caps);
    SessionSettings ss;
    ss.coupling.kind = kind;
    ss.coupling.k_c = k_c;
    HapticSession session(world, device, ss);
    PlayedRun r;
    session.run_lockstep(path.time_s.back() + 0.3, &r.records);
    r.finite = all_finite(world.objects[0].state);
    for (const TickRecord& t : r.records) r.finite = r.finite && t.force_N.allFinite() && t.proxy_m.allFinite();
    return r;
}

Vec3 box_top() { return top_of(build_models(find_scene("paper-box")).at(0)); }

void expect_bounded(const PlayedRun& r, double max_force) {
    EXPECT_TRUE(r.finite);
    for (const TickRecord& t : r.records) EXPECT_LE(t.force_N.norm(), max_force + 1e-9);
}

TEST(SessionHardCases, StiffnessOfTheConstraintAtZeroAndOne) {
    const Trajectory press = make_press_trajectory(box_top(), 0.005);
    const PlayedRun none = play(press, CouplingDesc::Kind::HapticConstraint, 0.0);
    const PlayedRun full = play(press, CouplingDesc::Kind::HapticConstraint, 1.0);
    expect_bounded(none, 20.0);
    expect_bounded(full, 20.0);
    // k_c = 0 never pushes: the surface stays put, so the proxy (radius 1 mm, skin 10 µm)
    // holds the top and the force is the spring over 5 mm + 1.01 mm: 300 N/m x 6.01 mm
    const RunMetrics m0 = measure_run(none.records, Vec3::UnitY(), 0.001, 1.5, 2.5);
    EXPECT_NEAR(m0.max_force_N, 300.0 * 0.00601, 0.005);
    // k_c = 1 pushes hardest: less force than k_c = 0
    const RunMetrics m1 = measure_run(full.records, Vec3::UnitY(), 0.001, 1.5, 2.5);
    EXPECT_LT(m1.max_force_N, m0.max_force_N);
}

TEST(SessionHardCases, DeviceExactlyAtTheProxyGivesZeroForce) {
    const Vec3 top = box_top();
    Trajectory rest;
    rest.time_s = {0.0, 1.0};
    rest.position_m = {top + Vec3(0, 0.001 + 1e-5, 0), top + Vec3(0, 0.001 + 1e-5, 0)};  // d = 0
    const PlayedRun r = play(rest, CouplingDesc::Kind::HapticConstraint, 0.225);
    expect_bounded(r, 1e-6);
}

TEST(SessionHardCases, DeviceTeleportedTenCentimetresInside) {
    const Vec3 top = box_top();
    Trajectory jump;
    jump.time_s = {0.0, 0.5, 0.501, 1.5};
    jump.position_m = {top + Vec3(0, 0.01, 0), top + Vec3(0, 0.01, 0), top - Vec3(0, 0.1, 0), top - Vec3(0, 0.1, 0)};
    for (auto kind : {CouplingDesc::Kind::HapticConstraint, CouplingDesc::Kind::Xpbd, CouplingDesc::Kind::ForceBased}) {
        const PlayedRun r = play(jump, kind, 0.225);
        SCOPED_TRACE(to_string(kind));
        // 10 cm is five times the box: it is crushed through its held base, so the proxy
        // cannot stay above it; what must hold is a finite state and a clamped force
        expect_bounded(r, 20.0);
        EXPECT_GT(measure_run(r.records, Vec3::UnitY(), 0.001, 0.6, 1.5).max_force_N, 0.0);
    }
    // a jump within the object's size (1 cm into the 2 cm box) keeps the proxy outside
    jump.position_m[2] = jump.position_m[3] = top - Vec3(0, 0.01, 0);
    const PlayedRun r = play(jump, CouplingDesc::Kind::HapticConstraint, 0.225);
    expect_bounded(r, 20.0);
    EXPECT_EQ(measure_run(r.records, Vec3::UnitY(), 0.001, 0.6, 1.5).pop_through, 0);
}

TEST(SessionHardCases, ProxyOnAnEdgeAndOnAVertex) {
    const Aabb b = bounds(build_models(find_scene("paper-box")).at(0).rest_surface.positions);
    for (const Vec3& at : {Vec3(b.center().x(), b.hi.y(), b.hi.z()), Vec3(b.hi.x(), b.hi.y(), b.hi.z())}) {
        // press diagonally into the edge / the corner
        Trajectory path = make_press_trajectory(at, 0.003);
        for (Vec3& p : path.position_m) p += 0.3 * (p.y() - at.y()) * Vec3(0, 0, 1);
        const PlayedRun r = play(path, CouplingDesc::Kind::HapticConstraint, 0.225);
        expect_bounded(r, 20.0);
        const RunMetrics m = measure_run(r.records, Vec3::UnitY(), 0.001, 1.5, 2.5);
        EXPECT_EQ(m.pop_through, 0);
        EXPECT_GT(m.max_force_N, 0.05) << "it touched";
    }
}

TEST(SessionHardCases, OneIteration) {
    const PlayedRun r = play(make_press_trajectory(box_top(), 0.005), CouplingDesc::Kind::HapticConstraint, 0.225, 1);
    expect_bounded(r, 20.0);
    const RunMetrics m = measure_run(r.records, Vec3::UnitY(), 0.001, 1.5, 2.5);
    EXPECT_EQ(m.pop_through, 0);
    EXPECT_LT(m.p2p_force_N, 0.01);
}

TEST(SessionHardCases, XpbdForceIsIndependentOfIterations) {
    // XPBD's compliance 1/k_f is physical: the settled force barely depends on n_s
    auto settled = [](int iterations) {
        const PlayedRun r = play(make_press_trajectory(box_top(), 0.005), CouplingDesc::Kind::Xpbd, 0.0, iterations);
        return measure_run(r.records, Vec3::UnitY(), 0.001, 1.5, 2.5);
    };
    const RunMetrics a = settled(5), b = settled(40);
    EXPECT_GT(a.max_force_N, 0.0);
    EXPECT_NEAR(a.max_force_N, b.max_force_N, 0.25 * b.max_force_N);
    // (its independence of the step is checked on the constraint alone, analytically, in
    // HapticConstraint.XpbdConvergesToTheSpringWithComplianceOneOverKf: the box itself is
    // not step-independent, PBD's stiffness against a force being m k / ((1 - k) dt^2))
}

// publish_normals off (headless): without force shading the snapshot carries no current
// normals and every tick is the same as with them published; with force shading the
// normals are blended anyway (the proxy reads them) and the ticks again match.
TEST(SessionNormals, OnlyWhereAConsumerReadsThemAndTheSameForces) {
    for (const bool shading : {false, true}) {
        std::vector<TickRecord> runs[2];
        bool current[2] = {};
        for (int published = 0; published < 2; ++published) {
            World world = make_world(find_scene("bunny"), true);
            TrajectoryDevice device(make_press_trajectory(top_of(world.objects.at(0).model), 0.005), DeviceCapabilities{});
            SessionSettings ss;
            ss.coupling.force_shading = shading;
            ss.publish_normals = published == 1;
            HapticSession session(world, device, ss);
            session.run_lockstep(2.0, &runs[published]);
            current[published] = world.objects.at(0).surface.normals_current;
        }
        EXPECT_EQ(current[0], shading) << "shading " << shading;
        EXPECT_TRUE(current[1]);
        ASSERT_EQ(runs[0].size(), runs[1].size());
        int in_contact = 0;
        for (std::size_t i = 0; i < runs[0].size(); ++i) {
            ASSERT_EQ(runs[0][i].force_N, runs[1][i].force_N) << "shading " << shading << " tick " << i;
            ASSERT_EQ(runs[0][i].proxy_m, runs[1][i].proxy_m);
            in_contact += runs[0][i].contact;
        }
        EXPECT_GT(in_contact, 500);
    }
}

// Force shading switched on live with normals unpublished: from the next physics step the
// surface's normals are blended again and are those of its positions.
TEST(SessionNormals, ForceShadingTurnedOnLiveBringsThemBack) {
    World world = make_world(find_scene("bunny"), true);
    TrajectoryDevice device(make_press_trajectory(top_of(world.objects.at(0).model), 0.005), DeviceCapabilities{});
    SessionSettings ss;
    ss.publish_normals = false;
    HapticSession session(world, device, ss);
    session.run_lockstep(1.0);
    const Surface& s = world.objects.at(0).surface;
    EXPECT_FALSE(s.normals_current);
    CouplingDesc shaded = ss.coupling;
    shaded.force_shading = true;
    session.set_coupling(shaded);
    session.run_lockstep(0.02);  // two physics steps
    ASSERT_TRUE(s.normals_current);
    std::vector<Vec3> want;
    compute_vertex_normals(s.positions_m, world.objects.at(0).model.rest_surface.triangles, want);
    EXPECT_EQ(s.normals, want);
}

// A snapshot that already holds the current surface is not copied again: an object asleep
// (not stepped, not blended) leaves the slot as it is; a slot holding an older blend (the
// threaded session's triple buffer hands back any of three) is brought up to date.
TEST(SessionSnapshots, CopiedOnlyWhenTheSlotDoesNotHoldTheCurrentSurface) {
    World world = make_world(find_scene("bunny"), true);
    SessionSettings ss;
    PhysicsSide side(world, ss);
    SurfaceSnapshot slot = side.make_snapshot(), old = slot;
    const ContactMessage none;
    side.step(none, slot);  // awake: stepped, blended, published
    const Vec3 marker(7.0, 7.0, 7.0);
    const Vec3 published = slot.positions_m[0];
    WorldObject& o = side.object();
    o.asleep = true;  // nothing touches it: the world skips it, nothing to blend
    slot.positions_m[0] = marker;
    const PhysicsStepReport r = side.step(none, slot);
    EXPECT_EQ(r.world.asleep, 1);
    EXPECT_EQ(slot.positions_m[0], marker) << "the slot already held this surface: not copied again";
    EXPECT_EQ(slot.step, 2) << "the step is still published (the watchdog sees the physics alive)";
    side.step(none, old);  // a slot from before the first step's blend
    EXPECT_EQ(old.positions_m[0], published) << "an older slot gets the current surface";
    EXPECT_EQ(old.version, slot.version);
    o.asleep = false;
    side.step(none, slot);
    EXPECT_NE(slot.positions_m[0], marker) << "stepped again: a new blend, copied";
}

TEST(SessionRates, PhysicsAtAnyRateUpToTheHapticRate) {
    // 300 Hz physics under a 1 kHz haptic loop: a step every 3 or 4 ticks, 300 a second
    Scene scene = find_scene("paper-box");
    scene.objects[0].solver.dt_s = 1.0 / 300.0;
    World world = make_world(scene, true);
    DeviceCapabilities caps;
    TrajectoryDevice device(make_press_trajectory(box_top(), 0.004), caps);
    SessionSettings ss;
    HapticSession session(world, device, ss);
    std::vector<TickRecord> ticks;
    std::vector<PhysicsStepReport> steps;
    session.run_lockstep(1.0, &ticks, &steps);
    EXPECT_EQ(ticks.size(), 1000u);
    EXPECT_NEAR(static_cast<double>(steps.size()), 300.0, 1.0);
    EXPECT_TRUE(all_finite(world.objects[0].state));
    // a physics rate above the haptic rate is refused, naming the field and value
    scene.objects[0].solver.dt_s = 1.0 / 2000.0;
    World fast = make_world(scene, true);
    try {
        HapticSession bad(fast, device, ss);
        FAIL() << "a 2 kHz physics rate under a 1 kHz haptic loop must be refused";
    } catch (const ModelError& e) {
        EXPECT_NE(std::string(e.what()).find("haptic_rate_hz = 1000"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace oph::haptics
