// The app's core without a window: scene load, the panel's parameter-change path, stepping
// and the offscreen snapshot (OSMesa), in the lockstep runtime (deterministic) and the
// threaded one (the real haptic and physics threads, the mouse target).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

#include "app/core/app_core.hpp"
#include "app/core/image_compare.hpp"
#include "app/shell/frame.hpp"
#include "app/shell/snapshot_image.hpp"
#include "haptics/session/session.hpp"
#include "haptics/devices/simulated_hand.hpp"
#include "haptics/session/threaded_session.hpp"
#include "haptics/devices/trajectory_device.hpp"
#include "tests/support/bunny_press.hpp"

namespace {

using namespace oph;
using app::AppCore;
using app::AppParams;
using app::Applied;
using app::Runtime;

using test::bunny_press;

app::SnapshotView small_view() {
    app::SnapshotView v;
    v.width_px = 320;
    v.height_px = 240;
    v.yaw_rad = 0.0f;
    v.pitch_rad = 0.14f;
    return v;
}

// the deepest point of the surface below its rest height near the press (m): the dent
double dent_depth_m(const AppCore& core) { return core.max_surface_displacement_m(); }

TEST(AppLoop, LowerStiffnessThroughThePanelPathGivesADeeperDentAndADifferentImage) {
    AppCore stiff(Runtime::Lockstep);
    stiff.set_measure_timing(false);
    stiff.load(bunny_press());
    stiff.advance(150);  // 1.5 s: the press at full depth (approach 0.5 s + press 1 s)
    const double stiff_dent = dent_depth_m(stiff);

    AppCore soft(Runtime::Lockstep);
    soft.set_measure_timing(false);
    soft.load(bunny_press());
    soft.advance(100);
    AppParams p = soft.params();
    p.solver.stiffness = 0.1;  // what the panel's slider does
    EXPECT_EQ(soft.apply(p), Applied::Live);
    EXPECT_DOUBLE_EQ(soft.object().model.solver.stiffness, 0.1);  // reached the physics
    soft.advance(50);
    const double soft_dent = dent_depth_m(soft);

    EXPECT_GT(stiff_dent, 1e-3);              // the press deforms the bunny at all
    EXPECT_GT(soft_dent, 1.5 * stiff_dent);   // and the softer one clearly more
    // the device went equally deep in both: the same trajectory
    EXPECT_NEAR(stiff.plots().device_y_mm.latest(), soft.plots().device_y_mm.latest(), 1e-9);

    const report::Image a = app::render_snapshot(stiff, small_view());
    const report::Image b = app::render_snapshot(soft, small_view());
    const app::CompareResult r = app::compare_images(b, a, app::CompareOptions{8, 0.0});
    EXPECT_GT(r.differing_share, 0.002) << r.summary;  // visible in the picture
}

TEST(AppLoop, SameInputsGiveByteIdenticalSnapshots) {
    report::Image first;
    for (int run = 0; run < 2; ++run) {
        AppCore core(Runtime::Lockstep);
        core.set_measure_timing(false);
        core.load(bunny_press());
        core.advance(120);
        app::SnapshotView v = small_view();
        v.width_px = 480;
        v.height_px = 400;
        v.panel = true;
        v.show.particles = true;
        const report::Image img = app::render_snapshot(core, v);
        if (run == 0) {
            first = img;
            continue;
        }
        ASSERT_EQ(img.width, first.width);
        EXPECT_TRUE(img.rgb == first.rgb) << "two renders of the same inputs differ";
    }
    // and the image is not blank: the surface colour and the panel are in it
    long non_background = 0;
    for (std::size_t k = 0; k < first.rgb.size(); k += 3)
        if (std::abs(first.rgb[k] - 235) > 12 || std::abs(first.rgb[k + 2] - 242) > 12) ++non_background;
    EXPECT_GT(non_background, static_cast<long>(first.rgb.size() / 3 / 10));
}

TEST(AppLoop, ApplyRoutesEachChangeAndRejectsBadValuesWithoutChangingAnything) {
    AppCore core(Runtime::Lockstep);
    core.load(bunny_press());
    AppParams p = core.params();
    EXPECT_EQ(core.apply(p), Applied::Nothing);
    p.coupling.kind = CouplingDesc::Kind::Xpbd;
    p.coupling.k_f_N_per_m = 800.0;
    EXPECT_EQ(core.apply(p), Applied::Live);
    EXPECT_EQ(core.params().coupling.kind, CouplingDesc::Kind::Xpbd);

    p.solver.dt_s = 0.005;  // 200 Hz physics: a new session on the same world
    core.advance(10);
    const auto before = core.object().state.steps;
    EXPECT_EQ(core.apply(p), Applied::Rebuilt);
    EXPECT_EQ(core.object().state.steps, before);  // the world state was kept
    core.advance(4);
    EXPECT_DOUBLE_EQ(core.object().model.solver.dt_s, 0.005);
    EXPECT_NEAR(core.time_s(), 4 * 0.005, 1e-12);  // 5 ticks per step at 1 kHz

    AppParams bad = core.params();
    bad.coupling.k_c = 1.5;
    EXPECT_THROW(core.apply(bad), ModelError);
    bad = core.params();
    bad.solver.dt_s = 0.0025;  // 400 Hz: 2.5 haptic ticks per step
    EXPECT_THROW(core.apply(bad), ModelError);
    bad = core.params();
    bad.solver.iterations = 0;
    EXPECT_THROW(core.apply(bad), ModelError);
    EXPECT_EQ(core.params().solver.iterations, p.solver.iterations);
    EXPECT_DOUBLE_EQ(core.params().coupling.k_c, p.coupling.k_c);

    AppParams other = core.params();
    other.scene = "paper-box";
    EXPECT_EQ(core.apply(other), Applied::Rebuilt);
    EXPECT_EQ(core.params().scene, "paper-box");
    EXPECT_EQ(core.object().model.num_particles(), 25);
    EXPECT_EQ(core.params().device, "trajectory");  // kept across scenes

    AppParams missing = core.params();
    missing.scene = "no-such-scene";
    EXPECT_THROW(core.apply(missing), SceneError);
    EXPECT_EQ(core.params().scene, "paper-box");
}

TEST(AppLoop, PauseStopsStepsAndSingleStepAdvancesOne) {
    AppCore core(Runtime::Lockstep);
    core.load(bunny_press());
    core.advance(3);
    core.set_paused(true);
    core.advance(5);
    EXPECT_EQ(core.physics_steps(), 3);
    core.single_step();
    EXPECT_EQ(core.physics_steps(), 4);
    core.set_paused(false);
    core.reset();
    EXPECT_EQ(core.physics_steps(), 0);
    EXPECT_LT(core.max_surface_displacement_m(), 1e-12);  // back at rest (blending round-off)
}

TEST(AppLoop, DrawListCarriesTheSimulationState) {
    AppCore core(Runtime::Lockstep);
    core.load(bunny_press());
    core.advance(150);
    render::DrawList list;
    render::ShowFlags show;
    show.groups = true;
    core.fill_draw_list(list, show);
    const Model& m = core.object().model;
    EXPECT_EQ(list.vertex_count(), static_cast<std::size_t>(m.num_vertices()));
    EXPECT_EQ(list.surface_triangles.size(), 3 * m.rest_surface.triangles.size());
    EXPECT_EQ(list.particles.size(), static_cast<std::size_t>(m.num_particles()));
    std::size_t links = 0;
    for (int g = 0; g < m.num_groups(); ++g) links += static_cast<std::size_t>(m.group_offsets[g + 1] - m.group_offsets[g] - 1);
    EXPECT_EQ(list.group_links.size(), links);
    EXPECT_TRUE(list.show.groups);
    EXPECT_TRUE(list.contact);  // pressing at full depth
    EXPECT_GT(list.force_N[1], 0.5f);  // the surface pushes the grip up (N)
    // the proxy stays on the surface, above the device it is coupled to
    EXPECT_GT(list.proxy_m[1], list.device_m[1] + 0.001f);
    // each rotation is orthonormal
    for (const render::Ellipsoid& e : list.particles) {
        Eigen::Map<const Eigen::Matrix3f> r(e.rotation.data());
        EXPECT_NEAR((r.transpose() * r - Eigen::Matrix3f::Identity()).norm(), 0.0f, 1e-5f);
    }
}

// pixels whose colour differs by more than 8 in a channel
long differing_pixels(const report::Image& a, const report::Image& b) {
    long n = 0;
    for (std::size_t k = 0; k + 2 < a.rgb.size() && k + 2 < b.rgb.size(); k += 3)
        if (std::abs(a.rgb[k] - b.rgb[k]) > 8 || std::abs(a.rgb[k + 1] - b.rgb[k + 1]) > 8 ||
            std::abs(a.rgb[k + 2] - b.rgb[k + 2]) > 8)
            ++n;
    return n;
}

TEST(AppLoop, TheProxyToggleChangesPixelsOnTheBunnyFreeAndInContact) {
    // The bunny's proxy is 1 mm (about a pixel): the renderer gives it a shell of at least
    // 6 px radius, a disk of about 113 px; in contact at least the cap outside the surface.
    for (const int steps : {20, 150}) {  // 20: the grip still above the bunny; 150: pressing
        AppCore core(Runtime::Lockstep);
        core.set_measure_timing(false);
        core.load(bunny_press());
        core.advance(steps);
        render::DrawList list;
        core.fill_draw_list(list, render::ShowFlags{});
        EXPECT_EQ(list.contact, steps == 150);
        EXPECT_LT(list.proxy_radius_m, 0.0015f);  // the case this is about: a tiny proxy
        app::SnapshotView with = small_view(), without = small_view();
        with.pitch_rad = without.pitch_rad = 1.2f;  // from above: the press is on the back
        with.show.device = without.show.device = false;  // the proxy alone makes the difference
        without.show.proxy = false;
        const long n = differing_pixels(app::render_snapshot(core, with), app::render_snapshot(core, without));
        EXPECT_GT(n, steps == 150 ? 30 : 80) << "steps " << steps;
        EXPECT_LT(n, 400) << "steps " << steps;  // a marker, not a blob over the bunny
    }
}

// The bunny-pressed golden's case (tests/golden/cases.txt): pressed 20 mm at (10, 0) mm with
// stiffness 0.1, seen from above (pitch 80 deg). Against the rest state in the same view, the
// pixels within 25 px of the contact change (the dent's shading), not only the silhouette.
TEST(AppLoop, ThePressedGoldensViewShowsTheDentAroundTheContact) {
    AppParams p = bunny_press();
    p.press_depth_m = 0.020;
    p.solver.stiffness = 0.1;
    AppCore pressed(Runtime::Lockstep), rest(Runtime::Lockstep);
    pressed.set_measure_timing(false);
    rest.set_measure_timing(false);
    pressed.load(p);
    rest.load(p);
    pressed.advance(150);  // the press at full depth
    rest.advance(10);      // the grip still above the bunny
    ASSERT_GT(pressed.max_surface_displacement_m(), 0.008);
    ASSERT_LT(rest.max_surface_displacement_m(), 1e-4);
    app::SnapshotView v;
    v.width_px = 480;
    v.height_px = 360;
    v.yaw_rad = 0.0f;
    v.pitch_rad = 80.0f * 3.14159265f / 180.0f;
    v.show.proxy = v.show.device = v.show.force = false;  // the surface alone
    const report::Image a = app::render_snapshot(pressed, v), b = app::render_snapshot(rest, v);
    // the contact's pixel, through the snapshot's camera
    render::OrbitCamera cam = app::default_camera(pressed);
    cam.yaw_rad = v.yaw_rad;
    cam.pitch_rad = v.pitch_rad;
    cam.aspect = 480.0f / 360.0f;
    render::DrawList list;
    pressed.fill_draw_list(list, render::ShowFlags{});
    ASSERT_TRUE(list.contact);
    const Eigen::Vector4f c = cam.projection() * cam.view() * Eigen::Vector4f(list.proxy_m[0], list.proxy_m[1], list.proxy_m[2], 1.0f);
    const float px = (0.5f * c.x() / c.w() + 0.5f) * 480.0f, py = (0.5f - 0.5f * c.y() / c.w()) * 360.0f;  // rows from the top
    ASSERT_TRUE(px > 25 && px < 455 && py > 25 && py < 335) << px << ", " << py;
    long near = 0, all = 0;
    for (int y = 0; y < 360; ++y)
        for (int x = 0; x < 480; ++x) {
            const std::size_t k = 3 * (static_cast<std::size_t>(y) * 480 + static_cast<std::size_t>(x));
            int d = 0;
            for (int ch = 0; ch < 3; ++ch) d = std::max(d, std::abs(int(a.rgb[k + ch]) - int(b.rgb[k + ch])));
            if (d <= 8) continue;
            ++all;
            if (std::hypot(static_cast<float>(x) - px, static_cast<float>(y) - py) < 25.0f) ++near;
        }
    EXPECT_GT(near, 400) << "of " << all << " differing pixels";  // of the disk's 1963
}

// The panel's particle-count control: apply() rebuilds the object with N particles at rest,
// keeps the other settings, and a bad N is named and changes nothing.
TEST(AppLoop, ParticleCountThroughApplyRebuildsTheObjectWithNParticles) {
    AppCore core(Runtime::Lockstep);
    core.set_measure_timing(false);
    core.load(bunny_press());
    EXPECT_EQ(core.params().particles, 80);  // the scene's own (assets/scenes/bunny.toml)
    EXPECT_EQ(core.object().model.num_particles(), 80);
    AppParams p = core.params();
    p.coupling.k_f_N_per_m = 640.0;
    ASSERT_EQ(core.apply(p), Applied::Live);
    core.advance(30);
    p = core.params();
    p.particles = 40;
    EXPECT_EQ(core.apply(p), Applied::Rebuilt);
    EXPECT_EQ(core.object().model.num_particles(), 40);
    EXPECT_EQ(core.params().particles, 40);
    EXPECT_DOUBLE_EQ(core.params().coupling.k_f_N_per_m, 640.0);  // kept
    EXPECT_EQ(core.physics_steps(), 0);                           // restarted at rest
    render::DrawList list;
    core.fill_draw_list(list, render::ShowFlags{});
    EXPECT_EQ(list.particles.size(), 40u);
    core.advance(150);  // the rebuilt object is pressed like the old one
    EXPECT_GT(core.max_surface_displacement_m(), 1e-3);

    p = core.params();
    p.particles = 3;  // fewer than a group
    try {
        core.apply(p);
        ADD_FAILURE() << "3 particles must be rejected";
    } catch (const ModelError& e) {
        EXPECT_NE(std::string(e.what()).find("particles = 3"), std::string::npos) << e.what();
    }
    EXPECT_EQ(core.object().model.num_particles(), 40);
    EXPECT_EQ(core.params().particles, 40);
}

TEST(AppLoop, MouseTargetNeverTearsUnderAConcurrentWriter) {
    app::MouseTarget t;
    t.set(Vec3::Zero());
    std::atomic<bool> stop{false};
    std::atomic<long> reads{0};
    long last = 0;
    // the writer goes on until the reader has read 20,000 times while it wrote (on a loaded
    // machine the reader may start late: the overlap, not the count of writes, is the test)
    std::thread writer([&] {
        long k = 1;
        for (; k < 200000 || reads.load(std::memory_order_relaxed) < 20000; ++k) t.set(Vec3::Constant(static_cast<double>(k)));
        last = k - 1;
        stop = true;
    });
    long torn = 0;
    while (!stop) {
        const Vec3 p = t.get();
        if (p.x() != p.y() || p.y() != p.z()) ++torn;
        const Vec3 q = t.get_for_loop();  // bounded: a consistent value, maybe the previous one
        if (q.x() != q.y() || q.y() != q.z()) ++torn;
        reads.fetch_add(1, std::memory_order_relaxed);
    }
    writer.join();
    EXPECT_EQ(torn, 0);
    EXPECT_GE(reads.load(), 20000);
    EXPECT_EQ(t.get(), Vec3::Constant(static_cast<double>(last)));
    EXPECT_EQ(t.writes(), static_cast<unsigned long>(last) + 1u);
    EXPECT_EQ(t.get_for_loop(), Vec3::Constant(static_cast<double>(last)));  // no write in progress: the latest
}

// The orientation shares the sequence lock: a quaternion never comes back mixed from two
// writes (its norm would leave 1), and a bad orientation is ignored.
TEST(AppLoop, MouseTargetOrientationNeverTearsAndRefusesABadOne) {
    app::MouseTarget t;
    EXPECT_TRUE(t.orientation().isApprox(Quat::Identity(), 0.0));
    std::atomic<bool> stop{false};
    std::atomic<long> reads{0};
    std::thread writer([&] {
        for (long k = 1; k < 200000 || reads.load(std::memory_order_relaxed) < 20000; ++k) {
            t.set_orientation(Quat(Eigen::AngleAxisd(1e-3 * static_cast<double>(k % 3000), Vec3::UnitY())));
            t.set(Vec3::Constant(static_cast<double>(k)));
        }
        stop = true;
    });
    long torn = 0;
    while (!stop) {
        const Quat a = t.orientation(), b = t.orientation_for_loop();
        if (std::abs(a.norm() - 1.0) > 1e-12 || std::abs(b.norm() - 1.0) > 1e-12 || a.x() != 0.0 || b.z() != 0.0) ++torn;
        const Vec3 p = t.get_for_loop();
        if (p.x() != p.y() || p.y() != p.z()) ++torn;
        reads.fetch_add(1, std::memory_order_relaxed);
    }
    writer.join();
    EXPECT_EQ(torn, 0);
    const Quat kept = t.orientation();
    t.set_orientation(Quat(std::nan(""), 0.0, 0.0, 0.0));
    Quat zero;
    zero.coeffs().setZero();
    t.set_orientation(zero);
    EXPECT_TRUE(t.orientation().isApprox(kept, 0.0)) << "NaN and zero are ignored";
    t.set_orientation(Quat(2.0, 0.0, 0.0, 0.0));
    EXPECT_EQ(t.orientation().w(), 1.0) << "normalised";
}

// The window's runtime without the window: the mouse pushes the grip into the bunny through
// the simulated hand on the 1 kHz thread; pause and single step reach the physics thread.
TEST(AppLoop, ThreadedMouseGripTouchesTheBunnyAndPauseHoldsThePhysics) {
    AppCore core(Runtime::Threaded);
    core.load(AppCore::defaults_for("bunny"));
    // over the back first (the home is over the ears), then 6 mm into it
    const Vec3 back = app::press_point(core.object().model, bunny_press());
    core.mouse_target().set(back + Vec3(0.0, 0.01, 0.0));
    std::this_thread::sleep_for(std::chrono::milliseconds(600));  // the hand settles (8.7 Hz)
    core.mouse_target().set(back - Vec3(0.0, 0.006, 0.0));
    using clock = std::chrono::steady_clock;
    const auto deadline = clock::now() + std::chrono::seconds(5);
    bool touched = false;
    render::DrawList list;
    while (clock::now() < deadline && !touched) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        core.poll();
        core.fill_draw_list(list, render::ShowFlags{});
        touched = list.contact && list.force_N[1] > 0.2f;
    }
    EXPECT_TRUE(touched) << "force y " << list.force_N[1];

    core.set_paused(true);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));  // a step in flight finishes
    core.poll();
    const long held = core.physics_steps();
    std::this_thread::sleep_for(std::chrono::milliseconds(100));  // 10 periods at 100 Hz
    core.poll();
    EXPECT_EQ(core.physics_steps(), held);
    core.single_step();
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    core.poll();
    EXPECT_EQ(core.physics_steps(), held + 1);
    EXPECT_TRUE(core.haptic_rate().measured);
}

// The mean of the rendered force (y, N) and the dent (m) over `ms` of frames, as the window sees them.
struct Seen {
    double force_y_N = 0.0, dent_m = 0.0;
};
Seen watch(AppCore& core, int ms) {
    Seen s;
    int n = 0;
    for (int t = 0; t < ms; t += 10, ++n) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        core.poll();
        s.force_y_N += core.plots().force_y_N.latest();
        s.dent_m += core.max_surface_displacement_m();
    }
    s.force_y_N /= n;
    s.dent_m /= n;
    return s;
}

// The window's runtime: k_f, stiffness, k_c and the coupling kind changed through apply()
// while the grip is held in the bunny reach the running 1 kHz and physics threads.
TEST(AppLoop, ThreadedLiveChangesReachTheRunningThreads) {
    AppCore core(Runtime::Threaded);
    core.load(AppCore::defaults_for("bunny"));
    const Vec3 back = app::press_point(core.object().model, bunny_press());
    core.mouse_target().set(back + Vec3(0.0, 0.01, 0.0));
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    core.mouse_target().set(back - Vec3(0.0, 0.006, 0.0));
    watch(core, 800);  // the hand settles in the bunny
    const Seen base = watch(core, 300);
    const long steps_before = core.physics_steps();

    AppParams p = core.params();
    ASSERT_EQ(p.coupling.kind, CouplingDesc::Kind::HapticConstraint);
    p.coupling.kind = CouplingDesc::Kind::Xpbd;
    ASSERT_EQ(core.apply(p), Applied::Live);
    watch(core, 500);
    const Seen xpbd = watch(core, 300);

    p = core.params();
    p.coupling.kind = CouplingDesc::Kind::HapticConstraint;
    ASSERT_EQ(core.apply(p), Applied::Live);
    watch(core, 500);
    const Seen back_to_hc = watch(core, 300);

    p = core.params();
    p.coupling.k_f_N_per_m *= 0.25;
    ASSERT_EQ(core.apply(p), Applied::Live);
    watch(core, 400);
    const Seen soft_coupling = watch(core, 300);

    p = core.params();
    p.solver.stiffness *= 0.2;
    ASSERT_EQ(core.apply(p), Applied::Live);
    watch(core, 500);
    const Seen soft_model = watch(core, 300);

    p = core.params();
    p.coupling.k_c = 0.0;
    ASSERT_EQ(core.apply(p), Applied::Live);
    watch(core, 500);
    const Seen no_constraint = watch(core, 300);
    // measured (N, mm): base 0.69, 0.86; XPBD 0.16, 6.3; back 0.74, 3.7; k_f / 4 0.24, 3.2;
    // stiffness / 5 0.13, 9.8; k_c = 0 0.26, 3.7. Each change moves its quantity 2-7x.
    EXPECT_LT(xpbd.force_y_N, 0.5 * base.force_y_N);  // XPBD: the proxy pulls less
    EXPECT_GT(xpbd.dent_m, 3.0 * base.dent_m);
    EXPECT_GT(back_to_hc.force_y_N, 2.0 * xpbd.force_y_N);
    EXPECT_LT(soft_coupling.force_y_N, 0.6 * back_to_hc.force_y_N);  // F = k_f (l - u): a quarter of k_f
    EXPECT_GT(soft_model.dent_m, 1.8 * soft_coupling.dent_m);       // a fifth of the stiffness
    EXPECT_LT(no_constraint.dent_m, 0.7 * soft_model.dent_m);       // k_c = 0: the constraint stops pressing
    EXPECT_GT(base.force_y_N, 0.2);                                  // it was pressing at all
    EXPECT_GT(core.physics_steps(), steps_before + 100);  // the session kept running: no restart
}

// The window's plots: polled every 2 ms (faster than the 100 Hz physics), the Fig. 8 timing
// gets one sample per new physics step (none repeated per frame), the force one per frame,
// and the haptic rate and p99 jitter a sample per statistics window (4 per second).
TEST(AppLoop, ThreadedTimingPlotsTakeOneSamplePerPhysicsStepAndTheRateIsPlotted) {
    AppCore core(Runtime::Threaded);
    core.load(AppCore::defaults_for("bunny"));
    const long first = core.physics_steps();
    int frames = 0;
    for (; frames < 500; ++frames) {  // about a second
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
        core.poll();
    }
    const long steps = core.physics_steps() - first;
    const app::Plots& pl = core.plots();
    EXPECT_EQ(pl.force_y_N.count(), std::min(frames, app::Series::kCapacity));
    EXPECT_GT(pl.total_us.count(), 10);
    EXPECT_LE(pl.total_us.count(), steps + 1);   // at most one per step (was one per frame)
    EXPECT_LT(pl.total_us.count(), pl.force_y_N.count() / 2);
    EXPECT_GE(pl.rate_hz.count(), 2);
    EXPECT_NEAR(pl.rate_hz.latest(), 1000.0f, 100.0f);  // the paced 1 kHz loop
    EXPECT_EQ(pl.p99_jitter_us.count(), pl.rate_hz.count());
}

// The live accuracy probe: its reference is always finer than the live settings (2x, and
// never below 64 x 16), and in the window's runtime it runs on its own worker thread: the
// estimate arrives while this (UI) thread only polls.
TEST(AppLoop, LiveProbeReferenceIsFinerThanTheLiveSettingsAndRunsOnAWorker) {
    SolverSettings s;
    s.iterations = 10;
    s.substeps = 1;
    EXPECT_EQ(app::probe_reference(s).reference_iterations, 64);
    EXPECT_EQ(app::probe_reference(s).reference_substeps, 16);
    s.iterations = 64;  // the sliders' top
    s.substeps = 16;
    EXPECT_EQ(app::probe_reference(s).reference_iterations, 128);
    EXPECT_EQ(app::probe_reference(s).reference_substeps, 32);

    AppCore core(Runtime::Threaded);
    core.load(AppCore::defaults_for("bunny"));
    AppParams p = core.params();
    p.solver.iterations = 40;
    p.solver.substeps = 12;
    ASSERT_EQ(core.apply(p), Applied::Live);
    using clock = std::chrono::steady_clock;
    const auto deadline = clock::now() + std::chrono::seconds(20);
    while (clock::now() < deadline &&
           !(core.accuracy() && core.accuracy_reference().reference_iterations == 80)) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        core.poll();
    }
    ASSERT_NE(core.accuracy(), nullptr) << "no estimate from the worker in 20 s";
    EXPECT_EQ(core.accuracy_reference().reference_iterations, 80);
    EXPECT_EQ(core.accuracy_reference().reference_substeps, 24);
    // the reference step does 80 x 24 iterations against the live 40 x 12: it costs more
    EXPECT_GT(core.accuracy()->reference_step_time_us, core.accuracy()->step_time_us);
}

TEST(AppLoop, ThreadedSessionRejectsADtChangeAndBadSolverSettings) {
    World world = make_world(find_scene("bunny"), true);
    haptics::TrajectoryDevice device(haptics::make_press_trajectory(haptics::top_of(world.objects[0].model)),
                                     haptics::DeviceCapabilities{});
    haptics::SessionSettings s;
    s.coupling.kind = CouplingDesc::Kind::HapticConstraint;
    haptics::ThreadedSession session(world, device, s);
    SolverSettings solver = world.objects[0].model.solver;
    solver.dt_s = 0.005;
    EXPECT_THROW(session.set_solver(solver), ModelError);
    solver = world.objects[0].model.solver;
    solver.stiffness = 2.0;
    EXPECT_THROW(session.set_solver(solver), ModelError);
    solver.stiffness = 0.3;
    EXPECT_NO_THROW(session.set_solver(solver));
    // not started: the change waits in the buffer and the view is the rest state, sized
    const haptics::PhysicsView& v = session.latest_view();
    EXPECT_EQ(v.state.position_m.size(), static_cast<std::size_t>(world.objects[0].model.num_particles()));
    EXPECT_EQ(v.surface_m.size(), static_cast<std::size_t>(world.objects[0].model.num_vertices()));
}

}  // namespace

namespace {

using namespace oph;

// The mouse drives the simulated SPIDAR-G6 (the full device path); its eight strings run
// from the frame's motors to the grip, and the real device, absent here, is a named error.
TEST(AppLoop, MouseDrivesTheSimulatedSpidarAndItsStringsAreDrawn) {
    app::AppCore core(app::Runtime::Lockstep);
    core.load(app::AppCore::defaults_for("bunny"));
    ASSERT_EQ(core.params().device, "spidar-sim");
    EXPECT_NE(core.device_capabilities().name.find("SPIDAR"), std::string::npos) << core.device_capabilities().name;
    core.mouse_target().set(core.grip_home_m() + Vec3(0.004, 0.0, 0.0));
    core.advance(50);  // 0.5 s: the hand follows the 4 mm move (8.7 Hz, damped)
    render::DrawList list;
    core.fill_draw_list(list, render::ShowFlags{});
    ASSERT_EQ(list.strings.size(), 8u);
    const Eigen::Vector3f grip(list.device_m[0], list.device_m[1], list.device_m[2]);
    const Eigen::Vector3f home = core.grip_home_m().cast<float>();
    EXPECT_NEAR((grip - home).x(), 0.004f, 0.0008f);  // the grip followed the mouse
    for (const render::Segment& s : list.strings) {
        const Eigen::Vector3f a(s.a[0], s.a[1], s.a[2]), b(s.b[0], s.b[1], s.b[2]);
        EXPECT_LT((b - grip).norm(), 0.05f);   // tied to the grip (within its radius)
        EXPECT_GT((a - grip).norm(), 0.05f);   // from a motor out on the frame
    }
    app::AppParams real = core.params();
    real.device = "spidar";
    real.spidar_port = "/dev/oph-no-such-port";
    try {
        core.apply(real);
        ADD_FAILURE() << "the real SPIDAR-G6 is not here: apply must throw";
    } catch (const std::exception& e) {
        EXPECT_NE(std::string(e.what()).find("spidar"), std::string::npos) << e.what();
    }
    EXPECT_EQ(core.params().device, "spidar-sim");  // still the simulated one
    core.advance(1);
    core.fill_draw_list(list, render::ShowFlags{});
    EXPECT_EQ(list.strings.size(), 8u);
}

// The study's accuracy probe, shown in the panel next to n_s and substeps: a cheap setting
// (1 substep x 2 iterations) shows a clearly larger error against the converged step than
// an expensive one (8 substeps x 16 iterations).
TEST(AppLoop, AccuracyProbeShowsMoreErrorForCheaperSettings) {
    double err[2] = {0.0, 0.0};
    const int iterations[2] = {2, 16};
    const int substeps[2] = {1, 8};
    for (int k = 0; k < 2; ++k) {
        app::AppCore core(app::Runtime::Lockstep);
        app::AppParams p = app::AppCore::defaults_for("bunny");
        p.device = "trajectory";
        p.press_depth_m = 0.015;
        p.press_at = true;
        p.press_at_xz_m[0] = 0.010;
        p.solver.iterations = iterations[k];
        p.solver.substeps = substeps[k];
        core.load(p);
        core.advance(120);
        core.measure_accuracy();
        ASSERT_NE(core.accuracy(), nullptr);
        EXPECT_TRUE(core.accuracy()->in_contact);
        err[k] = core.accuracy()->vertex_rms_mm;
    }
    EXPECT_GT(err[0], 2.0 * err[1]) << "1 x 2: " << err[0] << " mm, 8 x 16: " << err[1] << " mm";
}

}  // namespace
