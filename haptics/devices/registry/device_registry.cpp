#include "haptics/devices/registry/device_registry.hpp"

#include "engine/scenes.hpp"
#include "haptics/devices/spidar/uart/serial_port.hpp"
#include "haptics/devices/spidar/spidar_device.hpp"
#include "haptics/devices/spidar/spidar_sim.hpp"
#include "haptics/devices/spidar/uart/spidar_uart.hpp"
#include "haptics/devices/trajectory_device.hpp"

namespace oph::haptics {

namespace {

DeviceCapabilities virtual_capabilities(const std::string& name) {
    DeviceCapabilities c;
    c.name = name;
    c.workspace_m.lo = Vec3::Constant(-1.0);
    c.workspace_m.hi = Vec3::Constant(1.0);
    c.max_force_N = 20.0;
    c.max_stiffness_N_per_m = 1e5;
    return c;
}

std::string kinds_text() {
    std::string s;
    for (const std::string& k : device_kinds()) s += (s.empty() ? "'" : ", '") + k + "'";
    return s;
}

/// The frame a SPIDAR request names; DeviceError naming the kind and the frame.
SpidarFrame frame_of(const DeviceRequest& q) {
    try {
        return find_spidar_frame(q.frame);
    } catch (const SceneError& e) {
        throw DeviceError("device '" + q.kind + "': frame = '" + q.frame + "': " + e.what());
    }
}

/// The UART boards on `port`, or on the first serial port where they answer when `port` is
/// empty. DeviceError naming the port(s) and what each said.
std::unique_ptr<SpidarUart> open_spidar_boards(const std::string& port, long reply_timeout_us) {
    SpidarUartOptions o;
    o.reply_timeout_us = reply_timeout_us;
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

const std::vector<std::string>& device_kinds() {
    static const std::vector<std::string> kinds{"trajectory", "hand", "spidar-sim", "spidar"};
    return kinds;
}

std::string device_kind_of(DeviceDesc::Kind kind) {
    switch (kind) {
        case DeviceDesc::Kind::None: return "";
        case DeviceDesc::Kind::Trajectory: return "trajectory";
        case DeviceDesc::Kind::SpidarSim: return "spidar-sim";
        case DeviceDesc::Kind::Spidar: return "spidar";
        case DeviceDesc::Kind::Mouse: return "hand";
    }
    return "";
}

DeviceRequest device_request(const DeviceDesc& d, Trajectory path) {
    DeviceRequest q;
    q.kind = device_kind_of(d.kind);
    q.trajectory = std::move(path);
    q.frame = d.frame;
    q.port = d.port;
    q.reply_timeout_us = d.reply_timeout_us;
    return q;
}

std::unique_ptr<Device> make_device(const DeviceRequest& q) {
    const bool live = static_cast<bool>(q.target);
    if (!live && (q.kind == "trajectory" || q.kind == "hand" || q.kind == "spidar-sim"))
        if (const std::string e = validate_trajectory(q.trajectory); !e.empty())
            throw DeviceError("device '" + q.kind + "': trajectory: " + e);
    try {
        if (q.kind == "trajectory") {
            if (live)
                throw DeviceError("device 'trajectory' plays a trajectory; a live target needs 'hand' or 'spidar-sim'");
            return std::make_unique<TrajectoryDevice>(q.trajectory, virtual_capabilities("scripted trajectory"));
        }
        if (q.kind == "hand") {
            if (live) return std::make_unique<SimulatedHand>(q.target, q.hand, virtual_capabilities("simulated hand"));
            return std::make_unique<SimulatedHand>(q.trajectory, q.hand, virtual_capabilities("simulated hand"));
        }
        if (q.kind == "spidar-sim") {
            SpidarFrame frame = frame_of(q);
            SimulatedHand::Target scene_target;
            if (live) {
                scene_target = q.target;
            } else {
                Trajectory path = q.trajectory;
                scene_target = [path](double t) { return path.sample(t); };
            }
            const Vec3 centre = q.centre_at_start ? Vec3(scene_target(0.0)) : q.frame_centre_m;
            if (!centre.allFinite()) throw DeviceError("device 'spidar-sim': the frame centre is not finite");
            SpidarSimParams sim;
            sim.hand = q.hand;
            auto io = std::make_unique<SimulatedSpidarHardware>(
                frame, sim, [scene_target, centre](double t) { return Vec3(scene_target(t) - centre); });
            SpidarDeviceSettings ds;
            ds.centre_m = centre;
            return std::make_unique<SpidarDevice>(std::move(frame), std::move(io), ds);
        }
        if (q.kind == "spidar") {
            SpidarFrame frame = frame_of(q);
            // The scene position of the frame centre: where the user holds the grip when the
            // device calibrates (at construction).
            Vec3 centre = q.frame_centre_m;
            if (q.centre_at_start) {
                if (live)
                    centre = q.target(0.0);
                else if (validate_trajectory(q.trajectory).empty())
                    centre = q.trajectory.sample(0.0);
                else  // never the scene origin by default: it may lie inside the object
                    throw DeviceError(
                        "device 'spidar': centre_at_start is set but there is neither a trajectory nor a target "
                        "to take the frame centre from; set centre_at_start = false and frame_centre_m to the "
                        "scene position (m) where the grip is held at calibration (e.g. above the object's top)");
            }
            if (!centre.allFinite()) throw DeviceError("device 'spidar': the frame centre is not finite");
            std::unique_ptr<SpidarIo> io = open_spidar_boards(q.port, q.reply_timeout_us);
            SpidarDeviceSettings ds;
            ds.centre_m = centre;
            return std::make_unique<SpidarDevice>(std::move(frame), std::move(io), ds);
        }
    } catch (const std::invalid_argument& e) {
        throw DeviceError("device '" + q.kind + "': " + e.what());
    }
    throw DeviceError("device kind = '" + q.kind + "': expected one of " + kinds_text());
}

}  // namespace oph::haptics
