// Building a haptic run from a scene and command-line overrides (shared by simulate and
// experiment): the device the scene names, the coupling, and the built-in motions.
#pragma once

#include <memory>
#include <string>

#include "engine/world.hpp"
#include "haptics/devices/device.hpp"
#include "haptics/devices/registry/device_registry.hpp"
#include "haptics/devices/trajectory_device.hpp"
#include "haptics/scene/haptic_scene.hpp"

namespace oph::cli {

struct PressPlan {
    double depth_m = 0.005;            ///< device depth below the top at the bottom of a press
    haptics::PressTiming timing;
};

/// The trajectory a scene or option names: "press" (built over the object's top) or a CSV.
Trajectory resolve_trajectory(const std::string& name_or_path, const Model& model, const PressPlan& plan);

/// A device for `kind` (haptics::make_device's kinds: "trajectory", "hand", "spidar-sim",
/// "spidar") following `path`, with the scene's SPIDAR frame and port. An unknown kind is a
/// UsageError; a device that cannot be built throws haptics::DeviceError.
std::unique_ptr<haptics::Device> make_device(const std::string& kind, const Trajectory& path,
                                             const haptics::DeviceDesc& scene_device = {});

/// The hold phase [start, end] of the built-in press, for the metrics.
inline double press_hold_start(const PressPlan& p) { return p.timing.approach_s + p.timing.press_s; }
inline double press_hold_end(const PressPlan& p) { return press_hold_start(p) + p.timing.hold_s; }

/// A coupling by its table key (haptics/coupling/coupling.hpp), 'none' excluded: a haptic run
/// couples. UsageError otherwise.
CouplingDesc::Kind parse_coupling(const std::string& name);
/// The keys parse_coupling takes, from the coupling table: "force|constraint|xpbd" with `sep` "|",
/// "force, constraint or xpbd" with ", " (and " or " before the last).
std::string coupling_choices(const std::string& sep);

}  // namespace oph::cli
