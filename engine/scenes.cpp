#include "engine/scenes.hpp"

#include <cstdlib>

namespace oph {

std::string asset_dir() {
    if (const char* env = std::getenv("OPH_ASSET_DIR"); env && *env) return env;
    return OPH_ASSET_DIR;
}

TriMesh load_asset_mesh(const std::string& relative) {
    return load_mesh(asset_dir() + "/" + relative);
}

void fit_mesh(TriMesh& mesh, double height_m, const Vec3& base_m) {
    const Aabb b = bounds(mesh.positions);
    const double s = height_m / b.size().y();
    const Vec3 bottom_centre(b.center().x(), b.lo.y(), b.center().z());
    transform_mesh(mesh, s, base_m - s * bottom_centre);
}

std::vector<std::string> builtin_scene_names() { return {"bunny", "paper-box"}; }

namespace {

// The paper's evaluation box (method.md section 6): 2 cm, 8 g, the 5x5x5 lattice of 125
// points (98 surface vertices + 27 interior), 25 particles, dt = 0.01 s. Its bottom layer
// is held on the table. No gravity: the paper's pushes measure the coupling alone (and a
// stiffness-0.5 OP box sags through itself under gravity at dt = 0.01 s).
Scene paper_box() {
    Scene s;
    s.name = "paper-box";
    s.description = "the paper's 2 cm, 8 g box: 125 lattice points, 25 particles, bottom held";
    ObjectDesc o;
    o.name = "paper-box";
    o.surface = load_asset_mesh("meshes/box.obj");
    fit_mesh(o.surface, 0.02, Vec3::Zero());
    o.mass_kg = 0.008;
    o.placement.particles = 25;
    o.placement.interior_cells = 4;
    o.solver.dt_s = 0.01;
    o.solver.iterations = 10;
    o.solver.stiffness = 0.5;
    o.fixed_regions.push_back({Vec3::UnitY(), 1e-4});  // particles with y < 0.1 mm
    s.objects.push_back(std::move(o));
    return s;
}

// The paper's demo (section 6): the simplified Stanford bunny, 458 vertices, 80 particles,
// here 8 cm tall, 50 g, its base held, no gravity (as the paper box).
Scene bunny() {
    Scene s;
    s.name = "bunny";
    s.description = "simplified Stanford bunny: 458 vertices, 80 particles, 8 cm, base held";
    ObjectDesc o;
    o.name = "bunny";
    o.surface = load_asset_mesh("meshes/bunny-458.obj");
    fit_mesh(o.surface, 0.08, Vec3::Zero());
    o.mass_kg = 0.05;
    o.placement.particles = 80;
    o.solver.dt_s = 0.01;
    o.solver.iterations = 10;
    o.solver.stiffness = 0.5;
    o.fixed_regions.push_back({Vec3::UnitY(), 0.004});  // particles in the lowest 4 mm
    s.objects.push_back(std::move(o));
    return s;
}

}  // namespace

Scene builtin_scene(const std::string& name) {
    if (name == "bunny") return bunny();
    if (name == "paper-box") return paper_box();
    std::string known;
    for (const std::string& n : builtin_scene_names()) known += (known.empty() ? "" : ", ") + n;
    throw SceneError("unknown scene '" + name + "' (built-in scenes: " + known + ")");
}

}  // namespace oph
