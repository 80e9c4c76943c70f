// The scene library: one place that builds the worlds the app, the CLI, the tests, the
// benchmarks and the snapshots run, so CI checks exactly what a user sees. Scenes are TOML
// files (docs/scenes.md lists every key); the shipped ones live in assets/scenes/.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

#include "engine/placement.hpp"

namespace oph {

/// Sleeping of resting, untouched objects.
struct SleepDesc {
    bool enabled = false;
    /// An object rests when every particle moves slower than this many object sizes per
    /// second (and turns slower than this many rad/s) for `time_s`.
    double speed_threshold_per_s = 1e-4;
    double time_s = 0.5;
};

struct Scene {
    std::string name;
    std::string description;
    std::string source_path;          ///< the file it came from
    std::vector<ObjectDesc> objects;  ///< each with the scene's solver and effects applied
    SleepDesc sleep;
    /// The top-level tables the engine does not read ([coupling], [device], [record]: the
    /// haptic layer's, haptics/scene/haptic_scene.hpp), kept with their source lines for the
    /// layer that owns them. That layer reports the ones nobody claims. The tables point into
    /// `document`, the parsed file, which every copy of the scene shares.
    std::vector<std::pair<std::string, const toml::table*>> foreign_tables;
    std::shared_ptr<const toml::table> document;
};

/// The top-level tables the engine reads: scene, solver, effects, object, sleep.
const std::vector<std::string>& engine_scene_tables();

/// A scene that cannot be used. what() is "FILE:LINE: KEY = VALUE: what was expected"
/// (or "FILE: ..." where no line applies).
class SceneError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// The directory holding meshes/, scenes/ and spidar/: $OPH_ASSET_DIR if set; else, for an
/// installed program (PREFIX/bin), PREFIX/share/op-haptics/assets; else the source tree's.
std::string asset_dir();

/// Loads assets/<relative> (throws MeshError naming the file).
TriMesh load_asset_mesh(const std::string& relative);

/// Scales the mesh uniformly to the given height (m) and puts its bottom centre at `base`.
void fit_mesh(TriMesh& mesh, double height_m, const Vec3& base_m);

/// Names of the scenes shipped in assets/scenes/ (file stems), sorted.
std::vector<std::string> shipped_scene_names();

/// The stems of the .toml files in assets/<subdir>, sorted ("scenes", "spidar").
std::vector<std::string> asset_toml_names(const std::string& subdir);
/// `name_or_path` itself when it is a path (has a '/' or ends in .toml), else
/// assets/<subdir>/<name>.toml when that exists; else SceneError "unknown <what> 'NAME'
/// (shipped: ...)" with the closest shipped name.
std::string find_asset_toml(const std::string& name_or_path, const std::string& subdir, const std::string& what);

/// Parses and validates a scene file, loading its meshes. Throws SceneError.
Scene load_scene_file(const std::string& path);

/// The same for scene text held in memory: `path` names it in messages and its directory is
/// where the meshes are found (no file of that name need exist). Throws SceneError.
Scene load_scene_text(std::string_view text, const std::string& path);

/// A shipped scene by name (assets/scenes/NAME.toml), or any scene file by path (anything
/// containing '/' or ending in .toml). Throws SceneError listing the shipped names.
Scene find_scene(const std::string& name_or_path);

/// A shipped scene by name; the same as find_scene for names.
inline Scene builtin_scene(const std::string& name) { return find_scene(name); }

/// Compiles every object of the scene (build_model), prefixing errors with the scene file
/// and object. Throws SceneError.
std::vector<Model> build_models(const Scene& scene);

}  // namespace oph
