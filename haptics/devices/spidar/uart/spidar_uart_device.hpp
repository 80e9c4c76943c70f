// The real SPIDAR-G6 on its UART boards as a row of the device table.
#pragma once

#include <memory>

#include "haptics/devices/device_request.hpp"

namespace oph::haptics {

/// "spidar": the boards on request.port, or on the first serial port where they answer when
/// it is empty; calibrated at spidar_centre_of(request). DeviceError naming the port(s) and
/// what each said.
std::unique_ptr<Device> make_spidar_device(const DeviceRequest& request);

}  // namespace oph::haptics
