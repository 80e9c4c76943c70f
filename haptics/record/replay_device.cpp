#include "haptics/record/replay_device.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace oph::haptics {

ReplayDevice::ReplayDevice(std::vector<TickRecord> ticks, DeviceCapabilities capabilities, DeviceSample first)
    : ticks_(std::move(ticks)), capabilities_(std::move(capabilities)), first_(first) {
    if (ticks_.empty()) throw std::invalid_argument("replay: the log has no ticks");
    if (!first_.valid || !first_.position_m.allFinite())
        throw std::invalid_argument("replay: the log's first reading is not a finite, valid position");
    forces_.reserve(ticks_.size());
}

DeviceSample ReplayDevice::read(double time_s) {
    DeviceSample s;
    s.time_s = time_s;
    if (next_ == 0) {
        s = first_;
        s.time_s = time_s;
    } else {
        const TickRecord& r = ticks_[std::min(next_, ticks_.size()) - 1];
        s.position_m = r.reading_m;
        s.valid = r.reading_valid;
        s.orientation = r.device_orientation;
    }
    ++next_;
    return s;
}

void ReplayDevice::set_force(const Vec3& force_N) {
    if (forces_.size() < forces_.capacity()) forces_.push_back(force_N);
}

}  // namespace oph::haptics
