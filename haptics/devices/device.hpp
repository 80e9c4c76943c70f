// The device interface shared by every end-point source: scripted trajectories, the
// simulated hand, the mouse and the SPIDAR-G6 (real or simulated). One virtual call per
// haptic tick, never per particle. Implementations must not allocate, lock or log in
// read() or set_force(): they run inside the 1 kHz loop.
#pragma once

#include <cstdint>
#include <string>

#include "engine/math.hpp"
#include "engine/mesh.hpp"

namespace oph::haptics {

/// What a device can do (the coupling clamps to these).
struct DeviceCapabilities {
    std::string name;
    Aabb workspace_m;                   ///< reachable end-point positions
    double max_force_N = 20.0;          ///< largest force it can render
    double max_stiffness_N_per_m = 2000.0;  ///< largest stable rendered stiffness
    bool has_orientation = false;       ///< 6-DOF pose (SPIDAR-G6) or 3-DOF position only
    double max_torque_Nm = 0.0;         ///< largest torque it can render (0: forces only)
};

/// One reading of the end-point.
struct DeviceSample {
    double time_s = 0.0;
    Vec3 position_m = Vec3::Zero();
    Vec3 velocity_mps = Vec3::Zero();
    Quat orientation = Quat::Identity();
    std::uint32_t buttons = 0;
    bool valid = true;  ///< false: this tick's reading was lost (counted by the device)
};

class Device {
public:
    virtual ~Device() = default;
    virtual const DeviceCapabilities& capabilities() const = 0;
    /// Advances to time t (s) and reads the end-point.
    virtual DeviceSample read(double time_s) = 0;
    /// The force (N) the user should feel from now on, already clamped by the caller.
    virtual void set_force(const Vec3& force_N) = 0;
    /// The wrench the user should feel: a force (N) at the grip centre and a torque (N m),
    /// already clamped by the caller. A device without torque (max_torque_Nm 0) renders the
    /// force alone; a device that wraps another must pass the wrench on.
    virtual void set_wrench(const Vec3& force_N, const Vec3& torque_Nm) {
        (void)torque_Nm;
        set_force(force_N);
    }
};

/// Scales f down to at most max_N in magnitude, keeping its direction: a force is clamped,
/// never zeroed. A non-finite force gives zero (the NaN guard of the device layer).
Vec3 clamp_force(const Vec3& force_N, double max_N);

}  // namespace oph::haptics
