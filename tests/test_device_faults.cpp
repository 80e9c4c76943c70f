// Device faults in the 1 kHz tick: a reading that is not finite, absurdly far, or a jump no
// hand makes in one tick is refused and counted, the last accepted reading held; nothing
// non-finite reaches the proxy, the coupling or the model, with every coupling.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "haptics/devices/device_request.hpp"
#include "haptics/devices/trajectory_device.hpp"
#include "haptics/session/session.hpp"

namespace oph::haptics {
namespace {

/// Plays a press, but at the ticks in [bad_from_s, bad_to_s) reads `bad` instead.
class GlitchingDevice final : public Device {
public:
    GlitchingDevice(Trajectory path, Vec3 bad, double bad_from_s, double bad_to_s)
        : inner_(std::move(path), virtual_capabilities("glitching press")), bad_(bad), from_(bad_from_s), to_(bad_to_s) {}
    const DeviceCapabilities& capabilities() const override { return inner_.capabilities(); }
    DeviceSample read(double t) override {
        DeviceSample s = inner_.read(t);
        if (t >= from_ && t < to_) s.position_m = bad_;
        return s;
    }
    void set_force(const Vec3& f) override {
        finite_forces_ = finite_forces_ && f.allFinite();
        inner_.set_force(f);
    }
    bool finite_forces() const { return finite_forces_; }

private:
    TrajectoryDevice inner_;
    Vec3 bad_;
    double from_, to_;
    bool finite_forces_ = true;
};

struct FaultRun {
    long rejected = 0;
    bool finite = true;
    double max_force_N = 0.0;
};

FaultRun run_with(CouplingDesc::Kind kind, const Vec3& bad, double from_s, double to_s) {
    World world = make_world(find_scene("paper-box"), true);
    const Vec3 top = top_of(world.objects.front().model);
    // 1 cm above the top, down to 3 mm inside over 1 s, hold
    Trajectory path = make_press_trajectory(top, 0.003);
    GlitchingDevice device(path, bad, from_s, to_s);
    SessionSettings ss;
    ss.coupling.kind = kind;
    HapticSession session(world, device, ss);
    std::vector<TickRecord> records;
    session.run_lockstep(path.time_s.back(), &records);
    FaultRun r;
    r.finite = all_finite(world.objects.front().state) && device.finite_forces();
    for (const TickRecord& t : records) {
        r.rejected += t.reading_rejected ? 1 : 0;
        r.finite = r.finite && t.force_N.allFinite() && t.proxy_m.allFinite() && t.device_m.allFinite();
        r.max_force_N = std::max(r.max_force_N, t.force_N.norm());
    }
    return r;
}

TEST(DeviceFaults, NonFiniteAndAbsurdReadingsAreHeldAndCountedWithEveryCoupling) {
    const double inf = std::numeric_limits<double>::infinity();
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const Vec3 bads[] = {Vec3(0.0, inf, 0.0), Vec3(nan, 0.0, 0.0), Vec3(0.0, -inf, nan), Vec3(1e30, 1e30, 1e30)};
    for (const CouplingDesc::Kind kind :
         {CouplingDesc::Kind::ForceBased, CouplingDesc::Kind::HapticConstraint, CouplingDesc::Kind::Xpbd}) {
        for (const Vec3& bad : bads) {
            SCOPED_TRACE(std::string(to_string(kind)) + " bad reading " + std::to_string(bad.x()));
            // ten ticks in the middle of the press, in contact
            const FaultRun r = run_with(kind, bad, 1.5, 1.5099);
            EXPECT_TRUE(r.finite);
            EXPECT_EQ(r.rejected, 10);
            EXPECT_LE(r.max_force_N, 20.0 + 1e-9);
        }
    }
}

TEST(DeviceFaults, AJumpNoHandMakesIsRefusedUntilTheTimeForItHasPassed) {
    // 10 cm below the box for 3 ticks: at 10 m/s a hand needs 10 ms for that, so all three are
    // refused and the proxy never sees the jump
    World world = make_world(find_scene("paper-box"), true);
    const Vec3 top = top_of(world.objects.front().model);
    const FaultRun glitch = run_with(CouplingDesc::Kind::HapticConstraint, top - Vec3(0.0, 0.1, 0.0), 1.5, 1.5029);
    EXPECT_TRUE(glitch.finite);
    EXPECT_EQ(glitch.rejected, 3);
    // a move that lasts (the device really is 10 cm away from then on) is accepted once 10 m/s
    // could have made it: after about 10 ms, so at most 10 ticks are held
    const FaultRun moved = run_with(CouplingDesc::Kind::HapticConstraint, top + Vec3(0.1, 0.0, 0.0), 1.5, 1e9);
    EXPECT_TRUE(moved.finite);
    EXPECT_GE(moved.rejected, 9);
    EXPECT_LE(moved.rejected, 10);
}

TEST(DeviceFaults, ANonFiniteFirstReadingRefusesTheSession) {
    World world = make_world(find_scene("paper-box"), true);
    GlitchingDevice device(make_press_trajectory(top_of(world.objects.front().model)),
                           Vec3::Constant(std::numeric_limits<double>::quiet_NaN()), 0.0, 1e-6);
    SessionSettings ss;
    ss.coupling.kind = CouplingDesc::Kind::HapticConstraint;
    EXPECT_THROW(HapticSession(world, device, ss), std::invalid_argument);
    ss.max_device_speed_mps = 0.0;
    World again = make_world(find_scene("paper-box"), true);
    TrajectoryDevice plain(make_press_trajectory(top_of(again.objects.front().model)), virtual_capabilities("press"));
    EXPECT_THROW(HapticSession(again, plain, ss), ModelError);
}

}  // namespace
}  // namespace oph::haptics
