#include "engine/scenes.hpp"

#include "engine/mirror.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <utility>

#include "engine/scene_reader.hpp"
#include "engine/subdivide.hpp"
#include "engine/trajectory.hpp"

namespace oph {

namespace fs = std::filesystem;

namespace {

// "x", "xz", "xyz"...: the mirror planes a placement keeps (engine/mirror.hpp).
unsigned mirror_axes_of(TableReader& r, const std::string& axes) {
    unsigned bits = 0;
    for (const char c : axes) {
        const unsigned bit = c == 'x' ? kMirrorX : c == 'y' ? kMirrorY : c == 'z' ? kMirrorZ : 0u;
        if (bit == 0 || (bits & bit)) r.fail("mirror", "must name each of the axes x, y, z at most once (e.g. \"xz\"), not \"" + axes + "\"");
        bits |= bit;
    }
    if (bits == 0) r.fail("mirror", "names no axis (leave the key out for none)");
    return bits;
}

/// The directory of the running program ("" when /proc/self/exe cannot be read).
fs::path program_dir() {
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    return ec ? fs::path() : exe.parent_path();
}

}  // namespace

std::string asset_dir() {
    if (const char* env = std::getenv("OPH_ASSET_DIR"); env && *env) return env;
    // an installed program: PREFIX/bin/op-haptics-cli finds PREFIX/share/op-haptics/assets
    if (const fs::path bin = program_dir(); !bin.empty()) {
        const fs::path installed = bin.parent_path() / "share" / "op-haptics" / "assets";
        std::error_code ec;
        if (fs::is_directory(installed / "scenes", ec)) return installed.string();
    }
    return OPH_SOURCE_ASSET_DIR;  // the build tree: the source checkout's assets/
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

namespace {

// Shared fields of the whole scene, applied to every object.
struct SceneWide {
    SolverSettings solver;
    Effects effects;
    std::vector<FixedBall> anchors;
};

void read_solver(TableReader& r, SolverSettings& s) {
    const auto dt = r.number("dt_s");
    const auto rate = r.number("physics_rate_hz");
    if (dt) s.dt_s = r.require_range("dt_s", *dt, 0.0, 1.0, true);
    if (rate) {
        r.require_range("physics_rate_hz", *rate, 1.0, 100000.0);
        if (dt && std::abs(*dt * *rate - 1.0) > 1e-9)
            r.fail("physics_rate_hz", "conflicts with dt_s = " + std::to_string(*dt) +
                                          " (give one, or make dt_s = 1 / physics_rate_hz)");
        s.dt_s = 1.0 / *rate;
    }
    if (const auto v = r.integer("iterations")) s.iterations = static_cast<int>(r.require_range("iterations", *v, 1LL, 10000LL));
    if (const auto v = r.integer("substeps")) s.substeps = static_cast<int>(r.require_range("substeps", *v, 1LL, 10000LL));
    if (const auto v = r.integer("rotation_iterations"))
        s.rotation_iterations = static_cast<int>(r.require_range("rotation_iterations", *v, 1LL, 100LL));
    r.finish();
}

double friction_of(TableReader& r) {
    const auto f = r.number("friction");
    return f ? r.require_range("friction", *f, 0.0, 10.0) : 0.0;
}

Vec3 unit_of(TableReader& r, const std::string& key, const Vec3& fallback) {
    const auto v = r.vec3(key);
    if (!v) return fallback;
    if (!(v->norm() > 0.0)) r.fail(key, "must be a non-zero vector");
    return v->normalized();
}

// A required centre (m) and a required radius in (0, 1000] m.
FixedBall required_ball(TableReader& p, const std::string& center_key, const std::string& radius_hint) {
    const auto center = p.vec3(center_key);
    const auto radius = p.number("radius_m");
    if (!center) p.fail(center_key, "is required");
    if (!radius) p.fail("radius_m", "is required" + radius_hint);
    return FixedBall{*center, p.require_range("radius_m", *radius, 0.0, 1e3, true)};
}

void read_effects(TableReader& r, SceneWide& w, const std::string& file) {
    if (const toml::table* t = r.table("gravity")) {
        TableReader g(*t, "effects.gravity", file);
        UniformAcceleration a;
        if (const auto v = g.vec3("acceleration_mps2")) a.acceleration_mps2 = *v;
        g.finish();
        w.effects.accelerations.push_back(a);
    }
    if (const toml::table* t = r.table("damping")) {
        TableReader d(*t, "effects.damping", file);
        const auto rate = d.number("rate_per_s");
        if (!rate) d.fail("rate_per_s", "is required (velocity damping rate, 1/s)");
        w.effects.dampings.push_back({d.require_range("rate_per_s", *rate, 0.0, 1e4)});
        d.finish();
    }
    int k = 0;
    for (const toml::table* t : r.tables("plane")) {
        TableReader p(*t, "effects.plane[" + std::to_string(k++) + "]", file);
        PlaneCollider c;
        c.normal = unit_of(p, "normal", Vec3::UnitY());
        if (const auto v = p.number("offset_m")) c.offset_m = *v;
        c.friction = friction_of(p);
        p.finish();
        w.effects.planes.push_back(c);
    }
    k = 0;
    for (const toml::table* t : r.tables("sphere")) {
        TableReader p(*t, "effects.sphere[" + std::to_string(k++) + "]", file);
        SphereCollider c;
        const FixedBall ball = required_ball(p, "center_m", "");
        c.center_m = ball.center_m;
        c.radius_m = ball.radius_m;
        c.friction = friction_of(p);
        p.finish();
        w.effects.spheres.push_back(c);
    }
    k = 0;
    for (const toml::table* t : r.tables("anchor")) {
        TableReader p(*t, "effects.anchor[" + std::to_string(k++) + "]", file);
        w.anchors.push_back(required_ball(p, "position_m", " (particles within it are held)"));
        p.finish();
    }
    r.finish();
}

Mat3 rotation_from_degrees(const Vec3& deg) {
    const Vec3 r = deg * (M_PI / 180.0);  // about x, then y, then z (fixed axes)
    return (Eigen::AngleAxisd(r.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(r.y(), Vec3::UnitY()) *
            Eigen::AngleAxisd(r.x(), Vec3::UnitX()))
        .toRotationMatrix();
}

ObjectDesc read_object(TableReader& r, const SceneWide& w, const fs::path& dir, int index) {
    ObjectDesc o;
    o.name = r.string("name").value_or("object" + std::to_string(index));
    const auto mesh = r.string("mesh");
    if (!mesh) r.fail("mesh", "is required: a mesh file, relative to the scene file");
    const fs::path mesh_path = (dir / *mesh).lexically_normal();
    try {
        o.surface = load_mesh(mesh_path.string());
    } catch (const MeshError& e) {
        r.fail("mesh", e.what());
    }
    if (const auto v = r.integer("subdivide")) {  // midpoint subdivision (engine/subdivide.hpp)
        const int levels = static_cast<int>(r.require_range("subdivide", *v, 0LL, static_cast<long long>(kMaxSubdivisionLevels)));
        const double triangles = static_cast<double>(o.surface.triangles.size()) * std::pow(4.0, levels);
        if (triangles > 5e5)
            r.fail("subdivide", "would make " + std::to_string(static_cast<long long>(triangles)) +
                                    " triangles from the mesh's " + std::to_string(o.surface.triangles.size()) +
                                    " (at most 500,000)");
        o.surface = subdivide_midpoint(o.surface, levels);
    }
    // pose: scale (uniform or per axis) or fit_height_m, then rotation, then position
    const auto fit = r.number("fit_height_m");
    const bool has_scale = r.has("scale");
    if (fit && has_scale) r.fail("fit_height_m", "conflicts with scale (give one)");
    const Vec3 scale = r.vec3_or_scalar("scale").value_or(Vec3::Ones());
    if (fit) {
        const double h = r.require_range("fit_height_m", *fit, 0.0, 1e3, true);
        if (!(bounds(o.surface.positions).size().y() > 0.0))  // fit_mesh divides by it
            r.fail("fit_height_m", "cannot scale the mesh to a height: it is flat in y (zero y extent)");
        fit_mesh(o.surface, h, Vec3::Zero());
    }
    for (int a = 0; a < 3; ++a)
        if (!(scale[a] > 0.0 && scale[a] <= 1e6)) r.fail("scale", "every factor must be in (0, 1e6]");
    const Mat3 R = rotation_from_degrees(r.vec3("rotation_deg").value_or(Vec3::Zero()));
    const Vec3 t = r.vec3("position_m").value_or(Vec3::Zero());
    for (Vec3& p : o.surface.positions) p = R * scale.cwiseProduct(p) + t;
    // A tiny factor can collapse the mesh below double precision, a far position overflow it.
    if (const std::string problem = mesh_problem(o.surface); !problem.empty())
        r.fail(has_scale ? "scale" : fit ? "fit_height_m" : "position_m", "leaves the posed mesh unusable: " + problem);
    compute_vertex_normals(o.surface);

    o.mass_kg = r.require_range("mass_kg", r.number("mass_kg").value_or(0.1), 0.0, 1e6, true);
    o.solver = w.solver;
    if (const auto k = r.number("stiffness")) o.solver.stiffness = r.require_range("stiffness", *k, 0.0, 1.0);
    if (const auto v = r.integer("particles"))
        o.placement.particles = static_cast<int>(r.require_range("particles", *v, 1LL, static_cast<long long>(kMaxParticles)));
    if (const auto v = r.integer("seed")) o.placement.seed = static_cast<std::uint64_t>(r.require_range("seed", *v, 0LL, 1LL << 62));
    if (const auto v = r.integer("group_size"))
        o.placement.group_size = static_cast<int>(r.require_range("group_size", *v, 1LL, 64LL));
    if (const auto v = r.integer("skin_influences"))
        o.placement.skin_influences = static_cast<int>(r.require_range("skin_influences", *v, 1LL, 16LL));
    if (const auto v = r.integer("interior_cells"))
        o.placement.interior_cells = static_cast<int>(r.require_range("interior_cells", *v, 0LL, 200LL));
    if (const auto axes = r.string("mirror")) o.placement.mirror_axes = mirror_axes_of(r, *axes);
    const int candidates = static_cast<int>(o.surface.positions.size());
    if (o.placement.particles > candidates && o.placement.interior_cells == 0)
        r.fail("particles", "exceeds the mesh's " + std::to_string(candidates) +
                                " vertices (raise interior_cells to sample inside it)");
    int k = 0;
    for (const toml::table* f : r.tables("fixed")) {
        TableReader fr(*f, r.prefix() + ".fixed[" + std::to_string(k++) + "]", r.file());
        const std::string axis = fr.string("axis").value_or("y");
        Vec3 n;
        if (axis == "x") n = Vec3::UnitX();
        else if (axis == "y") n = Vec3::UnitY();
        else if (axis == "z") n = Vec3::UnitZ();
        else fr.fail("axis", "expected 'x', 'y' or 'z'");
        const auto below = fr.number("below_m");
        const auto above = fr.number("above_m");
        if (below && above) fr.fail("above_m", "conflicts with below_m (one region per entry)");
        if (!below && !above) fr.fail("below_m", "is required (or above_m)");
        o.fixed_regions.push_back(below ? FixedRegion{n, *below} : FixedRegion{-n, -*above});
        fr.finish();
    }
    o.effects = w.effects;
    o.fixed_balls = w.anchors;
    r.finish();
    return o;
}

void read_sleep(TableReader& r, SleepDesc& s) {
    s.enabled = r.boolean("enabled").value_or(true);
    if (const auto v = r.number("speed_threshold_per_s"))
        s.speed_threshold_per_s = r.require_range("speed_threshold_per_s", *v, 0.0, 1.0, true);
    if (const auto v = r.number("time_s")) s.time_s = r.require_range("time_s", *v, 0.0, 60.0, true);
    r.finish();
}

Scene read_scene(std::shared_ptr<const toml::table> document, const std::string& path) {
    const toml::table& root = *document;
    const fs::path dir = fs::path(path).parent_path();
    TableReader top(root, "", path);
    Scene scene;
    scene.source_path = path;
    scene.name = fs::path(path).stem().string();
    if (const toml::table* t = top.table("scene")) {
        TableReader r(*t, "scene", path);
        scene.name = r.string("name").value_or(scene.name);
        scene.description = r.string("description").value_or("");
        r.finish();
    }
    SceneWide wide;
    if (const toml::table* t = top.table("solver")) {
        TableReader r(*t, "solver", path);
        read_solver(r, wide.solver);
    }
    if (const toml::table* t = top.table("effects")) {
        TableReader r(*t, "effects", path);
        read_effects(r, wide, path);
    }
    if (const toml::table* t = top.table("sleep")) {
        TableReader r(*t, "sleep", path);
        read_sleep(r, scene.sleep);
    }
    int index = 0;
    for (const toml::table* t : top.tables("object")) {
        TableReader r(*t, "object[" + std::to_string(index) + "]", path);
        scene.objects.push_back(read_object(r, wide, dir, index));
        ++index;
    }
    // the tables another layer reads: kept, with their source lines, for that layer
    for (const auto& [k, node] : root)
        if (const toml::table* t = node.as_table();
            t && std::find(engine_scene_tables().begin(), engine_scene_tables().end(), std::string(k.str())) ==
                     engine_scene_tables().end()) {
            top.table(std::string(k.str()));  // marks it read
            scene.foreign_tables.emplace_back(std::string(k.str()), t);
        }
    top.finish();
    if (scene.objects.empty()) throw SceneError(path + ": a scene needs at least one [[object]]");
    scene.document = std::move(document);
    return scene;
}

}  // namespace

Scene load_scene_file(const std::string& path) {
    return read_scene(std::make_shared<const toml::table>(parse_toml_file(path, "scene")), path);
}

Scene load_scene_text(std::string_view text, const std::string& path) {
    return read_scene(std::make_shared<const toml::table>(parse_toml_text(text, path)), path);
}

const std::vector<std::string>& engine_scene_tables() {
    static const std::vector<std::string> keys{"scene", "solver", "effects", "object", "sleep"};
    return keys;
}

std::vector<std::string> asset_toml_names(const std::string& subdir) {
    std::vector<std::string> names;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(fs::path(asset_dir()) / subdir, ec))
        if (e.path().extension() == ".toml") names.push_back(e.path().stem().string());
    std::sort(names.begin(), names.end());
    return names;
}

std::string find_asset_toml(const std::string& name_or_path, const std::string& subdir, const std::string& what) {
    const bool is_path = name_or_path.find('/') != std::string::npos ||
                         fs::path(name_or_path).extension() == ".toml";
    if (is_path) return name_or_path;
    const fs::path p = fs::path(asset_dir()) / subdir / (name_or_path + ".toml");
    if (fs::exists(p)) return p.string();
    const std::vector<std::string> names = asset_toml_names(subdir);
    if (names.empty())
        throw SceneError("unknown " + what + " '" + name_or_path + "': there are no " + what + "s in " + asset_dir() + "/" +
                         subdir + " (is OPH_ASSET_DIR right?)");
    std::string msg = "unknown " + what + " '" + name_or_path + "' (shipped:";
    for (const std::string& n : names) msg += " " + n;
    msg += "; or give a path to a .toml file)";
    if (const std::string c = closest(name_or_path, names); !c.empty()) msg += " did you mean '" + c + "'?";
    throw SceneError(msg);
}

std::vector<std::string> shipped_scene_names() { return asset_toml_names("scenes"); }

Scene find_scene(const std::string& name_or_path) {
    return load_scene_file(find_asset_toml(name_or_path, "scenes", "scene"));
}

std::vector<Model> build_models(const Scene& scene) {
    std::vector<Model> models;
    for (const ObjectDesc& d : scene.objects) {
        try {
            models.push_back(build_model(d));
        } catch (const std::exception& e) {
            throw SceneError(scene.source_path + ": object '" + d.name + "': " + e.what());
        }
    }
    return models;
}

}  // namespace oph
