#include "haptics/devices/device.hpp"

namespace oph::haptics {

Vec3 clamp_force(const Vec3& f, double max_N) {
    if (!f.allFinite()) return Vec3::Zero();
    const double n = f.norm();
    return n > max_N ? Vec3(f * (max_N / n)) : f;
}

}  // namespace oph::haptics
