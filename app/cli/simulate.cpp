// `simulate`: steps a scene headless and reports per-phase timing and the final state.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "app/cli/args.hpp"
#include "app/cli/commands.hpp"
#include "engine/world.hpp"

namespace oph::cli {
namespace {

double median(std::vector<double> v) {
    if (v.empty()) return 0.0;
    const auto mid = v.begin() + static_cast<long>(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    return *mid;
}

}  // namespace

void print_simulate_help() {
    std::printf(
        "usage: op-haptics-cli simulate [--scene NAME|FILE] [--steps N] [--no-blend] [--json]\n"
        "\n"
        "Steps the scene's objects with no device attached and prints the median time per\n"
        "step of each phase (Deform: the OP step of method.md section 1; Blend: skinning the\n"
        "surface, section 2), then the particle and vertex counts, the largest particle\n"
        "displacement from rest (m) and whether every value stayed finite.\n"
        "\n"
        "  --scene S      a shipped scene (bunny, the default; paper-box; bunny-soft; box-drop;\n"
        "                 bar-sag: see assets/scenes/) or a path to a scene file (.toml)\n"
        "  --steps N      physics steps to run (default 1000, 1..10000000)\n"
        "  --no-blend     skip blending (nothing here renders or records the surface)\n"
        "  --json         also print one JSON object on the last line with the keys\n"
        "                 scene, steps, dt_s, particles, vertices, deform_us, blend_us\n"
        "                 (medians per step, microseconds), max_displacement_m, finite,\n"
        "                 asleep_steps (object-steps skipped by sleeping)\n"
        "\n"
        "Exit status: 0 on success, 1 when the scene cannot be built or a value became\n"
        "non-finite, 2 on a usage error.\n");
}

int run_simulate(int argc, char** argv, int first) {
    for (int i = first; i < argc; ++i)
        if (std::string(argv[i]) == "--help" || std::string(argv[i]) == "-h") {
            print_simulate_help();
            return 0;
        }
    const Args args(argc, argv, first, {"scene", "steps"}, {"json", "no-blend"});
    const Scene scene = find_scene(args.str("scene", "bunny"));
    const long long steps = args.integer("steps", 1000, 1, 10000000);
    if (scene.coupling.kind != CouplingDesc::Kind::None || scene.device.kind != DeviceDesc::Kind::None) {
        std::fprintf(stderr,
                     "op-haptics-cli simulate: %s: coupling.kind = '%s', device.kind = '%s': this build "
                     "has no haptic loop yet; simulate runs scenes without a device\n",
                     scene.source_path.c_str(), to_string(scene.coupling.kind), to_string(scene.device.kind));
        return 1;
    }
    World world = make_world(scene, !args.flag("no-blend"));

    std::vector<double> deform_us(static_cast<std::size_t>(steps));
    std::vector<double> blend_us(static_cast<std::size_t>(steps));
    long long asleep = 0;
    using clock = std::chrono::steady_clock;
    for (long long s = 0; s < steps; ++s) {
        const auto t0 = clock::now();
        asleep += step_world(world).asleep;
        const auto t1 = clock::now();
        blend_world(world);
        const auto t2 = clock::now();
        deform_us[s] = std::chrono::duration<double, std::micro>(t1 - t0).count();
        blend_us[s] = std::chrono::duration<double, std::micro>(t2 - t1).count();
    }

    int particles = 0, vertices = 0;
    double max_disp = 0.0;
    bool finite = true;
    for (const WorldObject& o : world.objects) {
        particles += o.model.num_particles();
        vertices += o.model.num_vertices();
        max_disp = std::max(max_disp, max_displacement(o.model, o.state));
        finite = finite && all_finite(o.state);
        for (const Vec3& v : o.surface.positions_m) finite = finite && v.allFinite();
    }
    const double dt = world.objects.front().model.solver.dt_s;
    const double d_med = median(deform_us), b_med = median(blend_us);
    std::printf("scene %s: %s\n", scene.name.c_str(), scene.description.c_str());
    std::printf("steps %lld of %.4g s (%.4g s simulated)\n", steps, dt, steps * dt);
    std::printf("median per step: Deform %.2f us, Blend %.2f us%s, total %.2f us\n", d_med, b_med,
                world.needs_surface ? "" : " (skipped)", d_med + b_med);
    if (world.sleep.enabled) std::printf("object-steps skipped asleep: %lld\n", asleep);
    std::printf("particles %d, vertices %d, max displacement from rest %.6g m, finite %s\n",
                particles, vertices, max_disp, finite ? "yes" : "NO");
    if (args.flag("json"))
        std::printf(
            "{\"scene\":\"%s\",\"steps\":%lld,\"dt_s\":%.17g,\"particles\":%d,\"vertices\":%d,"
            "\"deform_us\":%.4f,\"blend_us\":%.4f,\"max_displacement_m\":%.17g,\"finite\":%s,"
            "\"asleep_steps\":%lld}\n",
            scene.name.c_str(), steps, dt, particles, vertices, d_med, b_med, max_disp,
            finite ? "true" : "false", asleep);
    return finite ? 0 : 1;
}

}  // namespace oph::cli
