// The haptic constraint and XPBD for a tool (haptics/coupling/haptic_constraint.hpp, docs/tools.md
// T1-T7): one contact of a sphere on the grip is today's 3-DOF constraint, to round-off; a
// pure turn of the device pushes the contact by k_r of the turn's displacement in a step with
// nothing else in the way, as the 3-DOF constraint closes k_c of its gap.
#include <gtest/gtest.h>

#include <algorithm>

#include "engine/scenes.hpp"
#include "engine/world.hpp"
#include "haptics/coupling/haptic_constraint.hpp"

namespace oph::haptics {
namespace {

struct TopContact {
    int triangle = -1;
    Vec3 bary = Vec3::Constant(1.0 / 3.0);
    Vec3 point = Vec3::Zero();
};

// A triangle of the box's top face and its centroid.
TopContact top_contact(const Model& m) {
    double top = -1e9;
    for (const Vec3& v : m.rest_surface.positions) top = std::max(top, v.y());
    for (std::size_t t = 0; t < m.rest_surface.triangles.size(); ++t) {
        const auto& tri = m.rest_surface.triangles[t];
        bool on_top = true;
        Vec3 c = Vec3::Zero();
        for (int k = 0; k < 3; ++k) {
            on_top = on_top && m.rest_surface.positions[tri[k]].y() > top - 1e-9;
            c += m.rest_surface.positions[tri[k]] / 3.0;
        }
        if (on_top) return {static_cast<int>(t), Vec3::Constant(1.0 / 3.0), c};
    }
    return {};
}

// A contact message at the top contact with the proxy `lift_m` above its point and the device
// `device_offset_m` from the proxy.
ContactMessage message_at(const TopContact& tc, double lift_m, const Vec3& device_offset_m) {
    ContactMessage msg;
    msg.contact = true;
    msg.triangle = tc.triangle;
    msg.barycentric = tc.bary;
    msg.point_m = tc.point;
    msg.proxy_m = tc.point + Vec3(0, lift_m, 0);
    msg.device_m = msg.proxy_m + device_offset_m;
    return msg;
}

// Runs a coupling's hook for n_s iterations on the rest state's prediction.
Predicted project(const Model& m, const State& s, Coupling& coupling, const CouplingDesc& desc, const ContactMessage& msg) {
    Predicted pred{s.position_m, s.orientation};
    StepInput in;
    coupling.prepare(m, desc, msg, in);
    EXPECT_NE(in.hook.project, nullptr);
    for (int it = 0; it < m.solver.iterations; ++it) in.hook.project(in.hook.user, m, s, pred, it, m.solver.iterations);
    return pred;
}

TEST(ToolConstraint, OneSphereOnTheGripIsTheThreeDofConstraint) {
    World world = make_world(find_scene("paper-box"), true);
    const Model& m = world.objects.front().model;
    const State& s = world.objects.front().state;
    const TopContact tc = top_contact(m);
    ASSERT_GE(tc.triangle, 0);
    const ContactMessage sphere = message_at(tc, 0.002, Vec3(0.0003, -0.0015, 0.0001));  // in, and a little across
    ContactMessage tool = sphere;
    tool.tool_contacts = 1;
    tool.tool[0] = {tc.triangle, tc.bary, tc.point, sphere.proxy_m, 1.0, Vec3::Zero()};
    tool.proxy_orientation = tool.device_orientation = quat_exp(Vec3(0.3, -0.2, 0.5));  // turned alike: no turn
    for (const auto kind : {CouplingDesc::Kind::HapticConstraint, CouplingDesc::Kind::Xpbd}) {
        CouplingDesc desc;
        desc.kind = kind;
        auto a = coupling_info(kind).make(m), b = coupling_info(kind).make(m);
        const Predicted p3 = project(m, s, *a, desc, sphere);
        const Predicted p6 = project(m, s, *b, desc, tool);
        double moved = 0.0, worst = 0.0, worst_q = 0.0;
        for (std::size_t i = 0; i < p3.position_m.size(); ++i) {
            moved = std::max(moved, (p3.position_m[i] - s.position_m[i]).norm());
            worst = std::max(worst, (p3.position_m[i] - p6.position_m[i]).norm());
            worst_q = std::max(worst_q, p3.orientation[i].angularDistance(p6.orientation[i]));
        }
        EXPECT_GT(moved, 1e-5) << to_string(kind);
        EXPECT_LT(worst, 1e-15) << to_string(kind);
        EXPECT_LT(worst_q, 1e-12) << to_string(kind);
    }
}

TEST(ToolConstraint, APureTurnPushesTheContactByKrOfItsDisplacement) {
    World world = make_world(find_scene("paper-box"), true);
    const Model& m = world.objects.front().model;
    const State& s = world.objects.front().state;
    const TopContact tc = top_contact(m);
    // the contact 8 mm from the grip along x; the device turned about z so that point goes down
    const Vec3 axis_point = tc.point + Vec3(0, 0.002, 0);
    const Vec3 grip = axis_point - Vec3(-0.008, 0, 0);
    ContactMessage msg;
    msg.contact = true;
    msg.triangle = tc.triangle;
    msg.barycentric = tc.bary;
    msg.point_m = tc.point;
    msg.proxy_m = msg.device_m = grip;
    msg.tool_contacts = 1;
    msg.tool[0] = {tc.triangle, tc.bary, tc.point, axis_point, 1.0, Vec3::Zero()};
    const double angle = 0.05;
    msg.device_orientation = quat_exp(Vec3(0, 0, angle));
    const Vec3 arm = axis_point - grip;
    const Vec3 rho = msg.device_orientation * arm - arm;  // ρ: down and a little in
    ASSERT_LT(rho.y(), 0.0);
    for (const double k_r : {0.2, 0.6}) {
        CouplingDesc desc;
        desc.kind = CouplingDesc::Kind::HapticConstraint;
        desc.k_r = k_r;
        auto c = coupling_info(desc.kind).make(m);
        const Predicted p = project(m, s, *c, desc, msg);
        const ContactBinding b = bind_contact(m, tc.triangle, tc.bary);
        const Vec3 moved = bound_point(b, p) - bound_point(b, s);
        // each iteration moves the bound point by W = Σ w_p² of k_r' of what is left (as the
        // 3-DOF constraint moves it by W k' d): after n_s, 1 - (1 - W k_r')^n_s of ρ, to first
        // order in the particles' turns (the translational part has nothing to do)
        double w = 0.0;
        for (int j = 0; j < b.count; ++j) w += b.weight[j] * b.weight[j];
        const int n = m.solver.iterations;
        const double closed = 1.0 - std::pow(1.0 - w * linearised_stiffness(k_r, n), n);
        // along ρ; P16-P17 also slide each particle's contact point across n (as the 3-DOF
        // constraint does), which the translational part then partly takes back: within 5 %
        const double along = moved.dot(rho.normalized());
        EXPECT_NEAR(along, closed * rho.norm(), 0.05 * closed * rho.norm()) << k_r << ": " << moved.transpose();
        EXPECT_GT(closed, 0.25 * k_r);
    }
}

// Contacts that share particles are projected at once (Jacobi, ToolPushes): the order they come
// in does not matter, and one that barely touches a particle barely moves it.
TEST(ToolConstraint, TheContactsOrderDoesNotMatterAndABarelyBoundContactBarelyCounts) {
    World world = make_world(find_scene("paper-box"), true);
    const Model& m = world.objects.front().model;
    const State& s = world.objects.front().state;
    const TopContact tc = top_contact(m);
    const auto& tri = m.rest_surface.triangles[static_cast<std::size_t>(tc.triangle)];
    // three contacts on one triangle (they share its particles), each pushed in a little
    ContactMessage msg = message_at(tc, 0.003, Vec3(0.0002, -0.001, 0.0));
    msg.tool_contacts = 3;
    const Vec3 bary[3] = {Vec3(0.6, 0.2, 0.2), Vec3(0.2, 0.6, 0.2), Vec3(0.2, 0.2, 0.6)};
    for (int i = 0; i < 3; ++i) {
        Vec3 p = Vec3::Zero();
        for (int k = 0; k < 3; ++k) p += bary[i][k] * m.rest_surface.positions[tri[k]];
        msg.tool[static_cast<std::size_t>(i)] = {tc.triangle, bary[i], p, p + Vec3(0, 0.003, 0), 1.0 / 3.0, Vec3::Zero()};
    }
    ContactMessage reversed = msg;
    std::reverse(reversed.tool.begin(), reversed.tool.begin() + 3);
    for (const auto kind : {CouplingDesc::Kind::HapticConstraint, CouplingDesc::Kind::Xpbd}) {
        CouplingDesc desc;
        desc.kind = kind;
        auto a = coupling_info(kind).make(m), b = coupling_info(kind).make(m);
        const Predicted p1 = project(m, s, *a, desc, msg), p2 = project(m, s, *b, desc, reversed);
        double moved = 0.0, worst = 0.0;
        for (std::size_t i = 0; i < p1.position_m.size(); ++i) {
            moved = std::max(moved, (p1.position_m[i] - s.position_m[i]).norm());
            worst = std::max(worst, (p1.position_m[i] - p2.position_m[i]).norm());
        }
        EXPECT_GT(moved, 1e-5) << to_string(kind);
        EXPECT_LT(worst, 1e-17) << to_string(kind);  // a few ulps of 1 cm: the sums' order only
    }
    // a fourth contact at a corner with 1e-12 of its weight on the two other corners: the pushes
    // move by about that fraction, not by the quarter a plain mean over contacts would take
    ContactMessage plus = msg;
    plus.tool_contacts = 4;
    plus.tool[3] = plus.tool[0];
    plus.tool[3].barycentric = Vec3(1.0 - 2e-12, 1e-12, 1e-12);
    ContactMessage corner = msg;
    corner.tool_contacts = 4;
    corner.tool[3] = plus.tool[3];
    corner.tool[3].barycentric = Vec3(1.0, 0.0, 0.0);
    CouplingDesc desc;
    desc.kind = CouplingDesc::Kind::HapticConstraint;
    auto a = coupling_info(desc.kind).make(m), b = coupling_info(desc.kind).make(m);
    const Predicted p1 = project(m, s, *a, desc, plus), p2 = project(m, s, *b, desc, corner);
    double worst = 0.0;
    for (std::size_t i = 0; i < p1.position_m.size(); ++i) worst = std::max(worst, (p1.position_m[i] - p2.position_m[i]).norm());
    EXPECT_LT(worst, 1e-13);
}

}  // namespace
}  // namespace oph::haptics
