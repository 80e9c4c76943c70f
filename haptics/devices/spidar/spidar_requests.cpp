#include "haptics/devices/spidar/spidar_requests.hpp"

#include "engine/scenes.hpp"
#include "haptics/devices/spidar/spidar_device.hpp"
#include "haptics/devices/spidar/spidar_sim.hpp"
#include "haptics/devices/trajectory_device.hpp"

namespace oph::haptics {

SpidarFrame spidar_frame_of(const DeviceRequest& q) {
    try {
        return find_spidar_frame(q.frame);
    } catch (const SceneError& e) {
        throw DeviceError("device '" + q.kind + "': frame = '" + q.frame + "': " + e.what());
    }
}

Vec3 spidar_centre_of(const DeviceRequest& q) {
    Vec3 centre = q.frame_centre_m;
    if (q.centre_at_start) {
        if (q.live())
            centre = q.target(0.0);
        else if (validate_trajectory(q.trajectory).empty())
            centre = q.trajectory.sample(0.0);
        else  // never the scene origin by default: it may lie inside the object
            throw DeviceError("device '" + q.kind +
                              "': centre_at_start is set but there is neither a trajectory nor a target "
                              "to take the frame centre from; set centre_at_start = false and frame_centre_m to the "
                              "scene position (m) where the grip is held at calibration (e.g. above the object's top)");
    }
    if (!centre.allFinite()) throw DeviceError("device '" + q.kind + "': the frame centre is not finite");
    return centre;
}

std::unique_ptr<Device> make_spidar_sim_device(const DeviceRequest& q) {
    require_playable(q);
    SpidarFrame frame = spidar_frame_of(q);
    const std::function<Vec3(double)> scene_target = target_of(q);
    const Vec3 centre = q.centre_at_start ? Vec3(scene_target(0.0)) : q.frame_centre_m;
    if (!centre.allFinite()) throw DeviceError("device 'spidar-sim': the frame centre is not finite");
    SpidarSimParams sim;
    sim.hand = q.hand;
    auto io = std::make_unique<SimulatedSpidarHardware>(
        frame, sim, [scene_target, centre](double t) { return Vec3(scene_target(t) - centre); });
    if (q.orientation_target) io->set_orientation_target(q.orientation_target);  // frame axes = scene axes
    SpidarDeviceSettings ds;
    ds.centre_m = centre;
    return std::make_unique<SpidarDevice>(std::move(frame), std::move(io), ds);
}

}  // namespace oph::haptics
