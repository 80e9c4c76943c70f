// What a user asked a device to be (a scene's [device] table, a command-line option, the
// app's device menu), and the error a device that cannot be built throws. Every row of the
// device table (haptics/devices/registry/device_registry.hpp) builds its device from one.
#pragma once

#include <functional>
#include <memory>
#include <stdexcept>
#include <string>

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
    /// A key of the device table: "trajectory" (the path played exactly), "hand" (a
    /// simulated hand holding the grip follows the target and yields to the force),
    /// "spidar-sim" (the simulated SPIDAR-G6 held by that simulated hand), "spidar" (the
    /// real SPIDAR-G6 on `port`), or a kind a program registered.
    std::string kind = "trajectory";
    /// The target path (used when `target` is empty).
    Trajectory trajectory;
    /// A live target (m, scene coordinates) at time t (s), e.g. the app's mouse through a
    /// lock-free buffer. It runs in the haptic loop: it must not allocate, lock or log.
    std::function<Vec3(double time_s)> target;
    /// A live target orientation of the grip (scene axes) at time t (s), e.g. the app's
    /// modifier drag; empty: the identity (the calibration pose). The simulated hand holds
    /// the grip at it exactly; the simulated SPIDAR-G6's hand turns the grip towards it with
    /// its rotational spring. It runs in the haptic loop: it must not allocate, lock or log.
    std::function<Quat(double time_s)> orientation_target;
    /// The hand holding the grip ("hand", "spidar-sim").
    HandParams hand;
    /// SPIDAR-G6 frame: a name shipped in assets/spidar/ ("X3", "X4", "X5") or a .toml path.
    std::string frame = "X5";
    /// Scene position (m) of the frame's centre, where calibration puts the grip. When
    /// `centre_at_start` is true (the default) it is taken from the target at t = 0 instead,
    /// or from the trajectory's start: for the press that is above the touched object's top.
    /// A "spidar" request with centre_at_start and neither a target nor a trajectory is
    /// refused (never the scene origin, which may lie inside the object).
    Vec3 frame_centre_m = Vec3::Zero();
    bool centre_at_start = true;
    /// Serial port of the real SPIDAR-G6 ("spidar"), e.g. "/dev/ttyUSB0"; "" = probe.
    std::string port;
    /// Real SPIDAR-G6: the longest wait for a tick's board replies (us); 0 = automatic.
    long reply_timeout_us = 0;
    /// Real SPIDAR-G6: the wait for each board id's BOARD_INFO reply while enumerating (us),
    /// before the loop runs; 0 = the driver's default (50 ms).
    long probe_timeout_us = 0;

    bool live() const { return static_cast<bool>(target); }
};

/// The capabilities of a device that exists only in software (±1 m workspace, 20 N).
DeviceCapabilities virtual_capabilities(const std::string& name);

/// The request's target path as a function of time: the live target, or the trajectory.
std::function<Vec3(double)> target_of(const DeviceRequest& request);

/// DeviceError "device 'KIND': trajectory: ..." unless the request is live or its trajectory
/// can be played.
void require_playable(const DeviceRequest& request);

// The factories of the rows this module ships (one file each).
std::unique_ptr<Device> make_trajectory_device(const DeviceRequest& request);  // trajectory_device.cpp
std::unique_ptr<Device> make_hand_device(const DeviceRequest& request);        // simulated_hand.cpp

}  // namespace oph::haptics
