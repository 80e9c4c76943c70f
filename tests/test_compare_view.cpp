// The compare view (app/core/compare_view.hpp): two sessions of one scene and one input
// through two settings. The spec's sides and items; a bad item named; one device path
// drives both (the device heights agree tick for tick); the paper's point shows in the
// force traces (the force-based coupling's hold rings, the haptic constraint's does not);
// the right session follows the left's changes, resets and pause while keeping its own
// items; the offscreen compare view draws two bunnies and their shared plots.
#include <gtest/gtest.h>

#include <algorithm>
#include <stdexcept>
#include <string>

#include "app/core/compare_view.hpp"
#include "app/shell/snapshot_image.hpp"
#include "haptics/coupling/coupling.hpp"
#include "haptics/devices/device_request.hpp"
#include "haptics/devices/registry/device_registry.hpp"
#include "tests/support/bunny_press.hpp"

namespace oph::app {
namespace {

// a device held still 1 m away: the test double behind a Hardware row
class StillDevice final : public haptics::Device {
public:
    StillDevice() : caps_(haptics::virtual_capabilities("test: still")) {}
    const haptics::DeviceCapabilities& capabilities() const override { return caps_; }
    haptics::DeviceSample read(double time_s) override {
        haptics::DeviceSample s;
        s.time_s = time_s;
        s.position_m = Vec3(0.0, 1.0, 0.0);
        return s;
    }
    void set_force(const Vec3&) override {}

private:
    haptics::DeviceCapabilities caps_;
};

TEST(CompareView, SidesAndItemsAreReadAndABadItemIsNamed) {
    const std::vector<CompareSide> s = parse_compare("force+k_f=1000, constraint+stiffness=0.3+n_s=20");
    ASSERT_EQ(s.size(), 2u);
    EXPECT_EQ(s[0].label, "force+k_f=1000");
    const AppParams base = AppCore::defaults_for("bunny");
    const AppParams a = apply_side(base, s[0]), b = apply_side(base, s[1]);
    EXPECT_EQ(a.coupling.kind, CouplingDesc::Kind::ForceBased);
    EXPECT_DOUBLE_EQ(a.coupling.k_f_N_per_m, 1000.0);
    EXPECT_DOUBLE_EQ(a.solver.stiffness, base.solver.stiffness);
    EXPECT_EQ(b.coupling.kind, CouplingDesc::Kind::HapticConstraint);
    EXPECT_DOUBLE_EQ(b.solver.stiffness, 0.3);
    EXPECT_EQ(b.solver.iterations, 20);
    EXPECT_DOUBLE_EQ(apply_side(base, parse_compare("proxy_mm=2,rate_hz=200")[0]).coupling.proxy_radius_m, 0.002);
    EXPECT_DOUBLE_EQ(apply_side(base, parse_compare("proxy_mm=2,rate_hz=200")[1]).solver.dt_s, 0.005);

    const auto message = [](const std::string& spec) {
        try {
            parse_compare(spec);
        } catch (const std::invalid_argument& e) {
            return std::string(e.what());
        }
        return std::string("accepted");
    };
    EXPECT_NE(message("force").find("two sides"), std::string::npos);
    EXPECT_NE(message("force,constraint,xpbd").find("two sides"), std::string::npos);
    EXPECT_NE(message("force,springy").find("'springy'"), std::string::npos);
    EXPECT_NE(message("force,stiffness=soft").find("stiffness = 'soft'"), std::string::npos);
    EXPECT_NE(message("force,colour=3").find("unknown key 'colour'"), std::string::npos);
    EXPECT_NE(message("iterations=2.5,iterations=3").find("whole number"), std::string::npos);
    EXPECT_NE(message("force+,constraint").find("empty item"), std::string::npos);
}

TEST(CompareView, OnePressDrivesBothAndTheForceBasedHoldRingsWhereTheConstraintsDoesNot) {
    AppCore left(Runtime::Lockstep);
    left.set_measure_timing(false);
    left.load(test::bunny_press());
    CompareView view(left, "force,constraint");
    EXPECT_EQ(view.left().params().coupling.kind, CouplingDesc::Kind::ForceBased);
    EXPECT_EQ(view.right().params().coupling.kind, CouplingDesc::Kind::HapticConstraint);
    view.advance(200);  // the press (1.5 s) and 0.5 s of hold
    const Plots& a = view.left().plots();
    const Plots& b = view.right().plots();
    ASSERT_EQ(a.device_y_mm.count(), b.device_y_mm.count());
    for (int i = 0; i < a.device_y_mm.count(); ++i) {
        ASSERT_EQ(a.device_y_mm.time(i), b.device_y_mm.time(i));
        ASSERT_EQ(a.device_y_mm.value(i), b.device_y_mm.value(i)) << "one device path, sample " << i;
    }
    // the hold (the last 0.4 s): the force's peak to peak in each
    const auto peak_to_peak = [](const Series& s, double from_s) {
        float lo = 1e30f, hi = -1e30f;
        for (int i = s.first_at_or_after(from_s); i < s.count(); ++i) {
            lo = std::min(lo, s.value(i));
            hi = std::max(hi, s.value(i));
        }
        return static_cast<double>(hi - lo);
    };
    const double ringing = peak_to_peak(a.force_N, 1.6), steady = peak_to_peak(b.force_N, 1.6);
    EXPECT_GT(b.force_N.latest(), 0.5) << "the haptic constraint holds the press";
    EXPECT_GT(ringing, 5.0 * steady) << "force-based " << ringing << " N, constraint " << steady << " N peak to peak";
}

TEST(CompareView, TheRightFollowsTheLeftsChangesResetsAndPauseAndKeepsItsOwnItems) {
    AppCore left(Runtime::Lockstep);
    left.set_measure_timing(false);
    left.load(test::bunny_press());
    CompareView view(left, "stiffness=0.5,stiffness=0.3");
    EXPECT_DOUBLE_EQ(view.right().object().model.solver.stiffness, 0.3);
    AppParams p = left.params();
    p.solver.stiffness = 0.4;  // the panel's slider: the left's own setting
    p.coupling.k_f_N_per_m = 500.0;
    p.solver.iterations = 4;
    left.apply(p);
    EXPECT_EQ(view.follow(), "");
    EXPECT_DOUBLE_EQ(view.right().params().solver.stiffness, 0.3) << "its own item wins";
    EXPECT_DOUBLE_EQ(view.right().params().coupling.k_f_N_per_m, 500.0);
    EXPECT_EQ(view.right().params().solver.iterations, 4);
    EXPECT_DOUBLE_EQ(view.right().object().model.solver.stiffness, 0.3) << "reached its physics";

    view.advance(50);
    ASSERT_GT(view.right().time_s(), 0.4);
    left.reset();
    view.follow();
    EXPECT_DOUBLE_EQ(view.right().time_s(), 0.0) << "a reset of the left resets the right";
    left.set_paused(true);
    view.follow();
    EXPECT_TRUE(view.right().paused());
    view.advance(10);
    EXPECT_DOUBLE_EQ(view.right().time_s(), 0.0) << "paused";

}

// A change the right session cannot take (its own items on the left's new scene) is said,
// naming its side and the field, each frame until it can; the left keeps the change.
TEST(CompareView, AChangeTheRightRefusesIsSaidAndTheLeftKeepsIt) {
    AppCore left(Runtime::Lockstep);
    left.load(test::bunny_press());
    CompareView view(left, "force,particles=400");
    ASSERT_EQ(view.right().object().model.num_particles(), 400);
    AppParams p = left.params();
    p.scene = "paper-box";
    left.apply(p);
    view.follow();  // a new scene: the right loads the scene's own defaults
    const std::string e = view.follow();  // then its own item: 400 particles in the box
    EXPECT_NE(e.find("right side 'particles=400'"), std::string::npos) << e;
    EXPECT_NE(e.find("placement.particles"), std::string::npos) << e;
    EXPECT_NE(left.params().scene.find("paper-box"), std::string::npos);
}

// One real device cannot drive two sessions: a hardware kind (here a test double of one,
// a still point under a Hardware row) is refused when the view opens, and a left that
// changes to one leaves the right on its own device, said each frame.
TEST(CompareView, ARealDeviceIsNeverSharedByTwoSessions) {
    const char* kind = "test-hardware-double";
    if (!haptics::find_device_kind(kind)) {
        haptics::DeviceKindInfo row;
        row.key = kind;
        row.label = row.app_label = "test: a hardware row";
        row.drive = haptics::DeviceDrive::Hardware;
        row.make = [](const haptics::DeviceRequest&) -> std::unique_ptr<haptics::Device> {
            return std::make_unique<StillDevice>();
        };
        haptics::register_device_kind(row);
    }
    AppCore left(Runtime::Lockstep);
    AppParams p = test::bunny_press();
    p.device = kind;
    left.load(p);
    try {
        CompareView view(left, "force,constraint");
        ADD_FAILURE() << "a hardware device was shared";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("real hardware"), std::string::npos) << e.what();
    }
    left.load(test::bunny_press());
    CompareView view(left, "force,constraint");
    left.apply(p);  // the panel picks the hardware row
    const std::string e = view.follow();
    EXPECT_NE(e.find("keeps its device"), std::string::npos) << e;
    EXPECT_EQ(view.right().params().device, "trajectory") << "the press it had";
}

TEST(CompareView, ARefusedSideLeavesTheLeftAsItWas) {
    AppCore left(Runtime::Lockstep);
    left.load(test::bunny_press());
    const AppParams before = left.params();
    EXPECT_THROW(CompareView(left, "force,rate_hz=300"), ModelError) << "300 Hz does not divide 1 kHz";
    EXPECT_THROW(CompareView(left, "force,k_f=1e300"), ModelError) << "beyond the scene reader's 1e6 N/m";
    EXPECT_THROW(CompareView(left, "force,proxy_mm=1e9"), ModelError);
    EXPECT_EQ(left.params().coupling.kind, before.coupling.kind);
}

TEST(CompareView, TheOffscreenCompareViewDrawsTwoBunniesAndTheirSharedPlots) {
    AppCore left(Runtime::Lockstep);
    left.set_measure_timing(false);
    left.load(test::bunny_press());
    auto view = std::make_unique<CompareView>(left, "force,constraint");
    view->advance(120);
    SnapshotView v;
    v.width_px = 800;
    v.height_px = 600;
    v.yaw_rad = 0.0f;
    v.pitch_rad = 0.3f;
    const report::Image img = render_snapshot(left, v, std::move(view));
    long left_bunny = 0, right_bunny = 0, plot_white = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const std::uint8_t* p = &img.rgb[3 * (static_cast<std::size_t>(y) * 800 + static_cast<std::size_t>(x))];
            const bool bunny = p[0] > p[2] + 40;
            if (bunny && x < 395) ++left_bunny;
            if (bunny && x > 405) ++right_bunny;
            if (y > 600 - 230 && p[0] == 255 && p[1] == 255 && p[2] == 255) ++plot_white;  // the plots' white areas
        }
    EXPECT_GT(left_bunny, 3000);
    EXPECT_GT(right_bunny, 3000);
    EXPECT_GT(plot_white, 40000) << "the shared plots at the bottom";
}

}  // namespace
}  // namespace oph::app
