// A proxy stranded on the wrong side of the object (the surface folded or swept over it, or a
// reading jumped through the object) must not pull the user into the object: once the device
// is outside the surface, the force falls below 0.05 N within 50 ms, for every coupling.
// And a live change of coupling keeps the proxy's contacts mid-press.
#include <gtest/gtest.h>

#include <algorithm>

#include "engine/scenes.hpp"
#include "haptics/devices/device_request.hpp"
#include "haptics/devices/trajectory_device.hpp"
#include "haptics/session/session.hpp"

namespace oph::haptics {
namespace {

constexpr CouplingDesc::Kind kCouplings[] = {CouplingDesc::Kind::ForceBased, CouplingDesc::Kind::HapticConstraint,
                                             CouplingDesc::Kind::Xpbd};

// 1 cm above the top, 2 mm into it by 1 s; at 1.5 s `jump_ms` ticks `jump_m` below the top
// (the device passes through the object: the reading check accepts it once 10 m/s could have
// made the move); back 2 mm in until 2 s; lifted to 1 cm above over 0.4 s and held 1 s.
Trajectory jump_through(const Vec3& top, double jump_m, int jump_ms) {
    Trajectory t;
    for (int k = 0; k <= 3400; ++k) {
        const double s = 1e-3 * k;
        double y = top.y() + 0.01 - 0.012 * std::min(s, 1.0);
        if (k >= 1500 && k < 1500 + jump_ms) y = top.y() - jump_m;
        if (s > 2.0) y = top.y() - 0.002 + 0.012 * std::min((s - 2.0) / 0.4, 1.0);
        t.time_s.push_back(s);
        t.position_m.push_back(Vec3(top.x(), y, top.z()));
    }
    return t;
}

// `path` played on `world` with the coupling `kind` and `tool` for `seconds`: every tick, and
// how often the proxy (or the tool's proxy) was released.
struct Played {
    std::vector<TickRecord> ticks;
    long escapes = 0;
};
Played play(World& world, const Trajectory& path, CouplingDesc::Kind kind, const ToolDesc& tool, double seconds) {
    TrajectoryDevice device(path, virtual_capabilities("jump"));
    SessionSettings ss;
    ss.coupling.kind = kind;
    ss.tool = tool;
    HapticSession session(world, device, ss);
    Played p;
    session.run_lockstep(seconds, &p.ticks);
    p.escapes = session.tool_proxy() ? session.tool_proxy()->escapes() : session.proxy().escapes();
    return p;
}

struct Lift {
    double free_since_s = -1.0;   ///< first tick of the final lift with the device 1 mm clear of the rest top
    double quiet_after_s = -1.0;  ///< from then, when |F| fell below 0.05 N for good
    double final_force_N = 0.0;
    long escapes = 0;
};

Lift run_jump(const char* scene, CouplingDesc::Kind kind, double jump_m, int jump_ms) {
    World world = make_world(find_scene(scene), true);
    const Vec3 top = top_of(world.objects.front().model);
    const Played played = play(world, jump_through(top, jump_m, jump_ms), kind, ToolDesc{}, 3.4);
    const std::vector<TickRecord>& ticks = played.ticks;
    const double proxy_radius_m = CouplingDesc{}.proxy_radius_m;
    Lift l;
    for (const TickRecord& t : ticks) {
        if (t.time_s < 2.0) continue;
        const bool clear = t.device_m.y() > top.y() + proxy_radius_m + 1e-3;
        if (clear && l.free_since_s < 0.0) l.free_since_s = t.time_s;
        if (l.free_since_s >= 0.0 && t.force_N.norm() >= 0.05) l.quiet_after_s = -1.0;
        if (l.free_since_s >= 0.0 && t.force_N.norm() < 0.05 && l.quiet_after_s < 0.0) l.quiet_after_s = t.time_s;
    }
    l.final_force_N = ticks.back().force_N.norm();
    l.escapes = played.escapes;
    return l;
}

TEST(StrandedProxy, AfterAJumpThroughTheObjectTheForceFallsWithin50msOfTheLift) {
    // 5 cm for 20 ms and 10 cm for 10 ms: the device ends below the 2 cm paper box (or deep in
    // the bunny), the proxy follows it through, then is held on the far side when the device
    // comes back. The force-based coupling diverges on the paper box by design (the paper's
    // baseline: docs/experiment.md); the physics guard holds it there.
    struct Case {
        const char* scene;
        CouplingDesc::Kind kind;
    };
    const Case cases[] = {{"paper-box", CouplingDesc::Kind::ForceBased}, {"paper-box", CouplingDesc::Kind::HapticConstraint},
                          {"paper-box", CouplingDesc::Kind::Xpbd},
                          {"bunny", CouplingDesc::Kind::ForceBased}, {"bunny", CouplingDesc::Kind::HapticConstraint},
                          {"bunny", CouplingDesc::Kind::Xpbd}};
    for (const auto& [jump_m, jump_ms] : {std::pair{0.05, 20}, std::pair{0.1, 10}}) {
        for (const Case& c : cases) {
            SCOPED_TRACE(std::string(c.scene) + " " + to_string(c.kind) + " jump " + std::to_string(jump_m));
            const Lift l = run_jump(c.scene, c.kind, jump_m, jump_ms);
            ASSERT_GE(l.free_since_s, 0.0);
            ASSERT_GE(l.quiet_after_s, 0.0) << "the force never fell below 0.05 N after the lift";
            EXPECT_LE(l.quiet_after_s - l.free_since_s, 0.05);
            EXPECT_LT(l.final_force_N, 0.05);
        }
    }
    // the haptic constraint's proxy was stranded under the box and released
    EXPECT_GE(run_jump("paper-box", CouplingDesc::Kind::HapticConstraint, 0.05, 20).escapes, 1);
}

TEST(StrandedProxy, AnOrdinaryPressIsNeverReleased) {
    for (const CouplingDesc::Kind kind : kCouplings) {
        World world = make_world(find_scene("bunny"), true);
        TrajectoryDevice device(make_press_trajectory(top_of(world.objects.front().model), 0.004),
                                virtual_capabilities("press"));
        SessionSettings ss;
        ss.coupling.kind = kind;
        HapticSession session(world, device, ss);
        session.run_lockstep(device.trajectory().time_s.back());
        EXPECT_EQ(session.proxy().escapes(), 0) << to_string(kind);
    }
}

TEST(StrandedProxy, ALiveCouplingChangeKeepsTheContacts) {
    World world = make_world(find_scene("paper-box"), true);
    const Trajectory press = make_press_trajectory(top_of(world.objects.front().model), 0.003);
    TrajectoryDevice device(press, virtual_capabilities("press"));
    SessionSettings ss;
    ss.coupling.kind = CouplingDesc::Kind::HapticConstraint;
    HapticSession session(world, device, ss);
    session.run_lockstep(1.5);  // pressing 3 mm in
    ASSERT_TRUE(session.proxy().in_contact());
    const Vec3 before = session.force_N();
    ASSERT_GT(before.norm(), 0.1);
    for (const CouplingDesc::Kind kind : kCouplings) {
        CouplingDesc c = ss.coupling;
        c.kind = kind;
        c.k_c = 0.3;
        c.proxy_radius_m = 1.2e-3;
        session.set_coupling(c);
        EXPECT_TRUE(session.proxy().in_contact()) << to_string(kind);
        const TickRecord next = session.tick(session.time_s() + session.tick_period_s());
        EXPECT_TRUE(next.contact) << to_string(kind);
        // the proxy is still on the surface: the force changes by the radius change at most
        EXPECT_GT(next.force_N.norm(), 0.5 * before.norm()) << to_string(kind);
    }
}

// A stranded tool (issue 17): the device presses a capsule 2 mm into the paper box, then
// jumps through the box and stays 4 cm below its top (outside it, the whole capsule clear).
// The tool's proxy is held on the top by its contacts; its coupling would pull the user up
// into the box at the clamp for as long as the device stays. Released after 10 ms, the force
// falls below 0.05 N within 50 ms of the device's pose coming clear, and stays there.
struct ToolJump {
    double clear_since_s = -1.0;  ///< first tick with the device 4 cm below the top
    double quiet_after_s = -1.0;  ///< from then, when |F| fell below 0.05 N for good
    double pull_N = 0.0;          ///< the largest |F| before the release
    long escapes = 0;
};

ToolJump run_tool_jump(CouplingDesc::Kind kind) {
    World world = make_world(find_scene("paper-box"), true);
    const Vec3 top = top_of(world.objects.front().model);
    Trajectory t;
    for (int k = 0; k <= 2500; ++k) {
        const double s = 1e-3 * k;
        const double y = k < 1500 ? top.y() + 0.01 - 0.012 * std::min(s, 1.0) : top.y() - 0.04;
        t.time_s.push_back(s);
        t.position_m.push_back(Vec3(top.x(), y, top.z()));
    }
    const Played played = play(world, t, kind, builtin_capsule(), 2.5);
    ToolJump j;
    for (const TickRecord& r : played.ticks) {
        if (r.time_s < 1.5) continue;
        if (r.device_m.y() < top.y() - 0.035 && j.clear_since_s < 0.0) j.clear_since_s = r.time_s;
        if (j.clear_since_s < 0.0) continue;
        if (r.force_N.norm() >= 0.05) j.quiet_after_s = -1.0;
        if (r.force_N.norm() < 0.05 && j.quiet_after_s < 0.0) j.quiet_after_s = r.time_s;
        if (j.quiet_after_s < 0.0) j.pull_N = std::max(j.pull_N, r.force_N.norm());
    }
    j.escapes = played.escapes;
    return j;
}

// (The haptic constraint only: XPBD for a tool lets its 12 N pull fold the box's top down
// through its held bottom to the device, so the device's pose ends inside the folded surface
// and nothing is stranded; docs/hardcases.md, "Found, not held yet".)
TEST(StrandedProxy, AStrandedToolIsReleasedAndTheForceFallsWithin50ms) {
    const ToolJump j = run_tool_jump(CouplingDesc::Kind::HapticConstraint);
    ASSERT_GE(j.clear_since_s, 0.0);
    ASSERT_GE(j.quiet_after_s, 0.0) << "the force never fell below 0.05 N with the device below the box";
    EXPECT_LE(j.quiet_after_s - j.clear_since_s, 0.05);
    EXPECT_GT(j.pull_N, 1.0) << "stranded: the coupling pulled up into the box until the release";
    EXPECT_EQ(j.escapes, 1);
}

// A tool that is not stranded is not released: pressed 2 mm into the box's top and slid off its
// side (the device carried 3 cm sideways in 1 s, then down beside the box), then jerked 6 mm up
// in one tick in the air there. The proxy, which moves at most 2 mm a tick, is away from the
// device's clear pose for two ticks after the jerk: a release after 1 tick would take it (seen),
// the 10 ms one does not. Every coupling.
TEST(StrandedProxy, AToolSlidOffTheEdgeAndJerkedInTheAirIsNotReleased) {
    for (const CouplingDesc::Kind kind : {CouplingDesc::Kind::HapticConstraint, CouplingDesc::Kind::Xpbd}) {
        World world = make_world(find_scene("paper-box"), true);
        const Vec3 top = top_of(world.objects.front().model);
        Trajectory t;
        for (int k = 0; k <= 3000; ++k) {
            const double s = 1e-3 * k;
            const double x = 0.03 * std::clamp(s - 1.0, 0.0, 1.0);
            const double y = 0.01 - 0.012 * std::min(s, 1.0) - 0.01 * std::clamp(s - 2.0, 0.0, 0.5) + (k >= 2700 ? 0.006 : 0.0);
            t.time_s.push_back(s);
            t.position_m.push_back(top + Vec3(x, y, 0.0));
        }
        const Played p = play(world, t, kind, builtin_capsule(), 3.0);
        EXPECT_EQ(p.escapes, 0) << to_string(kind);
        EXPECT_LT(p.ticks.back().force_N.norm(), 0.05) << to_string(kind) << ": off the box, nothing is felt";
    }
}

// A tool that presses is never released: the capsule pressed into the box and the bunny.
TEST(StrandedProxy, AnOrdinaryToolPressIsNeverReleased) {
    for (const char* scene : {"paper-box", "bunny"})
        for (const CouplingDesc::Kind kind : kCouplings) {
            World world = make_world(find_scene(scene), true);
            TrajectoryDevice device(make_press_trajectory(top_of(world.objects.front().model), 0.004),
                                    virtual_capabilities("press"));
            SessionSettings ss;
            ss.coupling.kind = kind;
            ss.tool = builtin_capsule();
            HapticSession session(world, device, ss);
            session.run_lockstep(device.trajectory().time_s.back());
            EXPECT_EQ(session.tool_proxy()->escapes(), 0) << scene << " " << to_string(kind);
        }
}

}  // namespace
}  // namespace oph::haptics
