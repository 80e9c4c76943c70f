#include "engine/trajectory.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace oph {

Vec3 Trajectory::sample(double t) const {
    if (time_s.empty()) return Vec3::Zero();
    if (t <= time_s.front()) return position_m.front();
    if (t >= time_s.back()) return position_m.back();
    const auto it = std::upper_bound(time_s.begin(), time_s.end(), t);
    const std::size_t k = static_cast<std::size_t>(it - time_s.begin());
    const double a = (t - time_s[k - 1]) / (time_s[k] - time_s[k - 1]);
    return (1.0 - a) * position_m[k - 1] + a * position_m[k];
}

const std::vector<std::string>& builtin_trajectory_names() {
    static const std::vector<std::string> names = {"press"};
    return names;
}

namespace {

Trajectory read_trajectory_csv(std::istream& in, const std::string& path) {
    Trajectory t;
    std::string line;
    int line_no = 0;
    bool header_allowed = true;
    while (std::getline(in, line)) {
        ++line_no;
        const auto first = line.find_first_not_of(" \t\r");
        if (first == std::string::npos || line[first] == '#') continue;
        std::vector<double> v;
        std::stringstream ss(line);
        std::string cell;
        bool numeric = true;
        while (std::getline(ss, cell, ',')) {
            const char* s = cell.c_str();
            char* end = nullptr;
            errno = 0;
            const double x = std::strtod(s, &end);
            while (end && (*end == ' ' || *end == '\t' || *end == '\r')) ++end;
            if (end == s || *end != '\0' || errno == ERANGE) {
                numeric = false;
                break;
            }
            v.push_back(x);
        }
        if (!numeric) {
            if (header_allowed) {  // the first non-comment line may be a header
                header_allowed = false;
                continue;
            }
            throw std::runtime_error(path + ":" + std::to_string(line_no) +
                                     ": expected four numbers time_s,x_m,y_m,z_m, found '" + line + "'");
        }
        header_allowed = false;
        if (v.size() != 4)
            throw std::runtime_error(path + ":" + std::to_string(line_no) + ": expected 4 columns time_s,x_m,y_m,z_m, found " +
                                     std::to_string(v.size()));
        // Bounded, so that every sample and a device's velocity (differences over 1 ms) stay finite.
        static constexpr const char* kColumns[] = {"time_s", "x_m", "y_m", "z_m"};
        for (std::size_t k = 0; k < 4; ++k) {
            const double limit = k == 0 ? kMaxTrajectoryTime_s : kMaxTrajectoryPosition_m;
            if (!std::isfinite(v[k]) || std::abs(v[k]) > limit) {
                std::ostringstream o;
                o << path << ":" << line_no << ": " << kColumns[k] << " = " << v[k] << ": expected a finite value within +-"
                  << limit << (k == 0 ? " s" : " m");
                throw std::runtime_error(o.str());
            }
        }
        if (!t.time_s.empty() && !(v[0] > t.time_s.back()))
            throw std::runtime_error(path + ":" + std::to_string(line_no) + ": time_s = " + std::to_string(v[0]) +
                                     " does not increase (previous " + std::to_string(t.time_s.back()) + ")");
        t.time_s.push_back(v[0]);
        t.position_m.emplace_back(v[1], v[2], v[3]);
    }
    if (t.time_s.size() < 2)
        throw std::runtime_error(path + ": a trajectory needs at least two rows, found " +
                                 std::to_string(t.time_s.size()));
    return t;
}

}  // namespace

Trajectory load_trajectory_csv(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error(path + ": trajectory file not found or unreadable");
    return read_trajectory_csv(in, path);
}

Trajectory parse_trajectory_csv(std::string_view text, const std::string& path) {
    std::istringstream in{std::string(text)};
    return read_trajectory_csv(in, path);
}

}  // namespace oph
