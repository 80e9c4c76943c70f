// A 6-DOF grip whose pose is a function of time: the scripted device of the tool tests and the
// hard-case catalogue's tool cases. It keeps the last wrench it was asked to render.
#pragma once

#include <functional>
#include <utility>

#include "haptics/devices/device.hpp"

namespace oph::haptics {

class ScriptedPoseDevice final : public Device {
public:
    /// `caps` as given, with has_orientation set.
    ScriptedPoseDevice(std::function<Vec3(double)> position_m, std::function<Quat(double)> orientation,
                       DeviceCapabilities caps)
        : position_(std::move(position_m)), orientation_(std::move(orientation)), caps_(std::move(caps)) {
        caps_.has_orientation = true;
    }
    const DeviceCapabilities& capabilities() const override { return caps_; }
    DeviceSample read(double t) override {
        DeviceSample s;
        s.time_s = t;
        s.position_m = position_(t);
        s.orientation = orientation_(t);
        return s;
    }
    void set_force(const Vec3& f) override { set_wrench(f, Vec3::Zero()); }
    void set_wrench(const Vec3& f, const Vec3& tau) override {
        force_N = f;
        torque_Nm = tau;
    }
    Vec3 force_N = Vec3::Zero();    ///< the last force asked for (N)
    Vec3 torque_Nm = Vec3::Zero();  ///< the last torque asked for (N m)

private:
    std::function<Vec3(double)> position_;
    std::function<Quat(double)> orientation_;
    DeviceCapabilities caps_;
};

}  // namespace oph::haptics
