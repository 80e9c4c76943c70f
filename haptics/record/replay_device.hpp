// A device that plays a tick log back (haptics/record/tick_log.hpp): its first read gives the
// reading the recorded session started from (the sidecar's first_reading_m), and read k + 1
// what tick k of the recorded run read (the raw reading, its validity and the grip's
// orientation), so a session driven by it in lockstep meets the same readings in the same
// order. Once the log is used up it holds the last reading. The forces it is asked to render
// are kept, one per logged tick, for comparison (forces()).
#pragma once

#include <cstddef>
#include <vector>

#include "haptics/devices/device.hpp"
#include "haptics/session/session.hpp"

namespace oph::haptics {

class ReplayDevice final : public Device {
public:
    /// std::invalid_argument when `ticks` is empty or `first` is not usable (invalid or not
    /// finite: a session cannot start on it).
    ReplayDevice(std::vector<TickRecord> ticks, DeviceCapabilities capabilities, DeviceSample first);

    const DeviceCapabilities& capabilities() const override { return capabilities_; }
    /// The next logged reading (time_s is ignored: the log's order is the clock).
    /// Allocation-free.
    DeviceSample read(double time_s) override;
    /// Stored in forces() while there is room (one per logged tick), otherwise ignored.
    void set_force(const Vec3& force_N) override;

    /// Readings given so far (the session's constructor takes one more than its ticks).
    std::size_t reads() const { return next_; }
    const std::vector<TickRecord>& ticks() const { return ticks_; }
    /// The forces set, in order (sized for one per logged tick).
    const std::vector<Vec3>& forces() const { return forces_; }

private:
    std::vector<TickRecord> ticks_;
    DeviceCapabilities capabilities_;
    DeviceSample first_;
    std::vector<Vec3> forces_;
    std::size_t next_ = 0;
};

}  // namespace oph::haptics
