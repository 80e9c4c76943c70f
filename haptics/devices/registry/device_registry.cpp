#include "haptics/devices/registry/device_registry.hpp"

#include <algorithm>
#include <filesystem>

#include "engine/scenes.hpp"
#include "haptics/devices/spidar/spidar_requests.hpp"
#include "haptics/devices/spidar/uart/spidar_uart_device.hpp"

namespace oph::haptics {

namespace fs = std::filesystem;

namespace {

std::vector<DeviceKindInfo>& rows() {
    static std::vector<DeviceKindInfo> table{
        {"trajectory", "scripted trajectory", "scripted press", DeviceDrive::Path, {"trajectory"}, make_trajectory_device},
        {"hand", "simulated hand", "mouse: sim. hand", DeviceDrive::Target, {"trajectory", "hand"}, make_hand_device},
        {"spidar-sim", "simulated SPIDAR-G6", "mouse: sim. SPIDAR-G6", DeviceDrive::Target,
         {"trajectory", "frame", "hand"}, make_spidar_sim_device},
        {"spidar", "SPIDAR-G6 (UART boards)", "SPIDAR-G6 (serial)", DeviceDrive::Hardware,
         {"frame", "port", "reply_timeout_us"}, make_spidar_device},
    };
    return table;
}

std::string quoted_list(const std::vector<std::string>& names) {
    std::string s;
    for (const std::string& n : names) s += (s.empty() ? "'" : ", '") + n + "'";
    return s;
}

/// The kinds whose row reads `option`.
std::vector<std::string> kinds_reading(const std::string& option) {
    std::vector<std::string> out;
    for (const DeviceKindInfo& row : device_table())
        if (std::find(row.options.begin(), row.options.end(), option) != row.options.end()) out.push_back(row.key);
    return out;
}

bool reads(const DeviceKindInfo* row, const std::string& option) {
    return row && std::find(row->options.begin(), row->options.end(), option) != row->options.end();
}

/// An option the kind does not read: "conflicts with device.kind = 'K' (only 'a', 'b' read it)".
/// `option` is the row's name for the key's group ("hand" for the hand_* keys).
void refuse_option(TableReader& r, const std::string& key, const DeviceDesc& d, const std::string& option = "") {
    r.fail(key, "conflicts with device.kind = '" + d.kind + "' (only " +
                    quoted_list(kinds_reading(option.empty() ? key : option)) + " read device." + key + ")");
}

void read_trajectory(TableReader& r, DeviceDesc& d, const fs::path& dir) {
    const auto t = r.string("trajectory");
    if (!t) return;
    const auto& names = builtin_trajectory_names();
    if (std::find(names.begin(), names.end(), *t) != names.end()) {
        d.trajectory = *t;
        return;
    }
    const fs::path p = (dir / *t).lexically_normal();
    if (p.extension() != ".csv") {
        std::string msg = "expected a built-in motion (";
        for (const std::string& n : names) msg += "'" + n + "'";
        msg += ") or a .csv file";
        if (const std::string c = closest(*t, names); !c.empty()) msg += " (did you mean '" + c + "'?)";
        r.fail("trajectory", msg);
    }
    try {
        load_trajectory_csv(p.string());
    } catch (const std::runtime_error& e) {
        r.fail("trajectory", e.what());
    }
    d.trajectory = p.string();
}

void read_frame(TableReader& r, DeviceDesc& d, const fs::path& dir) {
    const auto f = r.string("frame");
    if (!f) return;
    const bool is_path = f->find('/') != std::string::npos || fs::path(*f).extension() == ".toml";
    if (is_path) {
        const fs::path p = (dir / *f).lexically_normal();
        if (!fs::exists(p)) r.fail("frame", "no such frame file: " + p.string());
        d.frame = p.string();
        return;
    }
    const std::vector<std::string> names = asset_toml_names("spidar");
    if (std::find(names.begin(), names.end(), *f) == names.end()) {
        std::string msg = "unknown SPIDAR frame (shipped:";
        for (const std::string& n : names) msg += " " + n;
        msg += "; or a .toml path)";
        if (const std::string c = closest(*f, names); !c.empty()) msg += " (did you mean '" + c + "'?)";
        r.fail("frame", msg);
    }
    d.frame = *f;
}

/// The simulated hand's mechanics (option "hand"): hand_mass_kg, hand_stiffness_N_per_m,
/// hand_damping_ratio, each optional, validated as HandParams.
void read_hand(TableReader& r, DeviceDesc& d, const DeviceKindInfo* row) {
    const std::pair<const char*, double*> keys[] = {{"hand_mass_kg", &d.hand.mass_kg},
                                                    {"hand_stiffness_N_per_m", &d.hand.stiffness_N_per_m},
                                                    {"hand_damping_ratio", &d.hand.damping_ratio}};
    for (const auto& [key, field] : keys) {
        const auto v = r.number(key);
        if (!v) continue;
        if (!reads(row, "hand")) refuse_option(r, key, d, "hand");
        *field = *v;
    }
    r.require_range("hand_mass_kg", d.hand.mass_kg, 0.0, 100.0, true);
    r.require_range("hand_stiffness_N_per_m", d.hand.stiffness_N_per_m, 0.0, 1e5, true);
    r.require_range("hand_damping_ratio", d.hand.damping_ratio, 0.0, 100.0);
}

}  // namespace

const std::vector<DeviceKindInfo>& device_table() { return rows(); }

const DeviceKindInfo* find_device_kind(const std::string& key) {
    for (const DeviceKindInfo& row : device_table())
        if (row.key == key) return &row;
    return nullptr;
}

void register_device_kind(DeviceKindInfo row) {
    if (row.key.empty() || row.key == "none") throw std::invalid_argument("register_device_kind: the key must be a name other than 'none'");
    if (find_device_kind(row.key)) throw std::invalid_argument("register_device_kind: '" + row.key + "' is taken");
    if (!row.make) throw std::invalid_argument("register_device_kind: '" + row.key + "' has no factory");
    rows().push_back(std::move(row));
}

std::vector<std::string> device_kinds() {
    std::vector<std::string> keys;
    for (const DeviceKindInfo& row : device_table()) keys.push_back(row.key);
    return keys;
}

DeviceDesc read_device_table(TableReader& r, const std::string& scene_dir) {
    DeviceDesc d;
    const fs::path dir(scene_dir);
    if (const auto k = r.string("kind")) {
        std::vector<std::string> keys = device_kinds();
        keys.insert(keys.begin(), "none");
        if (std::find(keys.begin(), keys.end(), *k) == keys.end()) {
            std::string msg = "expected one of";
            for (const std::string& n : keys) msg += " '" + n + "'";
            if (const std::string c = closest(*k, keys); !c.empty()) msg += " (did you mean '" + c + "'?)";
            r.fail("kind", msg);
        }
        d.kind = *k;
    }
    const DeviceKindInfo* row = find_device_kind(d.kind);
    if (const auto rate = r.number("haptic_rate_hz")) d.haptic_rate_hz = r.require_range("haptic_rate_hz", *rate, 100.0, 20000.0);
    read_trajectory(r, d, dir);
    if (!d.trajectory.empty() && !reads(row, "trajectory")) refuse_option(r, "trajectory", d);
    read_frame(r, d, dir);
    if (r.has("frame") && !reads(row, "frame")) refuse_option(r, "frame", d);
    read_hand(r, d, row);
    if (const auto port = r.string("port")) {
        if (!reads(row, "port")) refuse_option(r, "port", d);
        d.port = *port;
    }
    if (const auto v = r.integer("reply_timeout_us")) {
        if (!reads(row, "reply_timeout_us")) refuse_option(r, "reply_timeout_us", d);
        if (*v < 0 || *v > 100000) r.fail("reply_timeout_us", "must be in [0, 100000] us (0 = automatic)");
        d.reply_timeout_us = static_cast<long>(*v);
    }
    if (row && row->drive == DeviceDrive::Path && d.trajectory.empty())
        r.fail("trajectory", "is required with device.kind = '" + d.kind + "'");
    r.finish();
    return d;
}

DeviceRequest device_request(const DeviceDesc& d, Trajectory path) {
    DeviceRequest q;
    q.kind = d.none() ? "" : d.kind;
    q.trajectory = std::move(path);
    q.frame = d.frame;
    q.port = d.port;
    q.reply_timeout_us = d.reply_timeout_us;
    q.hand = d.hand;
    return q;
}

std::unique_ptr<Device> make_device(const DeviceRequest& q) {
    const DeviceKindInfo* row = find_device_kind(q.kind);
    if (!row) throw DeviceError("device kind = '" + q.kind + "': expected one of " + quoted_list(device_kinds()));
    try {
        return row->make(q);
    } catch (const std::invalid_argument& e) {
        throw DeviceError("device '" + q.kind + "': " + e.what());
    }
}

}  // namespace oph::haptics
