// The device table: every kind of device a scene, the CLI, the app or a study can ask for,
// listed once (key, label, what drives it, the [device] keys it reads, its factory). Adding
// a device is one file with its factory and one row in device_registry.cpp, or, for a
// program's own device (a test double, a lab's prototype), register_device_kind() at start-up
// (docs/architecture.md, "A new device").
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "engine/scene_reader.hpp"
#include "engine/trajectory.hpp"
#include "haptics/devices/device.hpp"
#include "haptics/devices/device_request.hpp"

namespace oph::haptics {

/// What moves a kind's end-point.
enum class DeviceDrive {
    Path,      ///< plays a trajectory exactly (no live target)
    Target,    ///< a simulated hand follows a trajectory or a live target (the app's mouse)
    Hardware,  ///< a person's hand on real hardware (a trajectory or target only places its centre)
};

/// One row of the device table.
struct DeviceKindInfo {
    std::string key;        ///< scenes and CLI: "spidar-sim"
    std::string label;      ///< `device list`, reports: "simulated SPIDAR-G6"
    std::string app_label;  ///< the app's device menu: "mouse: sim. SPIDAR-G6"
    DeviceDrive drive = DeviceDrive::Path;
    /// The [device] keys it reads beyond kind and haptic_rate_hz, among "trajectory",
    /// "frame", "port", "reply_timeout_us" and "hand" (the hand_* keys); any other given
    /// key is an error.
    std::vector<std::string> options;
    std::function<std::unique_ptr<Device>(const DeviceRequest&)> make;
};

/// Every kind: the shipped rows, then any registered ones.
const std::vector<DeviceKindInfo>& device_table();
/// The row with this key, or nullptr.
const DeviceKindInfo* find_device_kind(const std::string& key);
/// Adds a row (a test double, a lab's own device). Call at start-up, before any device is
/// built or any table is read on another thread. std::invalid_argument for an empty or taken
/// key or an empty factory.
void register_device_kind(DeviceKindInfo row);
/// The keys, in table order.
std::vector<std::string> device_kinds();

/// A scene's [device] table (docs/scenes.md).
struct DeviceDesc {
    std::string kind = "none";    ///< "none" or a key of the device table
    std::string trajectory;       ///< a built-in motion name or an absolute CSV path
    /// SPIDAR-G6 frame: a name in assets/spidar/ or an absolute .toml path
    std::string frame = "X5";
    std::string port;             ///< spidar: the serial port ("" = probe every port)
    /// spidar: the longest wait for a tick's board replies (us); 0 = the driver's automatic
    /// budget (600 us plus each further board's wire time). Raise it for a USB adapter with
    /// a slow latency timer.
    long reply_timeout_us = 0;
    double haptic_rate_hz = 1000.0;
    /// hand, spidar-sim: the simulated hand holding the grip (hand_mass_kg,
    /// hand_stiffness_N_per_m, hand_damping_ratio)
    HandParams hand;

    bool none() const { return kind == "none"; }
};

/// Reads a scene's [device] table; relative paths are taken from `scene_dir`. Throws
/// SceneError naming the file, line, key and value.
DeviceDesc read_device_table(TableReader& table, const std::string& scene_dir);

/// A request from a scene's [device] table (kind, frame, port) and the path to follow.
DeviceRequest device_request(const DeviceDesc& scene_device, Trajectory path);

/// Builds the device its row's factory makes. Throws DeviceError naming the field and value
/// for an unknown kind, a bad trajectory, a frame that cannot be loaded, or hardware that is
/// not there.
std::unique_ptr<Device> make_device(const DeviceRequest& request);

}  // namespace oph::haptics
