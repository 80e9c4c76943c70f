// A scene as a haptic program reads it: the engine's part (objects, solver, effects, sleep:
// engine/scenes.hpp) and the tables the haptic layer owns, read here by their owners:
// [coupling] (haptics/coupling), [device] (the device table), [record] and [tool]
// (haptics/tool).
#pragma once

#include <string>
#include <string_view>

#include "engine/scenes.hpp"
#include "engine/world.hpp"
#include "haptics/coupling/coupling.hpp"
#include "haptics/devices/registry/device_registry.hpp"
#include "haptics/tool/tool.hpp"

namespace oph::haptics {

/// What a run writes.
struct RecordDesc {
    std::string csv_path;         ///< "" records nothing; absolute after loading
    double rate_hz = 1000.0;
    bool surface = false;         ///< the blended surface is wanted every step
};

struct HapticScene : Scene {
    CouplingDesc coupling;
    DeviceDesc device;
    RecordDesc record;
    ToolDesc tool;                ///< [tool]: what the user holds (the built-in sphere by default)
};

/// The top-level tables this layer reads: coupling, device, record.
const std::vector<std::string>& haptic_scene_tables();

/// Parses and validates a scene file, loading its meshes. Throws SceneError naming the file,
/// line, key and value, also for a top-level table nobody reads ("did you mean").
HapticScene load_haptic_scene(const std::string& path);

/// The same for scene text held in memory: `path` names it in messages and its directory is
/// where meshes, trajectories and frame files are found (no file of that name need exist).
HapticScene load_haptic_scene_text(std::string_view text, const std::string& path);

/// A shipped scene by name (assets/scenes/NAME.toml), or any scene file by path.
HapticScene find_haptic_scene(const std::string& name_or_path);

/// The scene's world; the surface is blended when `surface_wanted`, the scene records it,
/// or a device touches it.
World make_haptic_world(const HapticScene& scene, bool surface_wanted);

}  // namespace oph::haptics
