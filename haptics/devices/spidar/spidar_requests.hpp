// The simulated SPIDAR-G6 as a row of the device table, and the frame a request names.
#pragma once

#include <memory>

#include "haptics/devices/device_request.hpp"
#include "haptics/devices/spidar/spidar_frame.hpp"

namespace oph::haptics {

/// The frame `request.frame` names; DeviceError naming the kind and the frame.
SpidarFrame spidar_frame_of(const DeviceRequest& request);

/// The frame centre (m, scene) a SPIDAR request calibrates at: the target at t = 0 when
/// centre_at_start, else frame_centre_m. DeviceError when it is not finite, or when it should
/// come from the start but there is neither a target nor a playable trajectory.
Vec3 spidar_centre_of(const DeviceRequest& request);

/// "spidar-sim": the simulated SPIDAR-G6 (SimulatedSpidarHardware) held by a simulated
/// hand that follows the request's target or trajectory.
std::unique_ptr<Device> make_spidar_sim_device(const DeviceRequest& request);

}  // namespace oph::haptics
