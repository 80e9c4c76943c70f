// `snapshot`: renders a scene offscreen (OSMesa, no display) after N lockstep physics steps,
// the same frame the app shows, and optionally compares it with a golden image.
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

#include "app/cli/args.hpp"
#include "app/cli/commands.hpp"
#include "app/cli/haptic_run.hpp"
#include "app/core/app_core.hpp"
#include "app/core/image_compare.hpp"
#include "app/shell/snapshot_image.hpp"

namespace oph::cli {

void print_snapshot_help() {
    std::printf(
        "usage: op-haptics-cli snapshot --out FILE.png [--scene NAME|FILE] [--steps N]\n"
        "         [--trajectory press|FILE.csv] [--depth-mm D] [--size WxH] [--panel]\n"
        "         [--show LIST] [--hide LIST] [--yaw-deg A] [--pitch-deg A]\n"
        "         [--coupling force|constraint|xpbd] [--k-c K] [--k-f N_PER_M] [--stiffness K]\n"
        "         [--iterations N] [--substeps N]\n"
        "         [--compare GOLDEN.png [--tolerance T] [--max-differing-share S] [--diff DIFF.png]]\n"
        "\n"
        "Runs the scene in lockstep (1 kHz haptic ticks, the scene's physics rate) for N physics\n"
        "steps (default 0), then renders the app's view offscreen through OSMesa (no display\n"
        "needed) and writes a PNG. The same inputs give the same image, byte for byte.\n"
        "  --trajectory   the device plays this path (press: down over the object's top by\n"
        "                 --depth-mm, default 10); without it the grip rests 1 cm above the top\n"
        "  --press-at     the press comes down over the highest point near (X, Z) mm from the\n"
        "                 centre of the object's bounds (default: its top, haptics::top_of)\n"
        "  --size         image size in pixels (default 640x480)\n"
        "  --panel        draw the tuning panel too (timings are not shown: deterministic)\n"
        "  --show/--hide  comma lists of surface,particles,groups,proxy,device,force,strings\n"
        "                 (shown by default: surface,proxy,device,force,strings)\n"
        "  --compare      compare with a golden image: a pixel differs when a channel differs\n"
        "                 by more than --tolerance (default 8 of 255); fail when more than\n"
        "                 --max-differing-share of the pixels differ (default 0.001); the\n"
        "                 diff image (differing pixels red) goes to --diff (default\n"
        "                 OUT-diff.png when the comparison fails)\n"
        "Exit status: 0 written (and matching), 3 differs beyond the tolerance, 1 error, 2 usage.\n");
}

namespace {

double number(const Args& a, const std::string& name, double fallback, double lo, double hi) {
    if (!a.has(name)) return fallback;
    const std::string s = a.str(name, "");
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(s.c_str(), &end);
    if (s.empty() || *end != '\0' || errno != 0 || !std::isfinite(v))
        throw UsageError("--" + name + " = '" + s + "': expected a number");
    if (v < lo || v > hi) {
        std::ostringstream o;
        o << "--" << name << " = " << s << ": must be in [" << lo << ", " << hi << "]";
        throw UsageError(o.str());
    }
    return v;
}

void set_flags(render::ShowFlags& f, const std::string& list, bool on, const char* option) {
    std::stringstream ss(list);
    std::string item;
    while (std::getline(ss, item, ',')) {
        bool* b = item == "surface"     ? &f.surface
                  : item == "particles" ? &f.particles
                  : item == "groups"    ? &f.groups
                  : item == "proxy"     ? &f.proxy
                  : item == "device"    ? &f.device
                  : item == "force"     ? &f.force
                  : item == "strings"   ? &f.strings
                                        : nullptr;
        if (!b)
            throw UsageError(std::string("--") + option + ": unknown item '" + item +
                             "': expected surface, particles, groups, proxy, device, force or strings");
        *b = on;
    }
}

void parse_size(const std::string& s, int& w, int& h) {
    const std::size_t x = s.find('x');
    char* e1 = nullptr;
    char* e2 = nullptr;
    const long a = x == std::string::npos ? 0 : std::strtol(s.substr(0, x).c_str(), &e1, 10);
    const long b = x == std::string::npos ? 0 : std::strtol(s.substr(x + 1).c_str(), &e2, 10);
    if (x == std::string::npos || *e1 != '\0' || *e2 != '\0' || a < 16 || b < 16 || a > 8192 || b > 8192)
        throw UsageError("--size = '" + s + "': expected WxH with each side in [16, 8192] pixels");
    w = static_cast<int>(a);
    h = static_cast<int>(b);
}

}  // namespace

int run_snapshot(int argc, char** argv, int first) {
    if (wants_help(argc, argv, first)) {
        print_snapshot_help();
        return 0;
    }
    const Args args(argc, argv, first,
                    {"scene", "steps", "trajectory", "depth-mm", "press-at", "size", "show", "hide", "yaw-deg", "pitch-deg",
                     "coupling", "k-c", "k-f", "stiffness", "iterations", "substeps", "out", "compare", "tolerance",
                     "max-differing-share", "diff"},
                    {"panel"});
    if (!args.has("out")) throw UsageError("--out FILE.png is required");
    for (const char* o : {"tolerance", "max-differing-share", "diff"})
        if (args.has(o) && !args.has("compare"))
            throw UsageError(std::string("--") + o + " applies to a comparison: give --compare GOLDEN.png too");
    const std::string out = args.str("out", "");
    const int steps = static_cast<int>(args.integer("steps", 0, 0, 1000000));

    app::SnapshotView view;
    parse_size(args.str("size", "640x480"), view.width_px, view.height_px);
    view.panel = args.flag("panel");
    if (args.has("show")) set_flags(view.show, args.str("show", ""), true, "show");
    if (args.has("hide")) set_flags(view.show, args.str("hide", ""), false, "hide");
    const double deg = 3.14159265358979323846 / 180.0;
    view.yaw_rad = static_cast<float>(deg * number(args, "yaw-deg", view.yaw_rad / deg, -360.0, 360.0));
    view.pitch_rad = static_cast<float>(deg * number(args, "pitch-deg", view.pitch_rad / deg, -85.0, 85.0));

    app::CompareOptions cmp;
    cmp.tolerance = static_cast<int>(args.integer("tolerance", cmp.tolerance, 0, 255));
    cmp.max_differing_share = number(args, "max-differing-share", cmp.max_differing_share, 0.0, 1.0);

    // the scene, then every override through the app's parameter-change path
    app::AppParams p = app::AppCore::defaults_for(args.str("scene", "bunny"));
    if (args.has("trajectory")) {
        p.device = "trajectory";
        p.trajectory = args.str("trajectory", "press");
    }
    p.press_depth_m = 1e-3 * number(args, "depth-mm", 1e3 * p.press_depth_m, 0.0, 500.0);
    if (args.has("press-at")) {
        const std::string v = args.str("press-at", "");
        double x = 0.0, z = 0.0;
        char tail = 0;
        if (std::sscanf(v.c_str(), "%lf,%lf%c", &x, &z, &tail) != 2 || !std::isfinite(x) || !std::isfinite(z) ||
            std::abs(x) > 1e4 || std::abs(z) > 1e4)
            throw UsageError("--press-at = '" + v + "': expected X,Z in mm (each within 10 m)");
        p.press_at = true;
        p.press_at_xz_m[0] = 1e-3 * x;
        p.press_at_xz_m[1] = 1e-3 * z;
    }
    if (args.has("coupling")) p.coupling.kind = parse_coupling(args.str("coupling", ""));
    p.coupling.k_c = number(args, "k-c", p.coupling.k_c, 0.0, 1.0);
    p.coupling.k_f_N_per_m = number(args, "k-f", p.coupling.k_f_N_per_m, 1e-6, 1e7);
    p.solver.stiffness = number(args, "stiffness", p.solver.stiffness, 0.0, 1.0);
    p.solver.iterations = static_cast<int>(args.integer("iterations", p.solver.iterations, 1, 10000));
    p.solver.substeps = static_cast<int>(args.integer("substeps", p.solver.substeps, 1, 10000));

    app::AppCore core(app::Runtime::Lockstep);
    core.set_measure_timing(false);  // the panel shows no timing: the image is deterministic
    core.load(p);
    const auto t0 = std::chrono::steady_clock::now();
    core.advance(steps);
    if (view.panel) core.measure_accuracy();  // the panel shows residual and force error
    const auto t1 = std::chrono::steady_clock::now();
    const report::Image img = app::render_snapshot(core, view);
    const auto t2 = std::chrono::steady_clock::now();
    report::write_png(img, out);
    std::printf("snapshot: %s (%dx%d), scene '%s', %d steps (%.0f ms), rendered in %.0f ms, max surface displacement %.3f mm\n",
                out.c_str(), img.width, img.height, p.scene.c_str(), steps,
                std::chrono::duration<double, std::milli>(t1 - t0).count(),
                std::chrono::duration<double, std::milli>(t2 - t1).count(), 1e3 * core.max_surface_displacement_m());

    if (!args.has("compare")) return 0;
    const std::string golden_path = args.str("compare", "");
    const report::Image golden = report::read_png(golden_path);
    const app::CompareResult r = app::compare_images(img, golden, cmp);
    std::string diff = args.str("diff", "");
    if (diff.empty() && !r.pass) {
        const std::size_t dot = out.rfind(".png");
        diff = (dot == std::string::npos ? out : out.substr(0, dot)) + "-diff.png";
    }
    if (!diff.empty()) report::write_png(r.diff, diff);
    std::printf("compare with %s: %s%s%s\n", golden_path.c_str(), r.summary.c_str(), diff.empty() ? "" : "; diff: ",
                diff.c_str());
    return r.pass ? 0 : 3;
}

}  // namespace oph::cli
