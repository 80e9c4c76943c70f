// `demo`: the point of the project in one command. The default scene (the bunny) is pressed
// twice by the same scripted press (down onto its top, 5 mm in, held, back up), played in
// lockstep (deterministic, faster than real time) at the paper's k_f: once through the
// force-based virtual coupling, once through the haptic constraint. It prints one line per
// coupling (hold peak-to-peak force, penetration, pop-throughs, step and tick times) and
// draws the two dented bunnies (DIR/demo.png) and the two force traces (DIR/forces.png).
//
// The presses are the paper experiment's (haptics::run_press, with its settings: no
// passivity controller, no physics guard); the metrics are measure_run's, the percentiles
// haptics::percentile; the pictures go through the app's renderer (render/) offscreen and
// the report's plots (app/report/).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "app/cli/commands.hpp"
#include "app/cli/json_output.hpp"
#include "app/cli/options.hpp"
#include "app/core/app_core.hpp"
#include "app/experiment/paper_experiment.hpp"
#include "app/report/plot.hpp"
#include "app/shell/snapshot_image.hpp"
#include "haptics/rt/stats.hpp"

namespace oph::cli {
namespace {

namespace fs = std::filesystem;

constexpr double kPaperKf_N_per_m = 300.0;  ///< the paper's highest k_f (method.md section 6)
constexpr double kPaperKc = 0.225;          ///< the paper's k_c for it
constexpr int kPanelW = 560, kPanelH = 420;  ///< each bunny's view in demo.png (pixels)
constexpr int kCloseUpH = 300;               ///< each close-up's height (pixels)
constexpr double kCloseUpHalf_m = 0.005;     ///< a close-up frames 2 x this around the spring

const char* kDemoAbout =
    "Presses the default scene (the bunny: 458 vertices, 80 particles, 8 cm, stiffness 0.5)\n"
    "with the same scripted press (0.5 s down to its top, 1 s pressing 5 mm in, 1 s held,\n"
    "1 s back up) twice, in lockstep (1 kHz ticks, a physics step every 10 ms; deterministic,\n"
    "faster than real time), at the paper's k_f = 300 N/m: through the force-based virtual\n"
    "coupling, and through the haptic constraint (k_c 0.225). Both run as the paper's\n"
    "experiment runs them (no passivity controller, no physics guard).\n"
    "\n"
    "Prints one line per coupling: the peak-to-peak of F_y over the hold after its first\n"
    "0.3 s (N), the deepest the proxy went below the surface (mm), pop-throughs (the proxy\n"
    "centre crossing the surface inward), the median physics step (Deform + Blend, us) and\n"
    "the haptic tick's median and p99 (us). Writes DIR/demo.png (the two bunnies at the hold's\n"
    "most deformed step, coloured by displacement from rest in mm, the coupling spring from\n"
    "the device point to the proxy drawn over them) and DIR/forces.png (F_y against time).\n"
    "\n"
    "--json: stdout holds one object and nothing else (the text goes to stderr): scene, k_f,\n"
    "k_c, depth_m, couplings (force, constraint: each p2p_force_N, max_force_N,\n"
    "max_penetration_m, pop_through, deform_us, blend_us, step_us, haptic_tick_p50_us,\n"
    "haptic_tick_p99_us, frame_time_s, frame_max_displacement_m), demo_png, forces_png.\n"
    "\n"
    "Exit status: 0 done, 1 error, 2 usage (an unknown option, an --out that cannot be written).";

struct DemoOptions {
    std::string out = "demo-out";
    bool json = false;
};

// The moment of a press drawn in demo.png: the hold's physics step whose surface is furthest
// from rest.
struct Frame {
    double time_s = 0.0;
    double max_displacement_m = -1.0;
    std::vector<Vec3> surface_m, normals;
    haptics::TickRecord tick;
};

struct DemoRun {
    const char* key = "";    ///< the coupling table's key
    const char* label = "";  ///< for people
    haptics::PressRun press;
    Frame frame;
    double deform_us = 0.0, blend_us = 0.0;  ///< medians per physics step (blend with the BVH refit)
    double tick_p50_us = 0.0, tick_p99_us = 0.0;
};

double max_displacement(const Model& m, const std::vector<Vec3>& surface_m) {
    double d = 0.0;
    for (std::size_t i = 0; i < surface_m.size(); ++i) d = std::max(d, (surface_m[i] - m.rest_surface.positions[i]).norm());
    return d;
}

DemoRun press_with(const haptics::HapticScene& scene, const Vec3& press_point_m, CouplingDesc::Kind kind, const char* key,
                   const char* label) {
    haptics::PressSpec spec;
    spec.press_point_m = press_point_m;
    spec.coupling = kind;
    spec.k_f_N_per_m = kPaperKf_N_per_m;
    spec.k_c = kPaperKc;
    spec.stiffness = scene.objects.front().solver.stiffness;  // the scene's own: run_press sets every object's
    DemoRun run;
    run.key = key;
    run.label = label;
    const double hold_start = spec.timing.approach_s + spec.timing.press_s, hold_end = hold_start + spec.timing.hold_s;
    run.press = haptics::run_press(scene, spec, [&](const WorldObject& o, const haptics::TickRecord& tick) {
        if (tick.time_s < hold_start || tick.time_s > hold_end) return;
        const double d = max_displacement(o.model, o.surface.positions_m);
        if (d <= run.frame.max_displacement_m) return;
        run.frame.time_s = tick.time_s;
        run.frame.max_displacement_m = d;
        run.frame.surface_m = o.surface.positions_m;
        run.frame.normals = o.surface.normals;
        run.frame.tick = tick;
    });
    std::vector<double> deform, blend, tick_us;
    for (const haptics::PhysicsStepReport& r : run.press.steps) {
        deform.push_back(r.deform_us);
        blend.push_back(r.blend_us + r.refit_us);
    }
    for (const haptics::TickRecord& r : run.press.records) tick_us.push_back(r.compute_us);
    run.deform_us = haptics::percentile(deform, 0.5);
    run.blend_us = haptics::percentile(blend, 0.5);
    run.tick_p50_us = haptics::percentile(tick_us, 0.5);
    run.tick_p99_us = haptics::percentile(tick_us, 0.99);
    return run;
}

// ---- demo.png ---------------------------------------------------------------------------------

render::DrawList draw_list_of(const Model& model, const DemoRun& run, double scale_m, double proxy_radius_m) {
    render::DrawList list;
    list.show.force = false;
    list.show.strings = false;
    list.show.device = false;  // the spring marks it, over the surface (it is inside the bunny)
    list.show.spring = true;
    app::fill_surface(list, model, run.frame.surface_m, run.frame.normals);
    const haptics::TickRecord& t = run.frame.tick;
    app::fill_haptic_marks(list, model, app::HapticMarks{t.proxy_m, proxy_radius_m, t.device_m, t.force_N, t.contact});
    const float orange[4] = {0.92f, 0.42f, 0.05f, 1.0f};  // demo.png's coil: one colour, over the coloured surface
    std::copy(orange, orange + 4, list.spring_rgba);
    app::color_by_displacement(list, model, run.frame.surface_m, scale_m);
    return list;
}

// A white strip with `lines` of text, `width` wide.
report::Image caption(const std::vector<std::string>& lines, int width, int scale) {
    const int line_h = report::text_height(scale) + 4 * scale;
    report::Image img = report::make_image(width, 6 * scale + line_h * static_cast<int>(lines.size()));
    for (std::size_t k = 0; k < lines.size(); ++k)
        report::draw_text(img, 4 * scale, 4 * scale + line_h * static_cast<int>(k), lines[k], report::Color{20, 20, 20},
                          scale);
    return img;
}

// The view of the whole object, and a close-up framing `half_m` around the spring's middle.
render::OrbitCamera whole_view(const Model& model) {
    render::OrbitCamera camera;
    const Aabb b = bounds(model.rest_surface.positions);
    camera.frame(b.lo.cast<float>(), b.hi.cast<float>());
    camera.yaw_rad = 0.6f;
    camera.pitch_rad = 0.45f;
    return camera;
}
render::OrbitCamera close_up(const haptics::TickRecord& tick, double half_m) {
    render::OrbitCamera camera;
    const Eigen::Vector3f mid = (0.5 * (tick.proxy_m + tick.device_m)).cast<float>();
    const Eigen::Vector3f half = Eigen::Vector3f::Constant(static_cast<float>(half_m));
    camera.frame(mid - half, mid + half);
    camera.yaw_rad = 0.6f;
    camera.pitch_rad = 0.25f;  // lower than the whole view: the spring is vertical
    return camera;
}

// The colour scale is the press depth for both, so the two read alike: a surface the
// coupling threw further than the device went in is all the darkest colour.
void write_demo_png(const Model& model, const std::vector<DemoRun>& runs, double proxy_radius_m, const fs::path& path) {
    const double scale_m = runs.front().press.spec.depth_m;
    std::vector<app::SceneShot> wholes, closes;
    for (const DemoRun& r : runs) {
        const render::DrawList list = draw_list_of(model, r, scale_m, proxy_radius_m);
        wholes.push_back({list, whole_view(model)});
        closes.push_back({list, close_up(r.frame.tick, kCloseUpHalf_m)});
    }
    const std::vector<report::Image> whole = app::render_shots(wholes, kPanelW, kPanelH);
    const std::vector<report::Image> close = app::render_shots(closes, kPanelW, kCloseUpH);
    std::vector<report::Image> panels;
    for (std::size_t k = 0; k < runs.size(); ++k) {
        const DemoRun& r = runs[k];
        const haptics::RunMetrics& m = r.press.metrics;
        char p2p[96], pen[96], when[96], zoom[96];
        std::snprintf(p2p, sizeof p2p, "hold p2p force %.3g N, pop-through %d", m.p2p_force_N, m.pop_through);
        std::snprintf(pen, sizeof pen, "max penetration %.3f mm", 1e3 * m.max_penetration_m);
        std::snprintf(when, sizeof when, "t %.2f s (most deformed in the hold)", r.frame.time_s);
        std::snprintf(zoom, sizeof zoom, "close-up %.0f mm: |F| %.3g N, |u-l| %.2f mm", 2e3 * kCloseUpHalf_m,
                      r.frame.tick.force_N.norm(), 1e3 * (r.frame.tick.device_m - r.frame.tick.proxy_m).norm());
        panels.push_back(report::stack_vertically(
            {caption({r.label, p2p, pen, when}, kPanelW, 2), whole[k], caption({zoom}, kPanelW, 2), close[k]}));
    }
    report::ColorBarSpec bar;
    bar.lo = 0.0;
    bar.hi = 1e3 * scale_m;
    bar.label = "displacement (mm)";
    bar.top_label = "and more";
    bar.height = panels.front().height;
    panels.push_back(report::render_color_bar(bar));
    const report::Image row = report::stack_horizontally(panels);
    char title[160];
    std::snprintf(title, sizeof title, "the bunny pressed %.0f mm at k_f %.0f N/m; orange: the spring from the device point u to the proxy l",
                  1e3 * runs.front().press.spec.depth_m, runs.front().press.spec.k_f_N_per_m);
    report::write_png(report::stack_vertically({caption({title}, row.width, 2), row}), path.string());
}

// ---- forces.png -------------------------------------------------------------------------------

void write_forces_png(const std::vector<DemoRun>& runs, const fs::path& path) {
    report::PlotSpec plot;
    char title[160];
    std::snprintf(title, sizeof title, "force on the hand, F_y (N, up), the same press: held from %.1f to %.1f s",
                  runs.front().press.hold_start_s, runs.front().press.hold_end_s);
    plot.title = title;
    plot.x_label = "time (s)";
    plot.y_label = "F_y (N)";
    plot.width = 1000;
    plot.height = 520;
    for (std::size_t k = 0; k < runs.size(); ++k) {
        report::Series s{runs[k].label, {}, {}, report::palette(k)};
        for (const haptics::TickRecord& r : runs[k].press.records) {
            s.x.push_back(r.time_s);
            s.y.push_back(r.force_N.y());
        }
        plot.series.push_back(std::move(s));
    }
    report::save_plot(plot, path.string());
}

// ---- the report ---------------------------------------------------------------------------------

void print_table(std::FILE* out, const haptics::HapticScene& scene, const Model& model, const std::vector<DemoRun>& runs) {
    std::fprintf(out, "demo: scene %s (%d vertices, %d particles), pressed %.0f mm at k_f %.0f N/m, in lockstep\n",
                 scene.name.c_str(), model.num_vertices(), model.num_particles(), 1e3 * haptics::PressSpec{}.depth_m,
                 kPaperKf_N_per_m);
    std::fprintf(out, "%-20s %14s %18s %12s %22s %14s %14s\n", "coupling", "hold p2p (N)", "max penetr. (mm)",
                 "pop-through", "Deform+Blend p50 (us)", "tick p50 (us)", "tick p99 (us)");
    for (const DemoRun& r : runs) {
        const haptics::RunMetrics& m = r.press.metrics;
        std::fprintf(out, "%-20s %14.4g %18.3f %12d %22.1f %14.2f %14.2f\n", r.label, m.p2p_force_N, 1e3 * m.max_penetration_m,
                     m.pop_through, r.deform_us + r.blend_us, r.tick_p50_us, r.tick_p99_us);
    }
}

Json run_json(const DemoRun& r) {
    const haptics::RunMetrics& m = r.press.metrics;
    Json j;
    j["p2p_force_N"] = json_number(m.p2p_force_N);
    j["max_force_N"] = json_number(m.max_force_N);
    j["max_penetration_m"] = json_number(m.max_penetration_m);
    j["pop_through"] = m.pop_through;
    j["deform_us"] = json_number(r.deform_us);
    j["blend_us"] = json_number(r.blend_us);
    j["step_us"] = json_number(r.deform_us + r.blend_us);
    j["haptic_tick_p50_us"] = json_number(r.tick_p50_us);
    j["haptic_tick_p99_us"] = json_number(r.tick_p99_us);
    j["frame_time_s"] = json_number(r.frame.time_s);
    j["frame_max_displacement_m"] = json_number(r.frame.max_displacement_m);
    return j;
}

// Where the press comes down: the bunny's back, the pressed golden's point (tests/golden/
// cases.txt: 10 mm along x from the centre of its bounds). Its top (haptics::top_of, where
// `simulate --trajectory press` comes down) is an ear's tip, which bends aside.
Vec3 press_point_of(const Model& model) {
    app::AppParams p;
    p.press_at = true;
    p.press_at_xz_m[0] = 0.010;
    p.press_at_xz_m[1] = 0.0;
    return app::press_point(model, p);
}

int run_demo(const DemoOptions& o) {
    const fs::path out = writable_dir(o.out);
    const haptics::HapticScene scene = haptics::find_haptic_scene("bunny");
    // the model the presses touch, at rest (its rest surface and triangles are what is drawn)
    const World world = haptics::make_haptic_world(scene, true);
    const Model& model = world.objects.front().model;
    const Vec3 at = press_point_of(model);
    std::vector<DemoRun> runs;
    runs.push_back(press_with(scene, at, CouplingDesc::Kind::ForceBased, "force", "force-based coupling"));
    runs.push_back(press_with(scene, at, CouplingDesc::Kind::HapticConstraint, "constraint", "haptic constraint"));
    const fs::path demo_png = out / "demo.png", forces_png = out / "forces.png";
    write_demo_png(model, runs, scene.coupling.proxy_radius_m, demo_png);
    write_forces_png(runs, forces_png);

    std::FILE* text = o.json ? stderr : stdout;
    print_table(text, scene, model, runs);
    std::fprintf(text, "wrote %s and %s\n", demo_png.string().c_str(), forces_png.string().c_str());
    if (o.json) {
        Json j;
        j["scene"] = scene.name;
        j["k_f"] = json_number(kPaperKf_N_per_m);
        j["k_c"] = json_number(kPaperKc);
        j["depth_m"] = json_number(haptics::PressSpec{}.depth_m);
        Json couplings;
        for (const DemoRun& r : runs) couplings[r.key] = run_json(r);
        j["couplings"] = couplings;
        j["demo_png"] = demo_png.string();
        j["forces_png"] = forces_png.string();
        print_json(j);
    }
    return 0;
}

}  // namespace

void add_demo(CLI::App& app, int& status) {
    auto o = std::make_shared<DemoOptions>();
    CLI::App* d = app.add_subcommand("demo", "the point: the bunny pressed through the force-based coupling and the haptic "
                                             "constraint, a table and two figures");
    d->add_option("--out", o->out, "the directory for demo.png and forces.png")->type_name("DIR")->capture_default_str();
    d->add_flag("--json", o->json, "one JSON object on stdout, the text on stderr (fields below)");
    d->footer(kDemoAbout);
    d->callback([o, &status] { status = run_demo(*o); });
}

}  // namespace oph::cli
