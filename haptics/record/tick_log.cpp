#include "haptics/record/tick_log.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "engine/fnv1a.hpp"

namespace oph::haptics {
namespace {

using Json = nlohmann::json;

int column_of(std::string_view name) {
    for (std::size_t k = 0; k < kTickLogColumns.size(); ++k)
        if (name == kTickLogColumns[k]) return static_cast<int>(k);
    return -1;
}

/// The kind for a coupling key, or throws naming the sidecar.
CouplingDesc::Kind kind_of(const std::string& key, const std::string& path) {
    for (auto k : {CouplingDesc::Kind::None, CouplingDesc::Kind::ForceBased, CouplingDesc::Kind::HapticConstraint,
                   CouplingDesc::Kind::Xpbd})
        if (key == to_string(k)) return k;
    throw std::runtime_error(path + ": oph.coupling.kind = '" + key + "': not a coupling (none, force, constraint, xpbd)");
}

std::string read_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error("cannot read '" + path + "': " + std::strerror(errno));
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// One CSV field as a double: strtod's grammar (nan, inf, -inf included), all of it.
bool parse_double(std::string_view field, double& out) {
    if (field.empty() || field.size() > 64) return false;
    char buf[65];
    field.copy(buf, field.size());
    buf[field.size()] = '\0';
    char* end = nullptr;
    out = std::strtod(buf, &end);
    return end == buf + field.size();
}

}  // namespace

std::size_t format_tick_row(const TickRecord& r, std::uint64_t index, std::uint64_t dropped_before,
                            std::array<char, kMaxTickRowBytes>& out) {
    const Quat& q = r.device_orientation;
    const Quat& p = r.proxy_orientation;
    const int n = std::snprintf(
        out.data(), out.size(),
        "%.17g,%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,"
        "%d,%.17g,%.17g,%.17g,%.17g,%.17g,%d,%d,%.17g,%.17g,%.17g,%llu,%llu,"
        "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%d\n",
        r.time_s, r.reading_valid ? 1 : 0, r.reading_m.x(), r.reading_m.y(), r.reading_m.z(), r.device_m.x(),
        r.device_m.y(), r.device_m.z(), q.w(), q.x(), q.y(), q.z(), r.proxy_m.x(), r.proxy_m.y(), r.proxy_m.z(),
        r.force_N.x(), r.force_N.y(), r.force_N.z(), r.contact ? 1 : 0, r.penetration_m, r.particle_m.x(),
        r.particle_m.y(), r.particle_m.z(), r.force_gain, r.reading_rejected ? 1 : 0, r.reading_nonfinite ? 1 : 0,
        r.passivity_energy_J, r.passivity_damping_Ns_per_m, r.compute_us, static_cast<unsigned long long>(index),
        static_cast<unsigned long long>(dropped_before), r.torque_Nm.x(), r.torque_Nm.y(), r.torque_Nm.z(), p.w(), p.x(),
        p.y(), p.z(), r.tool_contacts);
    // 39 fields of at most 24 characters fit the buffer; clamp anyway, keeping the newline
    if (n < 0) return 0;
    if (static_cast<std::size_t>(n) >= out.size()) {
        out[out.size() - 2] = '\n';
        return out.size() - 1;
    }
    return static_cast<std::size_t>(n);
}

std::string tick_log_header() {
    std::string h;
    for (std::size_t k = 0; k < kTickLogColumns.size(); ++k) {
        if (k) h += ',';
        h += kTickLogColumns[k];
    }
    return h + "\n";
}

std::string tick_log_sidecar_path(const std::string& csv_path) {
    const std::string ext = ".csv";
    if (csv_path.size() > ext.size() && csv_path.compare(csv_path.size() - ext.size(), ext.size(), ext) == 0)
        return csv_path.substr(0, csv_path.size() - ext.size()) + ".json";
    return csv_path + ".json";
}

namespace {
Json solvers_json(const std::vector<SolverSettings>& solvers) {
    Json out = Json::array();
    for (const SolverSettings& v : solvers)
        out.push_back({{"dt_s", v.dt_s},
                       {"iterations", v.iterations},
                       {"substeps", v.substeps},
                       {"stiffness", v.stiffness},
                       {"rotation_iterations", v.rotation_iterations}});
    return out;
}
}  // namespace

std::string tick_log_sidecar_json(const TickLogMeta& m) {
    Json columns = Json::array();
    for (const char* c : kTickLogColumns) columns.push_back(c);
    const CouplingDesc& c = m.coupling;
    Json j;
    j["SamplingFrequency"] = m.rate_hz;
    j["StartTime"] = 0.0;
    j["Columns"] = columns;
    j["oph"] = {
        {"format", "oph-tick-log"},
        {"version", 1},
        {"scene", m.scene},
        {"scene_hash", m.scene_hash},
        {"device", m.device},
        {"device_max_force_N", m.device_max_force_N},
        {"mode", m.mode},
        {"haptic_rate_hz", m.haptic_rate_hz},
        {"rate_hz", m.rate_hz},
        {"max_device_speed_mps", m.max_device_speed_mps},
        {"passivity", m.passivity},
        {"passivity_max_damping_Ns_per_m", m.passivity_max_damping_Ns_per_m},
        {"physics_guard", m.physics_guard},
        {"first_reading_m", {m.first_reading_m.x(), m.first_reading_m.y(), m.first_reading_m.z()}},
        {"first_orientation_wxyz",
         {m.first_orientation.w(), m.first_orientation.x(), m.first_orientation.y(), m.first_orientation.z()}},
        {"rows", m.rows},
        {"dropped_ticks", m.dropped_ticks},
        {"solvers", solvers_json(m.solvers)},
        {"coupling",
         {{"kind", to_string(c.kind)},
          {"k_f_N_per_m", c.k_f_N_per_m},
          {"b_f_Ns_per_m", c.b_f_Ns_per_m},
          {"k_c", c.k_c},
          {"proxy_radius_m", c.proxy_radius_m},
          {"force_shading", c.force_shading},
          {"friction_static", c.friction_static},
          {"friction_dynamic", c.friction_dynamic},
          {"max_force_N", c.max_force_N}}},
    };
    return j.dump(2) + "\n";
}

TickLogMeta parse_tick_log_sidecar(std::string_view text, const std::string& path) {
    Json j;
    try {
        j = Json::parse(text);
    } catch (const Json::parse_error& e) {
        throw std::runtime_error(path + ": not JSON: " + e.what());
    }
    auto field = [&](const Json& obj, const char* prefix, const char* key) -> const Json& {
        if (!obj.is_object() || !obj.contains(key))
            throw std::runtime_error(path + ": " + prefix + key + " is missing");
        return obj.at(key);
    };
    auto number = [&](const Json& obj, const char* prefix, const char* key) {
        const Json& v = field(obj, prefix, key);
        if (!v.is_number() || !std::isfinite(v.get<double>()))
            throw std::runtime_error(path + ": " + prefix + key + " = " + v.dump() + ": expected a finite number");
        return v.get<double>();
    };
    auto boolean = [&](const Json& obj, const char* prefix, const char* key) {
        const Json& v = field(obj, prefix, key);
        if (!v.is_boolean()) throw std::runtime_error(path + ": " + prefix + key + " = " + v.dump() + ": expected true or false");
        return v.get<bool>();
    };
    auto string = [&](const Json& obj, const char* prefix, const char* key) {
        const Json& v = field(obj, prefix, key);
        if (!v.is_string()) throw std::runtime_error(path + ": " + prefix + key + " = " + v.dump() + ": expected a string");
        return v.get<std::string>();
    };
    auto count = [&](const Json& obj, const char* prefix, const char* key) {
        const Json& v = field(obj, prefix, key);
        if (!v.is_number_unsigned())
            throw std::runtime_error(path + ": " + prefix + key + " = " + v.dump() + ": expected a count");
        return v.get<std::uint64_t>();
    };
    const Json& o = field(j, "", "oph");
    if (string(o, "oph.", "format") != "oph-tick-log")
        throw std::runtime_error(path + ": oph.format is not 'oph-tick-log'");
    TickLogMeta m;
    m.scene = string(o, "oph.", "scene");
    m.scene_hash = count(o, "oph.", "scene_hash");
    m.device = string(o, "oph.", "device");
    m.device_max_force_N = number(o, "oph.", "device_max_force_N");
    if (!(m.device_max_force_N > 0))
        throw std::runtime_error(path + ": oph.device_max_force_N = " + std::to_string(m.device_max_force_N) +
                                 ": expected a positive force");
    m.mode = string(o, "oph.", "mode");
    if (m.mode != "lockstep" && m.mode != "realtime")
        throw std::runtime_error(path + ": oph.mode = '" + m.mode + "': expected lockstep or realtime");
    m.haptic_rate_hz = number(o, "oph.", "haptic_rate_hz");
    m.rate_hz = number(o, "oph.", "rate_hz");
    if (!(m.haptic_rate_hz > 0) || !(m.rate_hz > 0) || m.rate_hz > m.haptic_rate_hz)
        throw std::runtime_error(path + ": oph.rate_hz = " + std::to_string(m.rate_hz) + ", oph.haptic_rate_hz = " +
                                 std::to_string(m.haptic_rate_hz) + ": expected 0 < rate_hz <= haptic_rate_hz");
    m.max_device_speed_mps = number(o, "oph.", "max_device_speed_mps");
    m.passivity = boolean(o, "oph.", "passivity");
    m.passivity_max_damping_Ns_per_m = number(o, "oph.", "passivity_max_damping_Ns_per_m");
    m.physics_guard = boolean(o, "oph.", "physics_guard");
    auto numbers = [&](const char* key, std::size_t n) {
        const Json& v = field(o, "oph.", key);
        std::vector<double> out;
        if (v.is_array() && v.size() == n)
            for (const Json& x : v)
                if (x.is_number() && std::isfinite(x.get<double>())) out.push_back(x.get<double>());
        if (out.size() != n)
            throw std::runtime_error(path + ": oph." + key + " = " + v.dump() + ": expected " + std::to_string(n) +
                                     " finite numbers");
        return out;
    };
    const std::vector<double> p = numbers("first_reading_m", 3), q = numbers("first_orientation_wxyz", 4);
    m.first_reading_m = Vec3(p[0], p[1], p[2]);
    m.first_orientation = Quat(q[0], q[1], q[2], q[3]);
    m.rows = count(o, "oph.", "rows");
    m.dropped_ticks = count(o, "oph.", "dropped_ticks");
    if (o.contains("solvers")) {  // optional: older logs replay with their scene's own solvers
        const Json& list = o.at("solvers");
        if (!list.is_array()) throw std::runtime_error(path + ": oph.solvers = " + list.dump() + ": expected an array");
        for (std::size_t k = 0; k < list.size(); ++k) {
            const std::string prefix = "oph.solvers[" + std::to_string(k) + "].";
            const Json& e = list[k];
            SolverSettings v;
            v.dt_s = number(e, prefix.c_str(), "dt_s");
            v.iterations = static_cast<int>(count(e, prefix.c_str(), "iterations"));
            v.substeps = static_cast<int>(count(e, prefix.c_str(), "substeps"));
            v.stiffness = number(e, prefix.c_str(), "stiffness");
            v.rotation_iterations = static_cast<int>(count(e, prefix.c_str(), "rotation_iterations"));
            if (!(v.dt_s > 0.0) || v.iterations < 1 || v.substeps < 1 || v.rotation_iterations < 1 ||
                !(v.stiffness >= 0.0 && v.stiffness <= 1.0))
                throw std::runtime_error(path + ": " + prefix + " = " + e.dump() +
                                         ": expected dt_s > 0, counts >= 1 and stiffness in [0, 1]");
            m.solvers.push_back(v);
        }
    }
    const Json& c = field(o, "oph.", "coupling");
    m.coupling.kind = kind_of(string(c, "oph.coupling.", "kind"), path);
    m.coupling.k_f_N_per_m = number(c, "oph.coupling.", "k_f_N_per_m");
    m.coupling.b_f_Ns_per_m = number(c, "oph.coupling.", "b_f_Ns_per_m");
    m.coupling.k_c = number(c, "oph.coupling.", "k_c");
    m.coupling.proxy_radius_m = number(c, "oph.coupling.", "proxy_radius_m");
    m.coupling.force_shading = boolean(c, "oph.coupling.", "force_shading");
    m.coupling.friction_static = number(c, "oph.coupling.", "friction_static");
    m.coupling.friction_dynamic = number(c, "oph.coupling.", "friction_dynamic");
    m.coupling.max_force_N = number(c, "oph.coupling.", "max_force_N");
    return m;
}

SessionSettings session_settings_of(const TickLogMeta& m) {
    SessionSettings s;
    s.coupling = m.coupling;
    s.haptic_rate_hz = m.haptic_rate_hz;
    s.max_device_speed_mps = m.max_device_speed_mps;
    s.passivity.enabled = m.passivity;
    s.passivity.max_damping_Ns_per_m = m.passivity_max_damping_Ns_per_m;
    s.physics_guard = m.physics_guard;
    return s;
}

TickLogMeta tick_log_meta_of(const SessionSettings& s, const DeviceSample& first, const DeviceCapabilities& device) {
    TickLogMeta m;
    m.device = device.name;
    m.device_max_force_N = device.max_force_N;
    m.first_reading_m = first.position_m;
    m.first_orientation = first.orientation;
    m.coupling = s.coupling;
    m.haptic_rate_hz = s.haptic_rate_hz;
    m.rate_hz = s.haptic_rate_hz;
    m.max_device_speed_mps = s.max_device_speed_mps;
    m.passivity = s.passivity.enabled;
    m.passivity_max_damping_Ns_per_m = s.passivity.max_damping_Ns_per_m;
    m.physics_guard = s.physics_guard;
    return m;
}

void record_solvers(TickLogMeta& meta, const World& world) {
    meta.solvers.clear();
    for (const WorldObject& o : world.objects) meta.solvers.push_back(o.model.solver);
}

void apply_solvers(const TickLogMeta& meta, World& world, const std::string& path) {
    if (meta.solvers.empty()) return;
    if (meta.solvers.size() != world.objects.size())
        throw std::runtime_error(path + ": oph.solvers holds " + std::to_string(meta.solvers.size()) +
                                 " objects, the scene has " + std::to_string(world.objects.size()) +
                                 ": the log is of another scene");
    for (std::size_t k = 0; k < meta.solvers.size(); ++k) world.objects[k].model.solver = meta.solvers[k];
}

std::uint64_t file_hash(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return 0;
    std::uint64_t h = kFnv1aOffsetBasis;
    char buf[4096];
    while (in.read(buf, sizeof buf) || in.gcount() > 0) {
        h = fnv1a64(std::string_view(buf, static_cast<std::size_t>(in.gcount())), h);
        if (!in) break;
    }
    return h;
}

std::vector<TickRecord> parse_tick_log_csv(std::string_view text, const std::string& path,
                                           std::vector<std::uint64_t>* tick_index) {
    std::vector<TickRecord> rows;
    std::size_t pos = 0;
    int line = 0;
    auto next_line = [&](std::string_view& out) {
        if (pos >= text.size()) return false;
        const std::size_t end = std::min(text.find('\n', pos), text.size());
        out = text.substr(pos, end - pos);
        if (!out.empty() && out.back() == '\r') out.remove_suffix(1);
        pos = end + 1;
        ++line;
        return true;
    };
    std::string_view header;
    if (!next_line(header)) throw std::runtime_error(path + ": empty (no header row)");
    // where each known column is in this file's rows
    std::array<int, kTickLogColumns.size()> at;
    at.fill(-1);
    int fields_per_row = 0;
    for (std::size_t start = 0;;) {
        const std::size_t comma = std::min(header.find(',', start), header.size());
        const int k = column_of(header.substr(start, comma - start));
        if (k >= 0) at[static_cast<std::size_t>(k)] = fields_per_row;
        ++fields_per_row;
        if (comma >= header.size()) break;
        start = comma + 1;
    }
    for (const char* needed : {"time_s", "reading_valid", "reading_x_m", "reading_y_m", "reading_z_m", "device_qw",
                               "device_qx", "device_qy", "device_qz", "force_x_N", "force_y_N", "force_z_N"})
        if (at[static_cast<std::size_t>(column_of(needed))] < 0)
            throw std::runtime_error(path + ":1: column '" + needed + "' is missing from the header");
    std::vector<double> v(kTickLogColumns.size(), 0.0);
    std::vector<std::string_view> fields;
    fields.reserve(static_cast<std::size_t>(fields_per_row));
    std::string_view row;
    while (next_line(row)) {
        if (row.empty()) continue;
        fields.clear();
        for (std::size_t start = 0;;) {
            const std::size_t comma = std::min(row.find(',', start), row.size());
            fields.push_back(row.substr(start, comma - start));
            if (comma >= row.size()) break;
            start = comma + 1;
        }
        if (static_cast<int>(fields.size()) != fields_per_row)
            throw std::runtime_error(path + ":" + std::to_string(line) + ": " + std::to_string(fields.size()) +
                                     " fields, the header has " + std::to_string(fields_per_row));
        for (std::size_t k = 0; k < kTickLogColumns.size(); ++k) {
            v[k] = 0.0;
            if (at[k] < 0) continue;
            const std::string_view f = fields[static_cast<std::size_t>(at[k])];
            if (!parse_double(f, v[k]))
                throw std::runtime_error(path + ":" + std::to_string(line) + ": column '" + kTickLogColumns[k] +
                                         "': '" + std::string(f.substr(0, 40)) + "' is not a number");
        }
        auto col = [&](const char* name) { return v[static_cast<std::size_t>(column_of(name))]; };
        auto vec = [&](const char* x, const char* y, const char* z) { return Vec3(col(x), col(y), col(z)); };
        TickRecord r;
        r.time_s = col("time_s");
        if (!std::isfinite(r.time_s))
            throw std::runtime_error(path + ":" + std::to_string(line) + ": column 'time_s' is not finite");
        r.reading_valid = col("reading_valid") != 0.0;
        r.reading_m = vec("reading_x_m", "reading_y_m", "reading_z_m");
        r.device_m = vec("device_x_m", "device_y_m", "device_z_m");
        r.device_orientation = Quat(col("device_qw"), col("device_qx"), col("device_qy"), col("device_qz"));
        r.proxy_m = vec("proxy_x_m", "proxy_y_m", "proxy_z_m");
        r.force_N = vec("force_x_N", "force_y_N", "force_z_N");
        r.contact = col("contact") != 0.0;
        r.penetration_m = col("penetration_m");
        r.particle_m = vec("particle_x_m", "particle_y_m", "particle_z_m");
        r.force_gain = col("force_gain");
        r.reading_rejected = col("reading_rejected") != 0.0;
        r.reading_nonfinite = col("reading_nonfinite") != 0.0;
        r.passivity_energy_J = col("passivity_energy_J");
        r.passivity_damping_Ns_per_m = col("passivity_damping_Ns_per_m");
        r.compute_us = col("compute_us");
        r.torque_Nm = vec("torque_x_Nm", "torque_y_Nm", "torque_z_Nm");
        if (at[static_cast<std::size_t>(column_of("proxy_qw"))] >= 0)  // a 3-DOF log has none: the identity
            r.proxy_orientation = Quat(col("proxy_qw"), col("proxy_qx"), col("proxy_qy"), col("proxy_qz"));
        const double contacts = col("tool_contacts");  // a count: NaN or out of range reads as 0
        r.tool_contacts = contacts >= 0.0 && contacts <= 1e6 ? static_cast<int>(contacts) : 0;
        if (!rows.empty() && !(r.time_s > rows.back().time_s))
            throw std::runtime_error(path + ":" + std::to_string(line) + ": time_s " + std::to_string(r.time_s) +
                                     " does not follow the previous row's " + std::to_string(rows.back().time_s));
        rows.push_back(r);
        if (tick_index) tick_index->push_back(static_cast<std::uint64_t>(std::max(0.0, col("tick_index"))));
    }
    return rows;
}

TickLog read_tick_log(const std::string& csv_path) {
    TickLog log;
    const std::string sidecar = tick_log_sidecar_path(csv_path);
    log.meta = parse_tick_log_sidecar(read_file(sidecar), sidecar);
    log.ticks = parse_tick_log_csv(read_file(csv_path), csv_path, &log.tick_index);
    return log;
}

}  // namespace oph::haptics
