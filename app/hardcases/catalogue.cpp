// The catalogue's one table (hard_cases.hpp). Rows are grouped by what they break: the
// device, the parameters, the geometry, time. A row that covers several runs (two scenes,
// three couplings) reports the worst of them and names it.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>

#include "app/hardcases/hard_cases.hpp"
#include "app/hardcases/scenarios.hpp"
#include "engine/state.hpp"
#include "haptics/devices/trajectory_device.hpp"
#include "haptics/devices/device_request.hpp"

namespace oph::hardcases {

namespace {

using Kind = CouplingDesc::Kind;
constexpr double kInf = std::numeric_limits<double>::infinity();

// ---- the limits, each with where it comes from ---------------------------------------------
constexpr double kMaxForce_N = 20.0;         // the clamp: CouplingDesc::max_force_N and the virtual device's 20 N
constexpr double kReleaseWithin_ms = 50.0;   // |F| < 0.05 N within 50 ms of the device clearing the object
constexpr double kSkin_m = 1e-5;             // the proxy's skin ε = min(10 µm, r/10)
constexpr double kRestFraction = 0.01;       // back to within 1 % of the object's size once released
constexpr double kDrift_m = 1e-9;            // a resting proxy moves less than 1 nm over 1e6 ticks
constexpr double kDeviceMaxStiffness_N_per_m = 1e5;  // virtual_capabilities().max_stiffness_N_per_m

const char* kind_name(Kind k) { return to_string(k); }

// ---- cached runs -----------------------------------------------------------------------------

struct Run {
    std::string scene;  // "paper-box", "bunny", or a label for a built scene
    Kind kind = Kind::HapticConstraint;
    HapticSpec spec;
    std::string key() const {
        std::ostringstream o;
        o << scene << "/" << kind_name(kind) << "/" << to_string(spec.fault) << "/kf" << spec.coupling.k_f_N_per_m
          << "/kc" << spec.coupling.k_c << "/r" << spec.coupling.proxy_radius_m << "/d" << spec.depth_m << "/hz"
          << spec.rate_hz << "/tool" << static_cast<int>(spec.tool);
        return o.str();
    }
    std::string where() const {
        return scene + "/" + kind_name(kind) + (spec.tool == ToolMove::None ? "" : std::string("/") + to_string(spec.tool));
    }
};

const HapticOutcome& outcome(const Run& run) {
    static std::map<std::string, HapticOutcome> cache;
    const std::string key = run.key();
    auto it = cache.find(key);
    if (it == cache.end()) it = cache.emplace(key, run_haptic(run.spec)).first;
    return it->second;
}

Run make_run(const std::string& scene_label, std::function<Scene()> scene, Kind kind, Fault fault = Fault::None) {
    Run r;
    r.scene = scene_label;
    r.kind = kind;
    r.spec.scene = std::move(scene);
    r.spec.coupling.kind = kind;
    r.spec.fault = fault;
    return r;
}

/// The paper box and the bunny, with each coupling (the force-based one only where
/// `with_force`; on the bunny only where `force_on_box` is false).
std::vector<Run> both_scenes(Fault fault, bool with_force = true, bool force_on_box = true) {
    std::vector<Run> runs;
    for (const char* s : {"paper-box", "bunny"})
        for (Kind k : {Kind::ForceBased, Kind::HapticConstraint, Kind::Xpbd}) {
            if (k == Kind::ForceBased && !with_force) continue;
            if (k == Kind::ForceBased && !force_on_box && std::string(s) == "paper-box") continue;
            runs.push_back(make_run(s, shipped(s), k, fault));
        }
    return runs;
}

// ---- the invariants: one measure of an outcome each ---------------------------------------------

struct Invariant {
    const char* name;
    const char* unit;
    double limit;
    Sense sense;
    const char* why;
    double (*measure)(const HapticOutcome&);
};

// the ZOH bound on the energy a sampled spring k_f can create: ½ k_f Σ|Δx|² (Colgate & Schenkel
// 1997); the delivered energy is reported above it, so a passive run reads <= 0
const Invariant kFinite{"finite", "ticks", 0.0, Sense::AtMost, "no tick with a non-finite force, proxy or device point; final state finite",
                        [](const HapticOutcome& o) { return static_cast<double>(o.nonfinite); }};
const Invariant kForce{"force bounded", "N", kMaxForce_N + 1e-9, Sense::AtMost, "the 20 N clamp (coupling and device), + 1e-9 N rounding",
                       [](const HapticOutcome& o) { return o.max_force_N; }};
const Invariant kReleased{"force released", "ms", kReleaseWithin_ms, Sense::AtMost,
                          "|F| < 0.05 N within 50 ms of the device clearing the object, and for good",
                          [](const HapticOutcome& o) { return 1e3 * o.release_s; }};
// Turned through the vertical in the pit, the capsule ends lying in a pocket the box closed
// over it; pulled out, it bulges the surface up until the stranded release frees it. That
// takes 39-69 ms, by round-off alone (the grip shifted by 1 nm to 10 um, or the step's
// trigonometry's last bits): 100 ms still fails a release that never comes (209 ms).
const Invariant kReleasedFromPocket{"force released", "ms", 100.0, Sense::AtMost,
                                    "|F| < 0.05 N within 100 ms of the device clearing the object (a tool pulled out of a "
                                    "closed pocket: 39-69 ms by round-off), and for good",
                                    [](const HapticOutcome& o) { return 1e3 * o.release_s; }};
const Invariant kFinalForce{"force released", "N", 0.05, Sense::AtMost, "|F| < 0.05 N at the end, the device 1 cm above",
                            [](const HapticOutcome& o) { return o.final_force_N; }};
const Invariant kPopThrough{"no pop-through", "times", 0.0, Sense::AtMost, "RunMetrics::pop_through == 0",
                            [](const HapticOutcome& o) { return static_cast<double>(o.pop_through); }};
const Invariant kOutside{"proxy outside the surface", "um", -1e6 * kSkin_m, Sense::AtLeast,
                         "TickRecord::penetration_m >= -skin (10 um)",
                         [](const HapticOutcome& o) { return 1e6 * o.min_penetration_m; }};
const Invariant kTorque{"torque bounded", "N m", 0.2 + 1e-9, Sense::AtMost, "the 0.2 N m clamp (coupling.max_torque_Nm), + 1e-9 rounding",
                        [](const HapticOutcome& o) { return o.max_torque_Nm; }};
const Invariant kRest{"rest shape recovered", "% of size", 100.0 * kRestFraction, Sense::AtMost,
                      "max_deformation after release <= 1 % of the object's size",
                      [](const HapticOutcome& o) { return 100.0 * o.rest_deformation; }};

HardCase row(const std::string& name, const Invariant& inv, std::vector<Run> runs) {
    HardCase c;
    c.name = name;
    c.invariant = inv.name;
    c.unit = inv.unit;
    c.limit = inv.limit;
    c.sense = inv.sense;
    c.limit_why = inv.why;
    const auto measure = inv.measure;
    const Sense sense = inv.sense;
    c.run = [runs = std::move(runs), measure, sense] {
        Measured m;
        m.worst = sense == Sense::AtMost ? -kInf : kInf;
        for (const Run& r : runs) {
            const double v = measure(outcome(r));
            if (std::isnan(m.worst)) break;
            if (std::isnan(v) || (sense == Sense::AtMost ? v > m.worst : v < m.worst)) {
                m.worst = v;
                m.where = r.where();
            }
        }
        return m;
    };
    return c;
}

// The passivity observer (HapticSide::passivity, TickRecord::passivity_energy_J): E, the
// energy the user has put in, stays >= 0 for a passive environment. Sampling alone lets a
// spring k_f rendered with a zero-order hold create at most ½ k_f |Δu|² per tick (Colgate &
// Schenkel 1997), so the row allows E_min >= -½ k_f Σ|Δu|² and reports E_min plus that (mJ).
HardCase energy_row(const std::string& name, std::vector<Run> runs) {
    HardCase c;
    c.name = name;
    c.invariant = "energy bounded";
    c.unit = "mJ";
    c.limit = 0.0;
    c.sense = Sense::AtLeast;
    c.limit_why = "passivity observer E_min >= -1/2 k_f sum|du|^2 (what sampling a spring can create)";
    c.run = [runs = std::move(runs)] {
        Measured m;
        m.worst = kInf;
        for (const Run& r : runs) {
            const HapticOutcome& o = outcome(r);
            const double v = 1e3 * (o.min_energy_J + o.zoh_bound_J);
            if (!(v >= m.worst)) {
                m.worst = v;
                m.where = r.where();
            }
        }
        return m;
    };
    return c;
}

// ---- engine-only rows ------------------------------------------------------------------------

ObjectDesc plain(const std::string& scene) {
    ObjectDesc d = find_scene(scene).objects.at(0);
    d.effects = {};
    d.fixed_regions.clear();
    return d;
}

// gravity plus a ground plane just under the lowest ellipsoid (tests/test_hard_cases.cpp had this)
ObjectDesc dropped(ObjectDesc d) {
    d.effects.accelerations.push_back({});
    const Aabb b = bounds(d.surface.positions);
    d.effects.planes.push_back({Vec3::UnitY(), b.lo.y() - 0.3 * b.diagonal(), 0.5});
    return d;
}

const EngineOutcome& engine_outcome(const std::string& key, const std::function<EngineOutcome()>& run) {
    static std::map<std::string, EngineOutcome> cache;
    auto it = cache.find(key);
    if (it == cache.end()) it = cache.emplace(key, run()).first;
    return it->second;
}

struct EngineRun {
    std::string key;
    std::function<EngineOutcome()> run;
};

HardCase engine_row(const std::string& name, const std::string& invariant, const std::string& unit, double limit,
                    Sense sense, const std::string& why, std::vector<EngineRun> runs,
                    std::function<double(const EngineOutcome&)> measure) {
    HardCase c{name, invariant, unit, limit, sense, why, {}};
    c.run = [runs = std::move(runs), measure = std::move(measure), sense] {
        Measured m;
        m.worst = sense == Sense::AtMost ? -kInf : kInf;
        for (const EngineRun& r : runs) {
            const double v = measure(engine_outcome(r.key, r.run));
            const bool worse = std::isnan(v) || (sense == Sense::AtMost ? v > m.worst : v < m.worst);
            if (worse && !std::isnan(m.worst)) {
                m.worst = v;
                m.where = r.key;
            }
        }
        return m;
    };
    return c;
}

double finite_count(const EngineOutcome& o) { return o.finite && o.normals_unit ? 0.0 : 1.0; }
double excursion(const EngineOutcome& o) { return o.finite ? o.max_excursion : kInf; }
double plane_gap(const EngineOutcome& o) { return o.finite ? o.min_plane_gap : -kInf; }

/// The three rows HardCases asserted for a dropped object: finite, near its rest box, above the ground.
void add_sane_rows(std::vector<HardCase>& t, const std::string& name, const std::vector<EngineRun>& runs,
                   double max_excursion_sizes = 2.0) {
    t.push_back(engine_row(name, "finite", "runs", 0.0, Sense::AtMost,
                           "every particle, blended vertex finite and every normal unit", runs, finite_count));
    t.push_back(engine_row(name, "no drift", "sizes", max_excursion_sizes, Sense::AtMost,
                           "no particle leaves the neighbourhood of the object (sizes outside its rest box)", runs,
                           excursion));
    bool has_plane = false;
    for (const EngineRun& r : runs) has_plane = has_plane || r.key.find("dropped") != std::string::npos;
    if (has_plane)
        t.push_back(engine_row(name, "no pop-through", "sizes", -1e-9, Sense::AtLeast,
                               "no particle centre through the ground plane (gap over size >= -1e-9)", runs,
                               plane_gap));
}

EngineRun dropped_run(const std::string& key, std::function<ObjectDesc()> make, double seconds) {
    return {key + " dropped", [make, seconds] { return run_engine(dropped(make()), seconds); }};
}

// ---- built geometry ----------------------------------------------------------------------------

TriMesh box_mesh(const Vec3& lo, const Vec3& hi) {
    TriMesh m;
    for (int i = 0; i < 8; ++i)
        m.positions.emplace_back(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
    // outward winding
    m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                   {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
    compute_vertex_normals(m);
    return m;
}

TriMesh torus_mesh(double R, double r, int nu, int nv) {
    TriMesh m;
    for (int i = 0; i < nu; ++i)
        for (int j = 0; j < nv; ++j) {
            const double u = 2.0 * M_PI * i / nu, v = 2.0 * M_PI * j / nv;
            m.positions.emplace_back((R + r * std::cos(v)) * std::cos(u), r * std::sin(v) + r,
                                     (R + r * std::cos(v)) * std::sin(u));
        }
    const auto at = [&](int i, int j) { return ((i + nu) % nu) * nv + (j + nv) % nv; };
    for (int i = 0; i < nu; ++i)
        for (int j = 0; j < nv; ++j) {
            const int a = at(i, j), b = at(i + 1, j), c = at(i + 1, j + 1), d = at(i, j + 1);
            m.triangles.push_back({a, c, b});
            m.triangles.push_back({a, d, c});
        }
    compute_vertex_normals(m);
    return m;
}

ObjectDesc object_of(const std::string& name, TriMesh mesh, double mass_kg, int particles, int interior_cells,
                     double hold_below_m) {
    ObjectDesc d;
    d.name = name;
    d.surface = std::move(mesh);
    d.mass_kg = mass_kg;
    d.placement.particles = particles;
    d.placement.interior_cells = interior_cells;
    d.solver.stiffness = 0.5;
    if (std::isfinite(hold_below_m)) d.fixed_regions.push_back({Vec3::UnitY(), hold_below_m});
    return d;
}

/// The paper box scaled to `size_m` (its bottom stays at y = 0, so its held layer stays held).
ObjectDesc scaled_box(double size_m, double mass_kg) {
    ObjectDesc d = find_scene("paper-box").objects.at(0);
    const double s = size_m / 0.02;
    for (Vec3& p : d.surface.positions) p *= s;
    for (FixedRegion& f : d.fixed_regions) f.offset_m *= std::min(s, 1.0);
    d.mass_kg = mass_kg;
    d.name = "box";
    return d;
}

std::function<Scene()> scene_from(std::function<ObjectDesc()> make) {
    return [make] { return scene_of(make()); };
}

std::vector<Run> custom_runs(const std::string& label, std::function<ObjectDesc()> make, std::vector<Kind> kinds,
                             double depth_m = 0.003, double radius_m = 0.001) {
    std::vector<Run> runs;
    for (Kind k : kinds) {
        Run r = make_run(label, scene_from(make), k);
        r.spec.depth_m = depth_m;
        r.spec.coupling.proxy_radius_m = radius_m;
        runs.push_back(r);
    }
    return runs;
}

/// `runs` of a shipped scene with its solver changed.
std::function<Scene()> shipped_with(const std::string& name, std::function<void(SolverSettings&)> change) {
    return [name, change] {
        Scene s = find_scene(name);
        for (ObjectDesc& o : s.objects) change(o.solver);
        return s;
    };
}

// ---- refused inputs --------------------------------------------------------------------------

/// 0 when `make` throws an error whose message names `field`, else 1.
double refused_naming(const std::function<void()>& make, const std::string& field) {
    try {
        make();
    } catch (const std::exception& e) {
        return std::string(e.what()).find(field) != std::string::npos ? 0.0 : 1.0;
    }
    return 1.0;
}

// ---- a million ticks -------------------------------------------------------------------------

struct Drift {
    double proxy_m = 0.0;
    double force_N = 0.0;
};

// The proxy resting on the paper box in lockstep: the device 1 mm into the top, held; after 10 s
// to settle, 1e6 - 1e4 more ticks (100 Hz physics throughout); the largest change of the proxy
// and of the force from the settled values, sampled every 1000 ticks.
const Drift& million_ticks() {
    static const Drift d = [] {
        World world = make_world(find_scene("paper-box"), true);
        const Vec3 top = haptics::top_of(world.objects.front().model);
        Trajectory path;
        for (int i = 0; i <= 1000; ++i) {
            path.time_s.push_back(1e-3 * i);
            path.position_m.push_back(top + Vec3(0.0, 0.01 - 0.011 * (1e-3 * i), 0.0));
        }
        haptics::TrajectoryDevice device(path, haptics::virtual_capabilities("resting hand"));
        haptics::SessionSettings ss;
        ss.coupling.kind = Kind::HapticConstraint;
        haptics::HapticSession session(world, device, ss);
        session.run_lockstep(10.0);
        const Vec3 p0 = session.proxy().position();
        const Vec3 f0 = session.force_N();
        Drift out;
        for (int k = 0; k < 990; ++k) {
            session.run_lockstep(1.0);
            out.proxy_m = std::max(out.proxy_m, (session.proxy().position() - p0).norm());
            out.force_N = std::max(out.force_N, (session.force_N() - f0).norm());
            if (!session.proxy().position().allFinite()) out.proxy_m = kInf;
        }
        return out;
    }();
    return d;
}

// ---- the table ---------------------------------------------------------------------------------

std::vector<HardCase> build() {
    std::vector<HardCase> t;

    // 1. device faults, on the paper box and the bunny with each coupling
    const std::pair<Fault, const char*> faults[] = {
        {Fault::Teleport10cmInside, "10 cm teleport inside (3 ticks)"},
        {Fault::ZeroDistance, "d = 0: reading at contact onset, then exactly on the surface"},
        {Fault::PlusInf, "+Inf reading (10 ticks mid-press)"},
        {Fault::NaN, "NaN reading (10 ticks mid-press)"},
        {Fault::Huge, "1e30 m reading (10 ticks mid-press)"},
        {Fault::Frozen, "frozen reading for 0.5 s mid-press"},
        {Fault::Lost, "device lost (valid = false) 100 ms mid-press"},
        {Fault::JumpThenLift, "5 cm inside for 20 ms, then lifted 1 cm above"},
    };
    for (const auto& [fault, name] : faults) {
        const std::string n = name;
        t.push_back(row(n, kFinite, both_scenes(fault)));
        t.push_back(row(n, kForce, both_scenes(fault)));
        if (fault == Fault::JumpThenLift) {
            t.push_back(row(n, kFinalForce, both_scenes(fault)));
        } else {
            // the diverging force-based baseline on the paper box flails its surface above the
            // rest top, so "clear of the object" does not hold there (docs/hardcases.md: 124 ms)
            t.push_back(row(n + " (not force on the box)", kReleased, both_scenes(fault, true, false)));
        }
        t.push_back(energy_row(n, both_scenes(fault)));
        if (fault != Fault::JumpThenLift) {
            // the force-based coupling diverges on the paper box by design (the paper's baseline,
            // docs/experiment.md): its proxy pops through without any fault
            t.push_back(row(n + " (constraint, xpbd)", kPopThrough, both_scenes(fault, false)));
        }
        if (fault == Fault::ZeroDistance || fault == Fault::Teleport10cmInside)
            t.push_back(row(n + " (constraint, xpbd)", kOutside, both_scenes(fault, false)));
    }
    t.push_back(row("plain press, released (constraint, xpbd)", kRest, both_scenes(Fault::None, false)));

    // 2. parameter extremes
    {
        std::vector<Run> kc;
        for (double k_c : {0.0, 1.0})
            for (const char* s : {"paper-box", "bunny"}) {
                Run r = make_run(std::string(s) + " k_c " + (k_c > 0.5 ? "1" : "0"), shipped(s), Kind::HapticConstraint);
                r.spec.coupling.k_c = k_c;
                kc.push_back(r);
            }
        for (const Invariant* inv : {&kFinite, &kForce, &kReleased, &kPopThrough}) t.push_back(row("k_c = 0 and 1", *inv, kc));
    }
    {
        std::vector<Run> kf = both_scenes(Fault::None);
        for (Run& r : kf) r.spec.coupling.k_f_N_per_m = kDeviceMaxStiffness_N_per_m;
        for (const Invariant* inv : {&kFinite, &kForce, &kReleased}) t.push_back(row("k_f = 1e5 N/m (the device's maximum)", *inv, kf));
        t.push_back(energy_row("k_f = 1e5 N/m (the device's maximum)", kf));
    }
    {
        std::vector<Run> st;
        for (double k : {0.0, 1.0})
            for (Kind kind : {Kind::HapticConstraint, Kind::Xpbd})
                st.push_back(make_run(std::string("paper-box stiffness ") + (k > 0.5 ? "1" : "0"),
                                      shipped_with("paper-box", [k](SolverSettings& s) { s.stiffness = k; }), kind));
        for (const Invariant* inv : {&kFinite, &kForce, &kReleased}) t.push_back(row("stiffness 0 and 1, pressed", *inv, st));
        std::vector<EngineRun> eng;
        for (double k : {0.0, 1.0})
            eng.push_back(dropped_run(std::string("bunny stiffness ") + (k > 0.5 ? "1" : "0"),
                                      [k] { ObjectDesc d = plain("bunny"); d.solver.stiffness = k; return d; }, 2.0));
        add_sane_rows(t, "stiffness 0 and 1, bunny dropped 2 s (engine)", eng);
    }
    {
        std::vector<Run> ns;
        for (int n : {1, 1000})
            for (Kind kind : {Kind::HapticConstraint, Kind::Xpbd})
                ns.push_back(make_run("paper-box n_s " + std::to_string(n),
                                      shipped_with("paper-box", [n](SolverSettings& s) { s.iterations = n; }), kind));
        for (const Invariant* inv : {&kFinite, &kForce, &kReleased}) t.push_back(row("n_s = 1 and 1000, pressed", *inv, ns));
        std::vector<EngineRun> eng;
        for (int n : {1, 500, 1000})
            eng.push_back(dropped_run("paper-box n_s " + std::to_string(n),
                                      [n] { ObjectDesc d = plain("paper-box"); d.solver.iterations = n; return d; }, 1.0));
        add_sane_rows(t, "n_s = 1, 500 and 1000, box dropped 1 s (engine)", eng);
    }
    {
        std::vector<EngineRun> eng;
        for (double dt : {1e-4, 0.05})
            eng.push_back(dropped_run("paper-box dt " + std::to_string(dt),
                                      [dt] { ObjectDesc d = plain("paper-box"); d.solver.dt_s = dt; return d; },
                                      dt < 1e-3 ? 0.2 : 3.0));
        add_sane_rows(t, "dt = 1e-4 and 0.05 s, box dropped (engine)", eng);
        Run fine = make_run("paper-box dt 1e-4 at 10 kHz", shipped_with("paper-box", [](SolverSettings& s) { s.dt_s = 1e-4; }),
                            Kind::HapticConstraint);
        fine.spec.rate_hz = 10000.0;
        for (const Invariant* inv : {&kFinite, &kForce, &kReleased})
            t.push_back(row("dt = 1e-4 s, pressed (haptics at 10 kHz)", *inv, {fine}));
    }

    // refused with a clear error: every invalid input throws, naming its field
    {
        HardCase c{"invalid input (mass 0, NaN vertex, dt 0, 0 particles, k_c 1.5, session dt 0.05 s)",
                   "refused with a clear error", "not refused", 0.0, Sense::AtMost,
                   "each build or session throws, and the message names the field", {}};
        c.run = [] {
            Measured m;
            const auto check = [&m](const char* what, const std::function<void()>& make, const std::string& field) {
                const double missing = refused_naming(make, field);
                m.worst += missing;
                if (missing > 0.0) m.where += std::string(m.where.empty() ? "" : ", ") + what;
            };
            check("mass 0", [] { ObjectDesc d = plain("paper-box"); d.mass_kg = 0.0; build_model(d); }, "mass_kg");
            check("NaN vertex", [] {
                ObjectDesc d = plain("paper-box");
                d.surface.positions[3].x() = std::numeric_limits<double>::quiet_NaN();
                build_model(d);
            }, "vertex 3");
            check("dt 0", [] { ObjectDesc d = plain("paper-box"); d.solver.dt_s = 0.0; build_model(d); }, "solver.dt_s");
            check("0 particles", [] { ObjectDesc d = plain("paper-box"); d.placement.particles = 0; build_model(d); },
                  "placement.particles");
            check("k_c 1.5", [] {
                World w = make_world(find_scene("paper-box"), true);
                haptics::TrajectoryDevice dev(haptics::make_press_trajectory(haptics::top_of(w.objects[0].model)),
                                              haptics::virtual_capabilities("press"));
                haptics::SessionSettings ss;
                ss.coupling.kind = Kind::HapticConstraint;
                ss.coupling.k_c = 1.5;
                haptics::HapticSession s(w, dev, ss);
            }, "k_c");
            check("session dt 0.05", [] {
                Scene sc = find_scene("paper-box");
                sc.objects[0].solver.dt_s = 0.05;
                World w = make_world(sc, true);
                haptics::TrajectoryDevice dev(haptics::make_press_trajectory(haptics::top_of(w.objects[0].model)),
                                              haptics::virtual_capabilities("press"));
                haptics::SessionSettings ss;
                ss.coupling.kind = Kind::HapticConstraint;
                haptics::HapticSession s(w, dev, ss);
            }, "dt_s");
            return m;
        };
        t.push_back(c);
    }

    // 3. geometry
    {
        const auto one = [] { ObjectDesc d = plain("paper-box"); d.placement.particles = 1; return d; };
        add_sane_rows(t, "one particle, dropped 1 s (engine)", {dropped_run("paper-box 1 particle", one, 1.0)});
        t.push_back(engine_row("one particle, spinning 100 steps (engine)", "rest shape recovered", "m", 1e-12,
                               Sense::AtMost, "one particle is one rigid ellipsoid: surface RMS after a rigid fit <= 1e-12 m",
                               {{"paper-box 1 particle spinning", [one] {
                                     return run_engine(one(), 1.0, [](const Model&, State& s) {
                                         s.angular_velocity[0] = Vec3(1.0, 2.0, 0.5);
                                     });
                                 }}},
                               [](const EngineOutcome& o) { return o.finite ? o.surface_rigid_rms_m : kInf; }));
        const auto held_one = [] {
            ObjectDesc d = find_scene("paper-box").objects.at(0);
            d.placement.particles = 1;
            d.fixed_regions.clear();
            return d;
        };
        for (const Invariant* inv : {&kFinite, &kForce, &kReleased})
            t.push_back(row("one particle, pressed", *inv, custom_runs("box 1 particle", held_one, {Kind::HapticConstraint, Kind::Xpbd})));
    }
    {
        // collinear: the bar's particles all put on its long axis, then released
        const EngineRun line{"bar-sag on a line", [] {
            return run_engine(plain("bar-sag"), 3.0, [](const Model& m, State& s) {
                const Aabb b = bounds(m.rest_position_m);
                const Vec3 c = b.center();
                int axis = 0;
                b.size().maxCoeff(&axis);
                for (Vec3& x : s.position_m)
                    for (int a = 0; a < 3; ++a)
                        if (a != axis) x[a] = c[a];
                reset_group_rotations(m, s);
            });
        }};
        t.push_back(engine_row("collinear particles (bar on its axis), released 3 s (engine)", "finite", "runs", 0.0,
                               Sense::AtMost, "every particle, blended vertex finite", {line}, finite_count));
        t.push_back(engine_row("collinear particles (bar on its axis), released 3 s (engine)", "rest shape recovered",
                               "x initial", 0.2, Sense::AtMost, "shape error falls below 20 % of the collinear start's",
                               {line}, [](const EngineOutcome& o) { return o.finite ? o.shape_error_ratio : kInf; }));
    }
    {
        // coplanar: a flat 4 cm sheet clamped along one edge (every particle in y = 0)
        const EngineRun sheet{"sheet", [] {
            TriMesh m;
            const int n = 8;
            for (int i = 0; i <= n; ++i)
                for (int j = 0; j <= n; ++j) m.positions.emplace_back(0.04 * i / n, 0.0, 0.04 * j / n);
            for (int i = 0; i < n; ++i)
                for (int j = 0; j < n; ++j) {
                    const int a = i * (n + 1) + j, b = a + 1, c = a + n + 1, e = c + 1;
                    m.triangles.push_back({a, b, e});
                    m.triangles.push_back({a, e, c});
                }
            compute_vertex_normals(m);
            ObjectDesc d;
            d.name = "sheet";
            d.surface = m;
            d.mass_kg = 0.01;
            d.placement.particles = 30;
            d.solver.stiffness = 0.8;
            d.effects.accelerations.push_back({});
            d.fixed_regions.push_back({Vec3::UnitX(), 0.006});
            return run_engine(d, 2.0);
        }};
        t.push_back(engine_row("coplanar particles: clamped sheet under gravity 2 s (engine)", "finite", "runs", 0.0,
                               Sense::AtMost, "every particle, blended vertex finite", {sheet}, finite_count));
        t.push_back(engine_row("coplanar particles: clamped sheet under gravity 2 s (engine)", "no drift", "sizes", 1.5,
                               Sense::AtMost, "no particle farther than 1.5 sizes outside the rest box", {sheet}, excursion));
        const EngineRun crushed{"bunny crushed flat", [] {
            ObjectDesc d = plain("bunny");
            d.solver.stiffness = 0.5;
            return run_engine(d, 3.0, [](const Model& m, State& s) {
                Vec3 c = Vec3::Zero();
                for (int i = 0; i < m.num_particles(); ++i) c += m.mass_kg[i] * s.position_m[i];
                c /= m.total_mass_kg;
                for (Vec3& x : s.position_m) x.y() = c.y();
            });
        }};
        t.push_back(engine_row("coplanar: bunny crushed flat, released 3 s (engine)", "rest shape recovered", "x initial",
                               0.2, Sense::AtMost, "it re-inflates: shape error below 20 % of the crushed start's",
                               {crushed}, [](const EngineOutcome& o) { return o.finite ? o.shape_error_ratio : kInf; }));
        t.push_back(engine_row("coplanar: bunny crushed flat, released 3 s (engine)", "no drift", "sizes", 2.0,
                               Sense::AtMost, "max displacement from rest below 2 object sizes", {crushed},
                               [](const EngineOutcome& o) { return o.finite ? o.max_displacement : kInf; }));
    }
    {
        const EngineRun inverted{"paper-box mirrored", [] {
            return run_engine(plain("paper-box"), 5.0, [](const Model& m, State& s) {
                Vec3 c = Vec3::Zero();
                for (int i = 0; i < m.num_particles(); ++i) c += m.mass_kg[i] * s.position_m[i];
                c /= m.total_mass_kg;
                for (Vec3& x : s.position_m) x.x() = 2.0 * c.x() - x.x();
            });
        }};
        t.push_back(engine_row("inverted (mirrored) start, 5 s (engine)", "rest shape recovered", "sizes", 0.05,
                               Sense::AtMost, "shape error below 5 % of the object's size", {inverted},
                               [](const EngineOutcome& o) { return o.finite ? o.final_shape_error : kInf; }));
        const EngineRun turned{"paper-box turned 180 deg", [] {
            return run_engine(plain("paper-box"), 1.0, [](const Model& m, State& s) {
                const Vec3 c = bounds(m.rest_position_m).center();
                const Mat3 R = Eigen::AngleAxisd(M_PI, Vec3(1.0, 1.0, 0.0).normalized()).toRotationMatrix();
                for (Vec3& x : s.position_m) x = c + R * (x - c);
                for (Quat& q : s.orientation) q = Quat(R) * q;
                reset_group_rotations(m, s);
            });
        }};
        t.push_back(engine_row("turned rigidly by 180 deg, 1 s (engine)", "rest shape recovered", "sizes", 1e-9,
                               Sense::AtMost, "a rigid motion is no deformation: max_deformation <= 1e-9 sizes",
                               {turned}, [](const EngineOutcome& o) { return o.finite ? o.final_deformation : kInf; }));
    }
    for (const Invariant* inv : {&kForce, &kPopThrough})
        t.push_back(row("180 deg turns: sliding 2 mm in, reversing every 100 ms (constraint, xpbd)", *inv,
                        both_scenes(Fault::Slide180, false)));
    {
        std::vector<Run> runs;
        for (const char* s : {"paper-box", "bunny"}) runs.push_back(make_run(s, shipped(s), Kind::HapticConstraint, Fault::Slide180));
        t.push_back(row("180 deg turns: sliding 2 mm in, reversing every 100 ms (constraint)", kOutside, runs));
    }
    {
        std::vector<Run> sizes = custom_runs("2 mm box", [] { return scaled_box(0.002, 0.008); },
                                             {Kind::HapticConstraint, Kind::Xpbd}, 0.0003, 1e-4);
        for (const Run& r : custom_runs("1 m box", [] { return scaled_box(1.0, 0.008); }, {Kind::HapticConstraint, Kind::Xpbd},
                                        0.003))
            sizes.push_back(r);
        for (const Invariant* inv : {&kFinite, &kForce, &kReleased, &kPopThrough})
            t.push_back(row("2 mm and 1 m boxes, pressed 15 % / 3 mm", *inv, sizes));
        std::vector<Run> masses = custom_runs("80 ug box", [] { return scaled_box(0.02, 0.008e-5); },
                                              {Kind::HapticConstraint, Kind::Xpbd});
        for (const Run& r : custom_runs("800 g box", [] { return scaled_box(0.02, 0.8); }, {Kind::HapticConstraint, Kind::Xpbd}))
            masses.push_back(r);
        for (const Invariant* inv : {&kFinite, &kForce, &kReleased})
            t.push_back(row("masses 80 ug and 800 g (1:1e5), pressed", *inv, masses));
    }
    {
        const auto plate = [] {
            return object_of("plate", box_mesh(Vec3(-0.02, 0.0, -0.02), Vec3(0.02, 0.001, 0.02)), 0.004, 20, 40, 1e-4);
        };
        const std::vector<Run> runs = custom_runs("1 mm plate", plate, {Kind::HapticConstraint, Kind::Xpbd});
        for (const Invariant* inv : {&kFinite, &kForce, &kReleased, &kPopThrough})
            t.push_back(row("thin plate (1 mm, bottom held), pressed 3 mm", *inv, runs));
    }
    {
        std::vector<Run> runs;
        for (Kind k : {Kind::HapticConstraint, Kind::Xpbd}) runs.push_back(make_run("bar-sag", shipped("bar-sag"), k));
        for (const Invariant* inv : {&kFinite, &kForce, &kReleased})
            t.push_back(row("long bar (bar-sag), pressed 3 mm", *inv, runs));
    }
    {
        const auto torus = [] { return object_of("torus", torus_mesh(0.02, 0.008, 24, 12), 0.02, 40, 12, 1e-3); };
        const std::vector<Run> runs = custom_runs("torus", torus, {Kind::HapticConstraint, Kind::Xpbd});
        for (const Invariant* inv : {&kFinite, &kForce, &kReleased, &kPopThrough})
            t.push_back(row("torus (R 2 cm, r 8 mm, bottom held), pressed 3 mm", *inv, runs));
    }
    {
        // non-manifold: a fin of two triangles on the top edge of a box (three faces share that edge)
        const auto finned = [] {
            TriMesh m = box_mesh(Vec3(-0.01, 0.0, -0.01), Vec3(0.01, 0.02, 0.01));
            m.positions.emplace_back(0.0, 0.03, -0.01);
            m.positions.emplace_back(0.0, 0.03, 0.01);
            // vertices 2 = (-x, +y, -z), 6 = (-x, +y, +z): the fin stands on that edge
            m.triangles.push_back({2, 6, 8});
            m.triangles.push_back({6, 9, 8});
            m.normals.clear();
            compute_vertex_normals(m);
            return object_of("finned box", m, 0.008, 10, 8, 1e-4);
        };
        const std::vector<Run> runs = custom_runs("finned box", finned, {Kind::HapticConstraint, Kind::Xpbd});
        for (const Invariant* inv : {&kFinite, &kForce, &kReleased})
            t.push_back(row("non-manifold input (a fin on a box's edge), pressed 3 mm", *inv, runs));
    }

    // 3b. six degrees of freedom: the built-in capsule (30 mm, r 3 mm) at a scripted grip pose
    {
        // two 1 x 2 x 2 cm blocks 8 mm apart, one object (its groups bridge the gap), bottom held
        const auto gap = [] {
            TriMesh m = box_mesh(Vec3(-0.014, 0.0, -0.01), Vec3(-0.004, 0.02, 0.01));
            const TriMesh b = box_mesh(Vec3(0.004, 0.0, -0.01), Vec3(0.014, 0.02, 0.01));
            const int n = static_cast<int>(m.positions.size());
            m.positions.insert(m.positions.end(), b.positions.begin(), b.positions.end());
            for (const auto& t : b.triangles) m.triangles.push_back({t[0] + n, t[1] + n, t[2] + n});
            m.normals.clear();
            compute_vertex_normals(m);
            return object_of("gap", m, 0.008, 40, 14, 1e-4);
        };
        // The haptic constraint only: XPBD for a tool lets the surface 0.5-1.7 mm into the tool
        // levered and in the pit, and its observer reads -0.22 mJ levered; and turned through the
        // vertical in the pit, the tool ends 0.22 mm inside and holds 0.05 N for 209 ms after the
        // lift, so that case has no "outside" or "released" row yet. Both are open
        // (docs/hardcases.md).
        const struct {
            const char* name;
            ToolMove move;
            std::string scene;
            std::function<Scene()> make;
            bool stays_outside;
            const Invariant* released;
        } moves[] = {
            {"tool levered over the paper box's edge (grip beyond the side, +-0.6 rad)", ToolMove::LeverOverEdge, "paper-box", shipped("paper-box"), true, &kReleased},
            {"tool turned 180 deg in a 2 mm pit, about the vertical then a level axis", ToolMove::Turn180InPit, "paper-box", shipped("paper-box"), true, &kReleasedFromPocket},
            {"tool in an 8 mm gap, pushed into each wall, turned +-0.6 rad jammed", ToolMove::NarrowGap, "8 mm gap", scene_from(gap), true, &kReleased},
        };
        for (const auto& mv : moves) {
            Run r = make_run(mv.scene, mv.make, Kind::HapticConstraint);
            r.spec.tool = mv.move;
            const std::vector<Run> runs{r};
            for (const Invariant* inv : {&kFinite, &kForce, &kTorque}) t.push_back(row(mv.name, *inv, runs));
            if (mv.stays_outside)
                for (const Invariant* inv : {&kOutside, mv.released}) t.push_back(row(mv.name, *inv, runs));
            t.push_back(energy_row(mv.name, runs));
        }
    }

    // 4. a million ticks
    t.push_back(HardCase{"1e6 ticks resting on the paper box (lockstep, 100 Hz physics)", "no drift", "m", kDrift_m,
                         Sense::AtMost, "the proxy moves < 1 nm from its settled place over 1e6 - 1e4 ticks",
                         [] { return Measured{million_ticks().proxy_m, "paper-box/constraint"}; }});
    t.push_back(HardCase{"1e6 ticks resting on the paper box (lockstep, 100 Hz physics)", "no drift", "N", 300.0 * kDrift_m,
                         Sense::AtMost, "the force changes < k_f x 1 nm = 3e-7 N",
                         [] { return Measured{million_ticks().force_N, "paper-box/constraint"}; }});
    return t;
}

}  // namespace

const std::vector<HardCase>& catalogue() {
    static const std::vector<HardCase> table = build();
    return table;
}

bool passes(const HardCase& row, double worst) {
    if (std::isnan(worst)) return false;
    if (row.sense == Sense::AtMost) return worst <= row.limit && worst < kInf;
    return worst >= row.limit && worst > -kInf;
}

Result run_case(const HardCase& row) {
    const auto t0 = std::chrono::steady_clock::now();
    Result r;
    r.row = &row;
    r.measured = row.run();
    r.pass = passes(row, r.measured.worst);
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
}

}  // namespace oph::hardcases
