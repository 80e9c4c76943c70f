// `snapshot`: renders a scene offscreen (OSMesa, no display) after N lockstep physics steps,
// the same frame the app shows, and optionally compares it with a golden image.
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "app/cli/commands.hpp"
#include "app/cli/options.hpp"
#include "app/cli/haptic_run.hpp"
#include "app/core/app_core.hpp"
#include "app/core/image_compare.hpp"
#include "app/shell/snapshot_image.hpp"

namespace oph::cli {

namespace {

const char* kSnapshotAbout =
    "Runs the scene in lockstep (1 kHz haptic ticks, the scene's physics rate) for N physics\n"
    "steps (default 0), then renders the app's view offscreen through OSMesa (no display\n"
    "needed) and writes a PNG. The same inputs give the same image, byte for byte.\n"
    "--compare: a pixel differs when a channel differs by more than --tolerance; the\n"
    "command fails when more than --max-differing-share of the pixels differ, and writes\n"
    "the diff image (differing pixels red) to --diff (default OUT-diff.png when it fails).\n"
    "--compare-view A,B: the app's compare view, both sessions driven by the same device.\n"
    "Exit status: 0 written (and matching), 3 differs beyond the tolerance, 1 error, 2 usage.";

const std::vector<std::string> kShowItems = {"surface", "particles", "groups", "proxy", "device", "force", "strings",
                                             "displacement", "spring", "normal", "goals", "ground"};

struct SnapshotOptions {
    std::string out;
    std::string scene = "bunny";
    long long steps = 0;
    std::optional<std::string> trajectory;
    std::optional<double> depth_mm;                ///< default the scene's (10 mm)
    std::optional<std::string> press_at;           ///< "X,Z" in mm
    std::string size = "640x480";
    bool panel = false;
    std::vector<std::string> show, hide;
    std::optional<double> yaw_deg, pitch_deg;
    std::optional<std::string> coupling;
    std::optional<std::string> tool;  ///< sphere|capsule|FILE (AppParams::tool)
    std::optional<double> k_c, k_f, stiffness;
    std::optional<long long> iterations, substeps;
    std::optional<std::string> compare, diff;
    std::optional<std::string> compare_view;  ///< two sides (app/core/compare_view.hpp)
    std::optional<long long> tolerance;
    std::optional<double> max_differing_share;
};

// "WxH" with each side a whole number in [16, 8192] pixels. Returns what is wrong with it,
// naming the value, or an empty string when it reads (then w and h are set). Each side is
// read by std::from_chars on a view into s: no copies, no end pointers into temporaries.
std::string size_problem(std::string_view s, int& w, int& h) {
    const std::string quoted = "'" + std::string(s) + "'";
    const std::size_t x = s.find('x');
    if (x == std::string_view::npos) return quoted + ": expected WxH, for example 640x480";
    const auto side = [&](std::string_view part, const char* name, int& out) -> std::string {
        int v = 0;
        const char* end = part.data() + part.size();
        const auto [ptr, ec] = std::from_chars(part.data(), end, v);
        if (part.empty() || ec != std::errc{} || ptr != end)
            return quoted + ": the " + name + " '" + std::string(part) + "' is not a whole number of pixels";
        if (v < 16 || v > 8192)
            return quoted + ": the " + name + " " + std::to_string(v) + " is outside [16, 8192] pixels";
        out = v;
        return {};
    };
    int wa = 0, hb = 0;
    if (std::string e = side(s.substr(0, x), "width", wa); !e.empty()) return e;
    if (std::string e = side(s.substr(x + 1), "height", hb); !e.empty()) return e;
    w = wa;
    h = hb;
    return {};
}

// "X,Z" in mm, each within 10 m
bool read_press_at(const std::string& s, double& x, double& z) {
    char tail = 0;
    return std::sscanf(s.c_str(), "%lf,%lf%c", &x, &z, &tail) == 2 && std::isfinite(x) && std::isfinite(z) &&
           std::abs(x) <= 1e4 && std::abs(z) <= 1e4;
}

void set_flags(render::ShowFlags& f, const std::vector<std::string>& items, bool on) {
    for (const std::string& item : items) {
        bool* b = item == "surface"     ? &f.surface
                  : item == "particles" ? &f.particles
                  : item == "groups"    ? &f.groups
                  : item == "displacement" ? &f.displacement
                  : item == "spring"    ? &f.spring
                  : item == "normal"    ? &f.normal
                  : item == "goals"     ? &f.goals
                  : item == "ground"    ? &f.ground
                  : item == "proxy"     ? &f.proxy
                  : item == "device"    ? &f.device
                  : item == "force"     ? &f.force
                                        : &f.strings;  // one_of(kShowItems) let nothing else through
        *b = on;
    }
}

void add_options(CLI::App& s, SnapshotOptions& o) {
    s.add_option("--out", o.out, "the PNG to write (required)")->type_name("FILE.png");
    s.add_option("--scene", o.scene, "a shipped scene's name or a scene file (.toml)")
        ->type_name("NAME|FILE")
        ->capture_default_str();
    s.add_option("--steps", o.steps, "physics steps before the frame")
        ->type_name("N")
        ->check(integer_in(0, 1000000))
        ->capture_default_str();
    s.add_option("--trajectory", o.trajectory,
                 "the device plays this path (press: down over the object's top by\n"
                 "--depth-mm); without it the grip rests 1 cm above the top")
        ->type_name("press|FILE.csv");
    s.add_option("--depth-mm", o.depth_mm, "press depth below the top (mm, default 10)")
        ->type_name("D")
        ->check(number_in(0.0, 500.0));
    s.add_option("--press-at", o.press_at,
                 "the press comes down over the highest point near (X, Z) mm from the\n"
                 "centre of the object's bounds (default: its top, haptics::top_of)")
        ->type_name("X,Z")
        ->check(CLI::Validator(
            [](std::string& v) {
                double x = 0.0, z = 0.0;
                return read_press_at(v, x, z) ? std::string{} : "'" + v + "': expected X,Z in mm (each within 10 m)";
            },
            ""));
    s.add_option("--size", o.size, "image size in pixels")
        ->type_name("WxH")
        ->check(CLI::Validator(
            [](std::string& v) {
                int w = 0, h = 0;
                return size_problem(v, w, h);
            },
            ""))
        ->capture_default_str();
    s.add_flag("--panel", o.panel, "draw the tuning panel too (timings are not shown: deterministic)");
    s.add_option("--show", o.show,
                 "comma list of surface,particles,groups,proxy,device,force,strings,\n"
                 "displacement (the surface coloured 0-5 mm from rest), spring (the coupling\n"
                 "spring, green slack to red at 5 mm), normal (the contact normal), goals\n"
                 "(each group's goal positions), ground (the plane and its soft shadows)\n"
                 "(shown by default: surface,proxy,device,force,strings,normal,ground)")
        ->type_name("LIST")
        ->delimiter(',')
        ->check(one_of(kShowItems));
    s.add_option("--hide", o.hide, "comma list of the same, hidden")->type_name("LIST")->delimiter(',')->check(one_of(kShowItems));
    s.add_option("--yaw-deg", o.yaw_deg, "camera yaw (degrees)")->type_name("A")->check(number_in(-360.0, 360.0));
    s.add_option("--pitch-deg", o.pitch_deg, "camera pitch (degrees)")->type_name("A")->check(number_in(-85.0, 85.0));
    s.add_option("--coupling", o.coupling, coupling_choices(", "))
        ->type_name(coupling_choices("|"))
        ->check(accepted_by([](const std::string& v) { parse_coupling(v); }, ""));
    s.add_option("--tool", o.tool,
                 "what the grip holds: sphere, capsule or a tool FILE.toml (docs/tools.md); default the scene's "
                 "[tool]. A 6-DOF tool is drawn at the proxy's pose and, as a ghost, at the device's")
        ->type_name("TOOL");
    s.add_option("--k-c", o.k_c, "haptic-constraint stiffness k_c")->type_name("K")->check(number_in(0.0, 1.0));
    s.add_option("--k-f", o.k_f, "virtual-coupling spring k_f (N/m)")->type_name("N_PER_M")->check(number_in(1e-6, 1e7));
    s.add_option("--stiffness", o.stiffness, "model stiffness k")->type_name("K")->check(number_in(0.0, 1.0));
    s.add_option("--iterations", o.iterations, "n_s, constraint projections per step")->type_name("N")->check(integer_in(1, 10000));
    s.add_option("--substeps", o.substeps, "substeps per step")->type_name("N")->check(integer_in(1, 10000));
    s.add_option("--compare-view", o.compare_view,
                 "the app's compare view: two sessions of the same input side by side with\n"
                 "their shared plots, for example force,constraint or stiffness=0.5,stiffness=0.3\n"
                 "(sides split by ',', items by '+'; docs/app.md)")
        ->type_name("A,B");
    CLI::Option* compare = s.add_option("--compare", o.compare, "compare with this golden image")->type_name("GOLDEN.png");
    s.add_option("--tolerance", o.tolerance, "per-channel difference allowed (of 255, default 8)")
        ->type_name("T")
        ->check(integer_in(0, 255))
        ->needs(compare);
    s.add_option("--max-differing-share", o.max_differing_share, "share of pixels allowed to differ (default 0.001)")
        ->type_name("S")
        ->check(number_in(0.0, 1.0))
        ->needs(compare);
    s.add_option("--diff", o.diff, "where the diff image goes")->type_name("DIFF.png")->needs(compare);
}

// The scene, then every override through the app's parameter-change path.
app::AppParams params_of(const SnapshotOptions& o) {
    app::AppParams p = app::AppCore::defaults_for(o.scene);
    if (o.trajectory) {
        p.device = "trajectory";
        p.trajectory = *o.trajectory;
    }
    if (o.depth_mm) p.press_depth_m = 1e-3 * *o.depth_mm;
    if (o.press_at) {
        double x = 0.0, z = 0.0;
        read_press_at(*o.press_at, x, z);
        p.press_at = true;
        p.press_at_xz_m[0] = 1e-3 * x;
        p.press_at_xz_m[1] = 1e-3 * z;
    }
    if (o.coupling) p.coupling.kind = parse_coupling(*o.coupling);
    if (o.k_c) p.coupling.k_c = *o.k_c;
    if (o.k_f) p.coupling.k_f_N_per_m = *o.k_f;
    if (o.tool) p.tool = *o.tool;
    if (o.stiffness) p.solver.stiffness = *o.stiffness;
    if (o.iterations) p.solver.iterations = static_cast<int>(*o.iterations);
    if (o.substeps) p.solver.substeps = static_cast<int>(*o.substeps);
    return p;
}

app::SnapshotView view_of(const SnapshotOptions& o) {
    app::SnapshotView view;
    if (const std::string e = size_problem(o.size, view.width_px, view.height_px); !e.empty())
        throw UsageError("--size = " + e);  // checked by the option already: not reached
    view.panel = o.panel;
    set_flags(view.show, o.show, true);
    set_flags(view.show, o.hide, false);
    const double deg = 3.14159265358979323846 / 180.0;
    if (o.yaw_deg) view.yaw_rad = static_cast<float>(deg * *o.yaw_deg);
    if (o.pitch_deg) view.pitch_rad = static_cast<float>(deg * *o.pitch_deg);
    return view;
}

int run_snapshot(const SnapshotOptions& o) {
    if (o.out.empty()) throw UsageError("--out FILE.png is required");
    const std::string& out = o.out;
    const int steps = static_cast<int>(o.steps);
    const app::SnapshotView view = view_of(o);
    app::CompareOptions cmp;
    if (o.tolerance) cmp.tolerance = static_cast<int>(*o.tolerance);
    if (o.max_differing_share) cmp.max_differing_share = *o.max_differing_share;
    const app::AppParams p = params_of(o);

    app::AppCore core(app::Runtime::Lockstep);
    core.set_measure_timing(false);  // the panel shows no timing: the image is deterministic
    core.load(p);
    std::unique_ptr<app::CompareView> both;
    if (o.compare_view) {
        try {
            both = std::make_unique<app::CompareView>(core, *o.compare_view);
        } catch (const std::invalid_argument& e) {
            throw UsageError(e.what());
        }
    }
    const auto t0 = std::chrono::steady_clock::now();
    if (both) both->advance(steps);
    else core.advance(steps);
    if (view.panel) core.measure_accuracy();  // the panel shows residual and force error
    const auto t1 = std::chrono::steady_clock::now();
    const report::Image img = app::render_snapshot(core, view, std::move(both));
    const auto t2 = std::chrono::steady_clock::now();
    report::write_png(img, out);
    std::printf("snapshot: %s (%dx%d), scene '%s', %d steps (%.0f ms), rendered in %.0f ms, max surface displacement %.3f mm\n",
                out.c_str(), img.width, img.height, p.scene.c_str(), steps,
                std::chrono::duration<double, std::milli>(t1 - t0).count(),
                std::chrono::duration<double, std::milli>(t2 - t1).count(), 1e3 * core.max_surface_displacement_m());

    if (!o.compare) return 0;
    const std::string& golden_path = *o.compare;
    const report::Image golden = report::read_png(golden_path);
    const app::CompareResult r = app::compare_images(img, golden, cmp);
    std::string diff = o.diff.value_or("");
    if (diff.empty() && !r.pass) {
        const std::size_t dot = out.rfind(".png");
        diff = (dot == std::string::npos ? out : out.substr(0, dot)) + "-diff.png";
    }
    if (!diff.empty()) report::write_png(r.diff, diff);
    std::printf("compare with %s: %s%s%s\n", golden_path.c_str(), r.summary.c_str(), diff.empty() ? "" : "; diff: ",
                diff.c_str());
    return r.pass ? 0 : 3;
}

}  // namespace

void add_snapshot(CLI::App& app, int& status) {
    auto o = std::make_shared<SnapshotOptions>();
    CLI::App* s = app.add_subcommand("snapshot", "render a scene offscreen to PNG (OSMesa), optionally compare with a golden");
    add_options(*s, *o);
    s->footer(kSnapshotAbout);
    s->callback([o, &status] { status = run_snapshot(*o); });
}

}  // namespace oph::cli
