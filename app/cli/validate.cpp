// `validate`: checks a scene file (syntax, keys, types, ranges, meshes, conflicts) and
// compiles it without running it.
#include <cstdio>
#include <string>

#include "app/cli/args.hpp"
#include "app/cli/commands.hpp"
#include "engine/scenes.hpp"
#include "haptics/scene/haptic_scene.hpp"

namespace oph::cli {

void print_validate_help() {
    std::printf(
        "usage: op-haptics-cli validate --scene NAME|FILE\n"
        "\n"
        "Parses and checks a scene (every key, type and range; meshes and trajectory files;\n"
        "conflicting parameters), builds each object's model, and prints what it holds.\n"
        "Errors name the file, the line, the key, the value and what was expected.\n"
        "Exit status: 0 valid, 1 invalid, 2 usage error.\n");
}

int run_validate(int argc, char** argv, int first) {
    if (wants_help(argc, argv, first)) {
        print_validate_help();
        return 0;
    }
    const Args args(argc, argv, first, {"scene"}, {});
    if (!args.has("scene")) throw UsageError("--scene is required");
    const haptics::HapticScene scene = haptics::find_haptic_scene(args.str("scene", ""));
    const std::vector<Model> models = build_models(scene);
    std::printf("%s: valid scene '%s'\n", scene.source_path.c_str(), scene.name.c_str());
    for (std::size_t k = 0; k < models.size(); ++k) {
        const Model& m = models[k];
        const Effects& e = m.effects;
        std::printf(
            "  object '%s': %d particles, %d vertices, %d groups, %.4g kg, stiffness %.3g, "
            "dt %.4g s, n_s %d, substeps %d\n",
            scene.objects[k].name.c_str(), m.num_particles(), m.num_vertices(), m.num_groups(),
            m.total_mass_kg, m.solver.stiffness, m.solver.dt_s, m.solver.iterations, m.solver.substeps);
        std::printf("    effects: gravity %zu, damping %zu, planes %zu, spheres %zu, anchored particles %zu\n",
                    e.accelerations.size(), e.dampings.size(), e.planes.size(), e.spheres.size(),
                    e.anchors.size());
    }
    std::printf("  coupling %s, device %s%s%s, sleep %s\n", to_string(scene.coupling.kind),
                scene.device.kind.c_str(), scene.device.trajectory.empty() ? "" : " ",
                scene.device.trajectory.c_str(), scene.sleep.enabled ? "on" : "off");
    return 0;
}

}  // namespace oph::cli
