#include "haptics/device_factory.hpp"

#include "engine/scenes.hpp"
#include "haptics/spidar_device.hpp"
#include "haptics/spidar_sim.hpp"
#include "haptics/trajectory_device.hpp"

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

}  // namespace

const std::vector<std::string>& device_kinds() {
    static const std::vector<std::string> kinds{"trajectory", "hand", "spidar-sim", "spidar"};
    return kinds;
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
            SpidarFrame frame;
            try {
                frame = find_spidar_frame(q.frame);
            } catch (const SceneError& e) {
                throw DeviceError(std::string("device 'spidar-sim': frame = '") + q.frame + "': " + e.what());
            }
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
            // The UART driver (haptics/spidar_uart.*) is built on its own branch and wired in
            // here when it is merged.
            throw DeviceError("device 'spidar' on port '" + (q.port.empty() ? std::string("(probe all)") : q.port) +
                              "': the SPIDAR-G6 UART driver is not linked in this build; use 'spidar-sim' for the "
                              "simulated SPIDAR-G6");
        }
    } catch (const std::invalid_argument& e) {
        throw DeviceError("device '" + q.kind + "': " + e.what());
    }
    throw DeviceError("device kind = '" + q.kind + "': expected one of " + kinds_text());
}

}  // namespace oph::haptics
