#include "app/bench/bench_cases.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "engine/blend.hpp"
#include "engine/mesh.hpp"
#include "engine/scenes.hpp"
#include "engine/simd_path.hpp"
#include "engine/step.hpp"
#include "haptics/proxy/bvh.hpp"
#include "haptics/proxy/proxy.hpp"
#include "haptics/devices/device.hpp"
#include "haptics/session/session.hpp"
#include "engine/world.hpp"
#include "haptics/rt/stats.hpp"

namespace oph::bench {

namespace {

// Plain OP (no gravity, no anchors) on a scene object, squashed to 0.8 of its height every
// 100 steps so the solver always has work (the engine benchmarks' workload).
struct Deforming {
    Model model;
    State state;
    Workspace workspace;
    Surface surface;
    long steps = 0;
    bool blend_too = false;
    static ObjectDesc plain(ObjectDesc d) {
        d.effects = {};
        d.fixed_regions.clear();
        return d;
    }
    Deforming(const Model& m, bool blend, SimdPath path) : model(m), blend_too(blend) {
        state = make_rest_state(model);
        workspace.resize_for(model, path);
        surface = make_surface(model, path);
    }
    void operator()() {
        if (steps++ % 100 == 0)
            for (std::size_t i = 0; i < state.position_m.size(); ++i)
                state.position_m[i].y() = model.rest_position_m[i].y() * 0.8;
        step(model, state, workspace);
        if (blend_too) blend(model, state, surface);
    }
};

ObjectDesc bunny_with(int particles) {
    ObjectDesc d = builtin_scene("bunny").objects.at(0);
    d.placement.particles = particles;
    if (particles > 400) {  // the full-resolution bunny with an interior lattice offers enough candidates
        d.surface = load_asset_mesh("meshes/bunny.obj");
        fit_mesh(d.surface, 0.08, Vec3::Zero());
        d.placement.interior_cells = particles > 2000 ? 42 : 18;
    }
    return d;
}

TriMesh full_bunny_8cm() {
    TriMesh m = load_asset_mesh("meshes/bunny.obj");
    fit_mesh(m, 0.08, Vec3::Zero());
    return m;
}

// the surface a physics step later: every vertex moved by up to about `amplitude_m` (a
// smooth field of its position, so neighbours move alike)
std::vector<Vec3> moved(const std::vector<Vec3>& p, double amplitude_m) {
    std::vector<Vec3> out = p;
    for (Vec3& v : out)
        v += amplitude_m * Vec3(std::sin(90 * v.y()), -0.5, std::cos(70 * v.x()));
    return out;
}

// A 1 mm proxy on the full bunny's back, the device 2 mm below the surface going round a
// 5 mm circle once per 2000 ticks: in contact, sliding over many triangles; every 10 ticks
// the surface moves by up to 0.15 mm (a 100 Hz physics step of a 15 mm/s press: the other
// of two surfaces, the BVH refitted outside the timed tick). The proxy's part of a tick as
// HapticSide runs it: the update on the closed surface (with its stranded-proxy check) and
// the record's penetration query; no device, coupling or session.
struct TickOnDeformingBunny {
    TriMesh mesh;
    std::vector<Vec3> surfaces[2];
    haptics::Bvh bvh;
    haptics::Proxy proxy;
    std::vector<Vec3> path;
    std::size_t k = 0;
    int which = 0;
    double penetration_m = 0.0;  ///< the record's query, kept so it is not optimised away
    TickOnDeformingBunny() : mesh(full_bunny_8cm()) {
        surfaces[0] = mesh.positions;
        surfaces[1] = moved(mesh.positions, 0.15e-3);
        bvh.build(surfaces[0], mesh.triangles);
        const int n = 2000;
        for (int i = 0; i < n; ++i) {
            const double a = 2.0 * M_PI * i / n;
            const double px = 0.012 + 0.005 * std::cos(a), pz = 0.005 * std::sin(a);
            const haptics::SweepHit top = bvh.sweep_sphere(surfaces[0], Vec3(px, 0.2, pz), Vec3(px, -0.1, pz), 0.001);
            path.emplace_back(px, (top.hit ? top.center.y() : 0.04) - 0.002, pz);
        }
        proxy.set_closed_surface(haptics::closed_surface(mesh.triangles));
        proxy.reset(path[0] + Vec3(0.0, 0.01, 0.0));
        for (std::size_t i = 0; i < path.size(); ++i) tick();  // settle into contact
    }
    void tick() {
        proxy.update(surfaces[which], mesh.normals, mesh.triangles, bvh, path[k]);
        penetration_m = proxy.penetration(surfaces[which], bvh);
        k = k + 1 == path.size() ? 0 : k + 1;
    }
    void step_surface() {
        which = 1 - which;
        bvh.refit(surfaces[which]);
    }
};

// A scripted hand going round a closed loop of knots 1 ms apart for ever (the bench runs as
// many ticks as its rounds ask): the position at time t is knot floor(t / 1 ms) mod n, after
// an approach held once. Forces are ignored, as by TrajectoryDevice.
class LoopDevice final : public haptics::Device {
public:
    LoopDevice(std::vector<Vec3> approach, std::vector<Vec3> loop) : approach_(std::move(approach)), loop_(std::move(loop)) {}
    const haptics::DeviceCapabilities& capabilities() const override { return caps_; }
    haptics::DeviceSample read(double time_s) override {
        haptics::DeviceSample s;
        s.time_s = time_s;
        const auto i = static_cast<std::size_t>(std::max(0.0, std::floor(time_s * 1000.0 + 0.5)));
        s.position_m = i < approach_.size() ? approach_[i] : loop_[(i - approach_.size()) % loop_.size()];
        return s;
    }
    void set_force(const Vec3&) override {}

private:
    std::vector<Vec3> approach_, loop_;
    haptics::DeviceCapabilities caps_;
};

// The whole haptic tick as the 1 kHz loop runs it (HapticSide::tick: device read, the proxy
// on the closed surface with its stranded-proxy check, the haptic constraint's coupling
// force, the record's penetration query) on the bunny-full scene (3,674 triangles, 1 mm
// proxy) under its real physics: the device goes round a circle 2 mm below the rest surface
// once every 2 s, so the proxy slides over creases on a surface the press deforms. The
// physics step (and its refit) every tenth tick runs untimed, in `before`.
enum class TickPath {
    // round the middle of the bunny's back (the bounding box's centre seen from above), 5 mm
    // in radius: in contact at every tick. The ear overhangs a quarter of that circle 16 mm
    // up, so each knot is found sweeping down from 5 mm above the back's centre, not from
    // above the whole bunny (which put the hand on the ear for a quarter of the loop)
    Back,
    // round the ear's tip, 2 mm in radius (the ear is about 5 mm thick there: a 5 mm circle,
    // as until 24 December, left it for the head 30-40 mm below). The proxy rolls over the
    // tip's creases; the thin ear bends away from the scripted press, so it is in contact on
    // about half the ticks
    EarTip,
};

struct SessionTickOnFullBunny {
    World world;
    std::unique_ptr<LoopDevice> device;
    std::unique_ptr<haptics::HapticSession> session;
    long k = 0;
    static std::unique_ptr<LoopDevice> circle_under(const Model& model, TickPath path) {
        const bool on_back = path == TickPath::Back;
        haptics::Bvh bvh;
        bvh.build(model.rest_surface.positions, model.rest_surface.triangles);
        Vec3 top = haptics::top_of(model);
        double from_y = top.y() + 0.1;
        const auto sweep_down = [&](double x, double z, double y) {
            const haptics::SweepHit h = bvh.sweep_sphere(model.rest_surface.positions, Vec3(x, y, z),
                                                         Vec3(x, top.y() - 0.2, z), 0.001);
            return h.hit ? h.center.y() : top.y();
        };
        if (on_back) {
            const Aabb box = bounds(model.rest_surface.positions);
            top.x() = box.center().x();
            top.z() = box.center().z();
            from_y = sweep_down(top.x(), top.z(), from_y) + 0.005;
        }
        const auto under = [&](double x, double z) { return Vec3(x, sweep_down(x, z, from_y) - 0.002, z); };
        const int approach = 300, period = 2000;  // knots, 1 ms apart
        const double radius_m = on_back ? 0.005 : 0.002;
        std::vector<Vec3> down, loop;
        const Vec3 start = under(top.x() + radius_m, top.z());
        for (int i = 0; i < approach; ++i)  // from 12 mm above the start down onto it
            down.push_back(start + Vec3(0.0, 0.012 * (1.0 - static_cast<double>(i) / approach), 0.0));
        for (int i = 0; i < period; ++i) {
            const double a = 2.0 * M_PI * i / period;
            loop.push_back(under(top.x() + radius_m * std::cos(a), top.z() + radius_m * std::sin(a)));
            // a continuous path (16 um and 6 um a knot round the circles, 32 um at most in
            // height round the ear's tip): a jump is a sweep that found another surface (an
            // ear above, the head below a thin ear, or one started inside the mesh)
            if (i > 0 && (loop[loop.size() - 1] - loop[loop.size() - 2]).norm() > 1e-3)
                throw std::logic_error("bench: the circle's sweep jumped more than 1 mm between two knots");
        }
        return std::make_unique<LoopDevice>(std::move(down), std::move(loop));
    }
    explicit SessionTickOnFullBunny(TickPath path, const haptics::ToolDesc& tool = {})
        : world(make_world(builtin_scene("bunny-full"), true)) {
        device = circle_under(world.objects.at(0).model, path);
        haptics::SessionSettings ss;
        ss.coupling.kind = CouplingDesc::Kind::HapticConstraint;
        ss.tool = tool;
        session = std::make_unique<haptics::HapticSession>(world, *device, ss);
        session->run_lockstep(1.3);  // onto the surface and round the first half circle
        const bool touching = session->tool_proxy() ? session->tool_proxy()->in_contact() : session->proxy().in_contact();
        if (!touching)  // the case would time a free proxy: say so, not a figure
            throw std::logic_error("bench: the tick cases' device path does not reach the bunny-full surface");
        k = std::lround(session->time_s() / session->tick_period_s());
    }
    void tick() { session->tick(static_cast<double>(++k) * session->tick_period_s()); }
    void step_if_due() {
        if ((k + 1) % session->ticks_per_step() == 0) session->physics_step();
    }
};

// The machine's own tail: a dependent chain of multiply-adds (no memory, no branch but the
// loop's), its length fixed once at start-up to take about `target_us`. Every call does the
// same work, so its p99 over its median is what interrupts and the hypervisor add to any call
// that long on this machine: the haptic ticks' tails read against it.
struct FixedWork {
    long iterations = 1;
    double sink = 0.0;
    explicit FixedWork(double target_us) {
        using clock = std::chrono::steady_clock;
        const long trial = 20000;
        double fastest_us = INFINITY;
        for (int k = 0; k < 20; ++k) {
            const auto t0 = clock::now();
            run(trial);
            fastest_us = std::min(fastest_us, std::chrono::duration<double, std::micro>(clock::now() - t0).count());
        }
        iterations = std::max(1L, std::lround(static_cast<double>(trial) * target_us / std::max(fastest_us, 1e-3)));
    }
    void run(long n) {
        double x = 1.0;
        for (long i = 0; i < n; ++i) x = x * 1.0000001 + 1e-9;
        sink += x;
        asm volatile("" : : "g"(&sink) : "memory");  // the result is used: the loop stays
    }
    void operator()() { run(iterations); }
};

// The 6-DOF tick's tool: 16 spheres of 1 mm in a 4 x 4 pad 6 mm across, in the grip's plane.
haptics::ToolDesc sixteen_sphere_pad() {
    haptics::ToolDesc t;
    t.name = "16-sphere pad";
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) {
            const Vec3 c(0.002 * i - 0.003, 0.0, 0.002 * j - 0.003);
            t.parts.push_back({c, c, 0.001});
        }
    return t;
}

}  // namespace

std::vector<BenchCase> headline_cases(bool quick) {
    const int scale = quick ? 1 : 4;
    std::vector<BenchCase> cases;
    // the physics cases once per SIMD path this CPU runs, interleaved in the same rounds
    // (each model placed once: a 10,000-particle placement takes seconds)
    const Model bunny = build_model(Deforming::plain(builtin_scene("bunny").objects.at(0)));
    const Model bunny10k = build_model(Deforming::plain(bunny_with(10000)));
    for (SimdPath path : kSimdPaths) {
        if (!simd_path_supported(path)) continue;
        auto s = std::make_shared<Deforming>(bunny, true, path);
        cases.push_back({"bunny_step", simd_path_name(path),
                         "Deform + Blend of the default bunny (80 particles, 458 vertices, n_s 10)", 40.0, false,
                         50 * scale, [s] { (*s)(); }, {}});
    }
    for (SimdPath path : kSimdPaths) {
        if (!simd_path_supported(path)) continue;
        auto s = std::make_shared<Deforming>(bunny10k, false, path);
        cases.push_back({"particles_10000", simd_path_name(path), "Deform of the full bunny with 10,000 particles (n_s 10)",
                         5000.0, false, 2 * scale, [s] { (*s)(); }, {}});
    }
    // the shipped high-resolution scenes on the default path: real time at 100 Hz with 30 %
    // headroom is a step (Deform + Blend) within 7 ms of its 10 ms
    {
        auto s = std::make_shared<Deforming>(build_model(Deforming::plain(builtin_scene("bunny-full").objects.at(0))), true,
                                             default_simd_path());
        cases.push_back({"full_bunny_step", "default",
                         "Deform + Blend of the bunny-full scene (1,839 vertices, 1,000 particles); 7 ms = 30 % headroom at 100 Hz",
                         7000.0, false, 10 * scale, [s] { (*s)(); }, {}});
    }
    {
        auto s = std::make_shared<Deforming>(build_model(Deforming::plain(builtin_scene("bunny-dense").objects.at(0))), true,
                                             default_simd_path());
        cases.push_back({"big_scene", "default",
                         "Deform + Blend of the bunny-dense scene (117,570 vertices, 10,000 particles); 7 ms = 30 % headroom at 100 Hz",
                         7000.0, false, scale, [s] { (*s)(); }, {}});
    }
    {
        auto s = std::make_shared<SessionTickOnFullBunny>(TickPath::Back);
        cases.push_back({"tick_full_bunny", "default",
                         "the whole 1 kHz tick on the bunny-full scene (3,674 triangles, 1 mm proxy, haptic constraint) "
                         "sliding round a 5 mm circle 2 mm deep on the bunny's deforming back, in contact at every tick; "
                         "the physics step untimed; the 3-DOF baseline of tool16_tick_full_bunny",
                         5.0, true, 500 * scale, [s] { s->tick(); },
                         // untimed, between ticks: the physics step every tenth tick (its
                         // refit is the physics side's work, timed as refit_full_bunny)
                         [s] { s->step_if_due(); }});
    }
    {
        auto s = std::make_shared<SessionTickOnFullBunny>(TickPath::EarTip);
        cases.push_back({"tick_ear_full_bunny", "default",
                         "that tick round the ear's tip (a circle 2 mm in radius, 2 mm deep): rolling over its creases, "
                         "the thin ear bending away from the scripted press (in contact on about half the ticks)",
                         5.0, true, 500 * scale, [s] { s->tick(); }, [s] { s->step_if_due(); }});
    }
    // the 6-DOF tick beside the 3-DOF one on the same path (the bunny's back): their p99s' ratio
    // is what the extra degrees cost
    {
        auto s = std::make_shared<SessionTickOnFullBunny>(TickPath::Back, sixteen_sphere_pad());
        cases.push_back({"tool16_tick_full_bunny", "default",
                         "the same tick with a 6-DOF tool of 16 spheres (1 mm, a 6 mm pad): the 6-DOF proxy, the "
                         "wrench, the contacts' shares, the haptic constraint for a tool",
                         20.0, true, 500 * scale, [s] { s->tick(); }, [s] { s->step_if_due(); }});
    }
    {
        auto s = std::make_shared<FixedWork>(7.0);
        cases.push_back({"fixed_work_7us", "default",
                         "a fixed arithmetic loop of about 7 us (the 6-DOF tick's median until 25 December): every call the same work, so "
                         "its p99 is this machine's own tail for a call that long",
                         0.0, true, 500 * scale, [s] { (*s)(); }, {}});
    }
    {
        auto s = std::make_shared<TickOnDeformingBunny>();
        auto n = std::make_shared<long>(0);
        cases.push_back({"proxy_full_bunny", "default",
                         "the proxy's part of the tick alone (update on the closed surface, the record's penetration query) on the full bunny, the same circle, the surface moving 0.15 mm every 10 ticks",
                         0.0, true, 500 * scale, [s] { s->tick(); },
                         [s, n] {
                             if (++*n % 10 == 0) s->step_surface();
                         }});
    }
    {
        const TriMesh m = full_bunny_8cm();
        auto bvh = std::make_shared<haptics::Bvh>();
        bvh->build(m.positions, m.triangles);
        auto surfaces = std::make_shared<std::vector<std::vector<Vec3>>>(
            std::vector<std::vector<Vec3>>{m.positions, moved(m.positions, 1e-3)});
        auto which = std::make_shared<int>(0);
        cases.push_back({"refit_full_bunny", "default", "the BVH refit of the full bunny after every vertex moved", 15.0,
                         false, 50 * scale, [bvh, surfaces, which] {
                             *which = 1 - *which;
                             bvh->refit((*surfaces)[static_cast<std::size_t>(*which)]);
                         }, {}});
    }
    return cases;
}

std::vector<BenchResult> run_cases(std::vector<BenchCase>& cases, int rounds) {
    using clock = std::chrono::steady_clock;
    std::vector<std::vector<double>> us(cases.size());
    for (std::size_t c = 0; c < cases.size(); ++c) us[c].reserve(static_cast<std::size_t>(rounds * cases[c].calls_per_round));
    for (int r = 0; r < rounds; ++r)
        for (std::size_t c = 0; c < cases.size(); ++c)
            for (int k = 0; k < cases[c].calls_per_round; ++k) {
                if (cases[c].before) cases[c].before();
                const auto t0 = clock::now();
                cases[c].call();
                us[c].push_back(std::chrono::duration<double, std::micro>(clock::now() - t0).count());
            }
    std::vector<BenchResult> out;
    for (std::size_t c = 0; c < cases.size(); ++c) {
        BenchResult r;
        r.name = cases[c].name;
        r.path = cases[c].path;
        r.what = cases[c].what;
        r.target_us = cases[c].target_us;
        r.target_is_p99 = cases[c].target_is_p99;
        r.samples = static_cast<long>(us[c].size());
        r.median_us = haptics::percentile(us[c], 0.5);
        r.p99_us = haptics::percentile(us[c], 0.99);
        out.push_back(r);
    }
    return out;
}

double speedup_over(const std::vector<BenchResult>& results, const BenchResult& r, const std::string& base_path) {
    for (const BenchResult& b : results)
        if (b.name == r.name && b.path == base_path && r.median_us > 0.0) return b.median_us / r.median_us;
    return 0.0;
}

}  // namespace oph::bench
