#include "haptics/devices/device_request.hpp"

#include "haptics/devices/trajectory_device.hpp"

namespace oph::haptics {

DeviceCapabilities virtual_capabilities(const std::string& name) {
    DeviceCapabilities c;
    c.name = name;
    c.workspace_m.lo = Vec3::Constant(-1.0);
    c.workspace_m.hi = Vec3::Constant(1.0);
    c.max_force_N = 20.0;
    c.max_stiffness_N_per_m = 1e5;
    return c;
}

std::function<Vec3(double)> target_of(const DeviceRequest& q) {
    if (q.live()) return q.target;
    Trajectory path = q.trajectory;
    return [path](double t) { return path.sample(t); };
}

void require_playable(const DeviceRequest& q) {
    if (q.live()) return;
    if (const std::string e = validate_trajectory(q.trajectory); !e.empty())
        throw DeviceError("device '" + q.kind + "': trajectory: " + e);
}

}  // namespace oph::haptics
