// A mesh dropped on the window becomes a scene: a scene file written beside the recent
// scenes list (XDG_CONFIG_HOME or ~/.config, op-haptics/dropped/NAME-TAG.toml, TAG a hash of
// the mesh's path, so each mesh has its own) that names the mesh by its absolute path with the default bunny's settings (8 cm tall, 50 g, 80
// particles, stiffness 0.5, the lowest 4 mm held). The scene then loads through the change
// path like any other, and can be edited and reloaded.
#pragma once

#include <string>

namespace oph::app {

/// Whether `path` ends in an extension the mesh loader reads (.obj .ply .stl .off .gltf
/// .glb .dae .fbx .3ds, any case).
bool is_mesh_file(const std::string& path);

/// Writes the scene for `mesh_path` into `dir` ("" = the default place) and returns its
/// path (dropping the same mesh again writes the same file anew). std::runtime_error naming
/// the file when the mesh is not there (nothing is written), the scene cannot be written, or
/// no place is set.
std::string write_mesh_scene(const std::string& mesh_path, const std::string& dir = "");

}  // namespace oph::app
