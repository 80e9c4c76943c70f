// Building a device from what a user asked for (a scene's [device] section, a command-line
// option, the app's device menu): the scripted trajectory, the simulated hand, the
// simulated SPIDAR-G6 and the real SPIDAR-G6 on its UART boards (spidar_uart.hpp). Shared by
// the CLI and the GUI app.
#pragma once

#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/scenes.hpp"
#include "engine/trajectory.hpp"
#include "haptics/devices/device.hpp"
#include "haptics/devices/simulated_hand.hpp"

namespace oph::haptics {

/// A device that cannot be built: an unknown kind, a bad frame, a port that is not there.
/// The message names the field and the value.
struct DeviceError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

/// What to build.
struct DeviceRequest {
    /// "trajectory" (the path played exactly), "hand" (a simulated hand holding the grip
    /// follows the target and yields to the force), "spidar-sim" (the simulated SPIDAR-G6
    /// held by that simulated hand), "spidar" (the real SPIDAR-G6 on `port`).
    std::string kind = "trajectory";
    /// The target path (used when `target` is empty).
    Trajectory trajectory;
    /// A live target (m, scene coordinates) at time t (s), e.g. the app's mouse through a
    /// lock-free buffer. It runs in the haptic loop: it must not allocate, lock or log.
    std::function<Vec3(double time_s)> target;
    /// The hand holding the grip ("hand", "spidar-sim").
    HandParams hand;
    /// SPIDAR-G6 frame: a name shipped in assets/spidar/ ("X3", "X4", "X5") or a .toml path.
    std::string frame = "X5";
    /// Scene position (m) of the frame's centre, where calibration puts the grip. When
    /// `centre_at_start` is true (the default, and what device_request() gives) it is taken
    /// from the target at t = 0 instead, or from the trajectory's start: for the press that is
    /// above the touched object's top. A "spidar" request with centre_at_start and neither a
    /// target nor a trajectory is refused (never the scene origin, which may lie inside the
    /// object).
    Vec3 frame_centre_m = Vec3::Zero();
    bool centre_at_start = true;
    /// Serial port of the real SPIDAR-G6 ("spidar"), e.g. "/dev/ttyUSB0"; "" = probe.
    std::string port;
    /// Real SPIDAR-G6: the longest wait for a tick's board replies (us); 0 = automatic.
    long reply_timeout_us = 0;
};

/// The kinds make_device knows, in the order above.
const std::vector<std::string>& device_kinds();

/// The request kind a scene's [device] kind names: trajectory -> "trajectory", spidar-sim ->
/// "spidar-sim", spidar -> "spidar", mouse -> "hand" (the mouse moves a simulated hand's
/// target), none -> "".
std::string device_kind_of(DeviceDesc::Kind kind);

/// A request from a scene's [device] section (kind, frame, port) and the path to follow.
DeviceRequest device_request(const DeviceDesc& scene_device, Trajectory path);

/// Builds the device. Throws DeviceError naming the field and value for an unknown kind,
/// a bad trajectory, a frame that cannot be loaded, or hardware that is not there.
std::unique_ptr<Device> make_device(const DeviceRequest& request);

}  // namespace oph::haptics
