// A time-stamped path for the device end-point (a scripted trajectory): plain data, read
// from CSV. The haptics module turns it into a device.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "engine/math.hpp"

namespace oph {

struct Trajectory {
    std::vector<double> time_s;     ///< strictly increasing
    std::vector<Vec3> position_m;   ///< end-point position at each time
    /// Linear interpolation, held at the ends.
    Vec3 sample(double t) const;
    double duration_s() const { return time_s.empty() ? 0.0 : time_s.back() - time_s.front(); }
};

/// Built-in motions that scenes may name instead of a file ("press": down, hold, release
/// over the object's top).
const std::vector<std::string>& builtin_trajectory_names();

/// The largest |time_s| (s) and |x_m|, |y_m|, |z_m| (m) a trajectory file may hold.
inline constexpr double kMaxTrajectoryTime_s = 1e9;
inline constexpr double kMaxTrajectoryPosition_m = 1e6;

/// Reads "time_s,x_m,y_m,z_m" rows (an optional header line; '#' comments). Throws
/// std::runtime_error "FILE:LINE: problem" for a missing file, a malformed or non-finite
/// number, a value beyond the limits above, fewer than two rows, or time that does not
/// increase.
Trajectory load_trajectory_csv(const std::string& path);

/// The same for CSV text held in memory; `path` names it in messages (no file is opened).
Trajectory parse_trajectory_csv(std::string_view text, const std::string& path);

}  // namespace oph
