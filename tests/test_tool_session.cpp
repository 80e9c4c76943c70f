// A 6-DOF tool in a haptic session on the paper's deformable box (force-based coupling): one
// sphere on the grip is the 3-DOF path exactly; levered off-centre, the torque is r × F of
// its contacts' shares; a coupling a tool cannot use yet is refused by name. The device is a
// scripted pose. (The flat, centred and turned presses are tested on a still box in
// test_tool_proxy.cpp; on this deforming box the capsule does not stay level: docs/tools.md.)
#include <gtest/gtest.h>

#include <functional>

#include "engine/mirror.hpp"
#include "engine/scenes.hpp"
#include "haptics/devices/device_request.hpp"
#include "haptics/devices/scripted_pose_device.hpp"
#include "haptics/devices/trajectory_device.hpp"
#include "haptics/session/session.hpp"

namespace oph::haptics {
namespace {

// A scripted grip pose that stores the wrench it is asked for.
class PoseDevice final : public Device {
public:
    PoseDevice(std::function<Vec3(double)> position, std::function<Quat(double)> orientation)
        : inner_(std::move(position), std::move(orientation), caps()) {}
    const DeviceCapabilities& capabilities() const override { return inner_.capabilities(); }
    DeviceSample read(double t) override { return inner_.read(t); }
    void set_force(const Vec3& f) override { set_wrench(f, Vec3::Zero()); }
    void set_wrench(const Vec3& f, const Vec3& tau) override {
        inner_.set_wrench(f, tau);
        force_N = inner_.force_N;
        torque_Nm = inner_.torque_Nm;
    }
    Vec3 force_N = Vec3::Zero(), torque_Nm = Vec3::Zero();

private:
    static DeviceCapabilities caps() {
        DeviceCapabilities c;
        c.name = "scripted pose";
        c.workspace_m = {Vec3::Constant(-1.0), Vec3::Constant(1.0)};
        c.max_torque_Nm = 1.0;
        return c;
    }
    ScriptedPoseDevice inner_;
};

double ramp(double t, double t0, double t1) { return std::clamp((t - t0) / (t1 - t0), 0.0, 1.0); }

ToolDesc capsule(const Vec3& a, const Vec3& b, double r) {
    ToolDesc t;
    t.name = "test capsule";
    t.parts.push_back({a, b, r});
    return t;
}

SessionSettings force_coupling(const ToolDesc& tool, CouplingDesc::Kind kind = CouplingDesc::Kind::ForceBased) {
    SessionSettings s;
    s.coupling.kind = kind;
    s.coupling.k_f_N_per_m = 300.0;
    s.coupling.k_t_Nm_per_rad = 0.1;
    s.tool = tool;
    return s;
}

TEST(ToolSession, OneSphereOnTheGripIsTheThreeDofPathExactly) {
    World w1 = make_world(find_scene("paper-box"), true), w2 = make_world(find_scene("paper-box"), true);
    const Trajectory press = make_press_trajectory(top_of(w1.objects.front().model), 0.004);
    TrajectoryDevice d1(press, virtual_capabilities("press")), d2(press, virtual_capabilities("press"));
    ToolDesc one;
    one.parts.push_back({Vec3::Zero(), Vec3::Zero(), 0.002});
    SessionSettings as_tool = force_coupling(one), as_sphere = force_coupling(ToolDesc{});
    as_sphere.coupling.proxy_radius_m = 0.002;
    as_tool.coupling.proxy_radius_m = 0.0005;  // the tool's own radius wins
    HapticSession s1(w1, d1, as_tool), s2(w2, d2, as_sphere);
    std::vector<TickRecord> r1, r2;
    s1.run_lockstep(3.0, &r1);
    s2.run_lockstep(3.0, &r2);
    ASSERT_EQ(r1.size(), r2.size());
    int touching = 0;
    for (std::size_t i = 0; i < r1.size(); ++i) {
        ASSERT_EQ(r1[i].force_N, r2[i].force_N) << i;
        ASSERT_EQ(r1[i].proxy_m, r2[i].proxy_m) << i;
        ASSERT_EQ(r1[i].torque_Nm, Vec3::Zero());
        touching += r1[i].contact ? 1 : 0;
    }
    EXPECT_GT(touching, 1000);
    EXPECT_EQ(s1.proxy().settings().radius_m, 0.002);
}

// The paper box placed with its mirror planes kept (PlacementSettings::mirror_axes): a capsule
// pressed flat and centred onto it, straight down, feels no torque with any coupling, to
// round-off, at every tick of the press and the hold. (The default placement is not symmetric:
// there the same press tilts the capsule by about 12 mrad, 1.2 mN m; docs/tools.md.)
TEST(ToolSession, ACapsulePressedFlatAndCentredOnTheMirroredPaperBoxFeelsNoTorque) {
    for (const auto kind : {CouplingDesc::Kind::ForceBased, CouplingDesc::Kind::HapticConstraint, CouplingDesc::Kind::Xpbd}) {
        Scene scene = find_scene("paper-box");
        scene.objects.front().placement.mirror_axes = kMirrorX | kMirrorZ;
        World world = make_world(scene, true);
        const double r = 0.003, top = top_of(world.objects.front().model).y();
        const Vec3 above(0, top + r + 0.004, 0), pressed(0, top + r - 0.002, 0);
        PoseDevice device([=](double t) { return above + ramp(t, 0.1, 1.0) * (pressed - above); },
                          [](double) { return Quat::Identity(); });
        HapticSession session(world, device, force_coupling(capsule(Vec3(-0.015, 0, 0), Vec3(0.015, 0, 0), r), kind));
        std::vector<TickRecord> ticks;
        session.run_lockstep(2.5, &ticks);
        double max_torque = 0.0, max_force = 0.0;
        for (const TickRecord& t : ticks) {
            max_torque = std::max(max_torque, t.torque_Nm.norm());
            max_force = std::max(max_force, t.force_N.norm());
        }
        EXPECT_GT(max_force, 0.05) << to_string(kind);
        // N m: a lever under 1e-12 m at these forces, round-off (|F| x 1 cm is about 3e-3 N m;
        // the default placement gives 1.2e-3)
        EXPECT_LT(max_torque, 1e-13) << to_string(kind);
    }
}

// The box's top is y = top, x and z in [-1, 1] cm. A capsule of radius r pressed `depth` below
// resting, its grip at `grip_x`, the pose turned by `turn` (rad, about z) from t = 1.5 s.
struct Press {
    Vec3 force = Vec3::Zero(), torque = Vec3::Zero();
    ContactMessage contact;
    Vec3 device = Vec3::Zero();
};
Press press_capsule(const ToolDesc& tool, double r, double grip_x, double depth, double turn, double seconds = 2.5,
                    CouplingDesc::Kind kind = CouplingDesc::Kind::ForceBased) {
    World world = make_world(find_scene("paper-box"), true);
    const double top = top_of(world.objects.front().model).y();
    const Vec3 above(grip_x, top + r + 0.004, 0.0), pressed(grip_x, top + r - depth, 0.0);
    PoseDevice device([=](double t) { return above + ramp(t, 0.1, 1.0) * (pressed - above); },
                      [=](double t) { return quat_exp(Vec3(0, 0, turn * ramp(t, 1.5, 2.0))); });
    HapticSession session(world, device, force_coupling(tool, kind));
    session.run_lockstep(seconds);
    Press p;
    p.force = device.force_N;
    p.torque = device.torque_Nm;
    p.contact = session.last_contact();
    p.device = pressed;
    return p;
}

TEST(ToolSession, ACapsuleLeveredOffCentreFeelsTheTorqueOfItsContacts) {
    // grip beyond the edge x = 1 cm, the capsule reaching back over the top
    const double r = 0.002;
    const Press p = press_capsule(capsule(Vec3(0, 0, 0), Vec3(-0.02, 0, 0), r), r, 0.015, 0.003, 0.0);
    ASSERT_GT(p.force.norm(), 0.1);
    Vec3 r_cross_f = Vec3::Zero(), sum = Vec3::Zero();
    for (int i = 0; i < p.contact.tool_contacts; ++i) {
        const ToolContactShare& c = p.contact.tool[static_cast<std::size_t>(i)];
        r_cross_f += (c.point_m - p.device).cross(c.force_N);
        sum += c.force_N;
    }
    EXPECT_LT((sum - p.force).norm(), 1e-12);
    ASSERT_GT(r_cross_f.norm(), 1e-3);
    EXPECT_LT((p.torque - r_cross_f).norm(), 0.01 * r_cross_f.norm()) << p.torque.transpose() << " vs " << r_cross_f.transpose();
}

TEST(ToolSession, ACapsuleLeveredOffCentreUnderTheConstraintCouplingsFeelsTheTorqueOfItsContacts) {
    const double r = 0.002;
    for (const auto kind : {CouplingDesc::Kind::HapticConstraint, CouplingDesc::Kind::Xpbd}) {
        const Press p = press_capsule(capsule(Vec3(0, 0, 0), Vec3(-0.02, 0, 0), r), r, 0.015, 0.003, 0.0, 2.5, kind);
        ASSERT_GT(p.force.norm(), 0.02) << to_string(kind);
        Vec3 r_cross_f = Vec3::Zero();
        for (int i = 0; i < p.contact.tool_contacts; ++i) {
            const ToolContactShare& c = p.contact.tool[static_cast<std::size_t>(i)];
            r_cross_f += (c.point_m - p.device).cross(c.force_N);
        }
        ASSERT_GT(r_cross_f.norm(), 1e-4) << to_string(kind);
        EXPECT_LT((p.torque - r_cross_f).norm(), 0.01 * r_cross_f.norm()) << to_string(kind);
    }
}

// Ten seconds of pressing, turning and sliding a capsule over the box with each constraint
// coupling (the passivity controller off): the observer (energy the user put in, force and
// torque) never goes negative, and no part of the tool ends inside the surface beyond the
// skin. (The force-based coupling is the paper's baseline: on this 8 g box it diverges, 886
// guard restores and 3.3 mm inside, as its 3-DOF form does; docs/experiment.md.)
TEST(ToolSession, TenSecondsOfPressingTurningAndSlidingStayPassiveAndOutside) {
    for (const CouplingDesc::Kind kind : {CouplingDesc::Kind::HapticConstraint, CouplingDesc::Kind::Xpbd}) {
        SCOPED_TRACE(to_string(kind));
        World world = make_world(find_scene("paper-box"), true);
        const double r = 0.003, top = top_of(world.objects.front().model).y();
        PoseDevice device(
            [=](double t) {
                const double depth = 0.002 * ramp(t, 0.2, 1.5);
                return Vec3(0.004 * std::sin(0.9 * t), top + r + 0.004 - 0.004 * ramp(t, 0.0, 1.0) - depth, 0.003 * std::sin(1.3 * t));
            },
            [](double t) { return quat_exp(Vec3(0.1 * std::sin(0.7 * t), 0.3 * std::sin(0.5 * t), 0.2 * std::sin(1.1 * t))); });
        SessionSettings ss = force_coupling(capsule(Vec3(-0.008, 0, 0), Vec3(0.008, 0, 0), r), kind);
        ss.passivity.enabled = false;  // the coupling's own passivity, not the controller's
        HapticSession session(world, device, ss);
        std::vector<TickRecord> ticks;
        session.run_lockstep(10.0, &ticks);
        double min_energy = 0.0, deepest = 1.0, max_torque = 0.0;
        int touching = 0;
        for (const TickRecord& t : ticks) {
            min_energy = std::min(min_energy, t.passivity_energy_J);
            deepest = std::min(deepest, t.penetration_m);
            max_torque = std::max(max_torque, t.torque_Nm.norm());
            touching += t.contact ? 1 : 0;
            ASSERT_TRUE(t.force_N.allFinite() && t.torque_Nm.allFinite());
        }
        EXPECT_GT(touching, 5000);
        EXPECT_GT(max_torque, 1e-3);
        EXPECT_GE(min_energy, 0.0);
        EXPECT_GE(deepest, -1e-5);  // within a skin
        EXPECT_EQ(session.guard_restores(), 0);
    }
}

TEST(ToolSession, AToolThatCannotBeHeldIsRefusedByField) {
    World world = make_world(find_scene("paper-box"), true);
    PoseDevice device([](double) { return Vec3(0, 0.05, 0); }, [](double) { return Quat::Identity(); });
    SessionSettings s = force_coupling(capsule(Vec3::Zero(), Vec3(0.01, 0, 0), -0.001));
    try {
        HapticSession session(world, device, s);
        FAIL() << "accepted";
    } catch (const std::exception& e) {
        EXPECT_NE(std::string(e.what()).find("parts[0].radius_m = -0.001"), std::string::npos) << e.what();
    }
    s = force_coupling(builtin_capsule());
    s.coupling.max_torque_Nm = 0.0;
    EXPECT_THROW(HapticSession(world, device, s), std::exception);
}

}  // namespace
}  // namespace oph::haptics
