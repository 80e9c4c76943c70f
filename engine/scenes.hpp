// The scene library: one place that builds the worlds the app, the CLI, the tests, the
// benchmarks and the snapshots run, so CI checks exactly what a user sees.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "engine/placement.hpp"

namespace oph {

struct Scene {
    std::string name;
    std::string description;
    std::vector<ObjectDesc> objects;
};

class SceneError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// The directory holding meshes/ and scenes/: $OPH_ASSET_DIR if set, else the source tree's.
std::string asset_dir();

/// Loads assets/<relative> (throws MeshError naming the file).
TriMesh load_asset_mesh(const std::string& relative);

/// Scales the mesh uniformly to the given height (m) and puts its bottom centre at `base`.
void fit_mesh(TriMesh& mesh, double height_m, const Vec3& base_m);

std::vector<std::string> builtin_scene_names();

/// A built-in scene by name ("bunny", the default, or "paper-box"). Throws SceneError
/// listing the known names for any other.
Scene builtin_scene(const std::string& name);

}  // namespace oph
