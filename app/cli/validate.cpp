// `validate`: checks a scene file (syntax, keys, types, ranges, meshes, conflicts) and
// compiles it without running it.
#include <cstdio>
#include <memory>
#include <string>

#include "app/cli/commands.hpp"
#include "app/cli/options.hpp"
#include "engine/scenes.hpp"
#include "haptics/scene/haptic_scene.hpp"

namespace oph::cli {

namespace {

int run_validate(const std::string& name) {
    const haptics::HapticScene scene = haptics::find_haptic_scene(name);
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

}  // namespace

void add_validate(CLI::App& app, int& status) {
    auto scene = std::make_shared<std::string>();
    CLI::App* v = app.add_subcommand("validate", "check a scene file without running it");
    v->add_option("--scene", *scene, "a shipped scene's name or a scene file (.toml)")->type_name("NAME|FILE")->required();
    v->footer(
        "Parses and checks a scene (every key, type and range; meshes and trajectory files;\n"
        "conflicting parameters), builds each object's model, and prints what it holds.\n"
        "Errors name the file, the line, the key, the value and what was expected.\n"
        "Exit status: 0 valid, 1 invalid, 2 usage error.");
    v->callback([scene, &status] { status = run_validate(*scene); });
}

}  // namespace oph::cli
