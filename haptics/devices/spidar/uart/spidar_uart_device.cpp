#include "haptics/devices/spidar/uart/spidar_uart_device.hpp"

#include "haptics/devices/spidar/spidar_device.hpp"
#include "haptics/devices/spidar/spidar_requests.hpp"
#include "haptics/devices/spidar/uart/serial_port.hpp"
#include "haptics/devices/spidar/uart/spidar_uart.hpp"

namespace oph::haptics {

namespace {

/// The UART boards on `port`, or on the first serial port where they answer when `port` is
/// empty. DeviceError naming the port(s) and what each said.
std::unique_ptr<SpidarUart> open_spidar_boards(const std::string& port, long reply_timeout_us,
                                               long probe_timeout_us) {
    SpidarUartOptions o;
    o.reply_timeout_us = reply_timeout_us;
    if (probe_timeout_us > 0) o.probe_timeout_us = probe_timeout_us;
    if (!port.empty()) {
        o.port = port;
        try {
            return std::make_unique<SpidarUart>(o);
        } catch (const std::runtime_error& e) {
            throw DeviceError("device 'spidar': port = '" + port + "': " + e.what());
        }
    }
    const std::vector<std::string> ports = list_serial_ports("/dev");
    if (ports.empty())
        throw DeviceError("device 'spidar': no serial ports in /dev (looked for ttyUSB*, ttyACM*, ttyS*); "
                          "connect the SPIDAR-G6 or set device.port");
    std::string tried;
    for (const std::string& p : ports) {
        o.port = p;
        try {
            return std::make_unique<SpidarUart>(o);
        } catch (const std::runtime_error& e) {
            tried += std::string("\n  ") + e.what();
        }
    }
    throw DeviceError("device 'spidar': no SPIDAR-G6 found on any serial port; tried:" + tried);
}

}  // namespace

std::unique_ptr<Device> make_spidar_device(const DeviceRequest& q) {
    SpidarFrame frame = spidar_frame_of(q);
    // the scene position of the frame centre: where the user holds the grip when the device
    // calibrates (at construction)
    const Vec3 centre = spidar_centre_of(q);
    std::unique_ptr<SpidarIo> io = open_spidar_boards(q.port, q.reply_timeout_us, q.probe_timeout_us);
    SpidarDeviceSettings ds;
    ds.centre_m = centre;
    return std::make_unique<SpidarDevice>(std::move(frame), std::move(io), ds);
}

}  // namespace oph::haptics
