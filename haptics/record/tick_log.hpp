// The 1 kHz tick log: one CSV row per recorded haptic tick and a JSON sidecar that says what
// ran (BIDS' continuous-recording sidecar fields, SamplingFrequency, StartTime and Columns,
// plus an "oph" object with the scene, the coupling and the session settings), so that a log
// can be read back, analysed and replayed (haptics/record/replay_device.hpp).
//
// The CSV has a header row of column names with units (kTickLogColumns); numbers are written
// with 17 significant digits, so every double reads back exactly; a non-finite reading is
// written as nan, inf or -inf; flags as 0 or 1.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "haptics/coupling/coupling.hpp"
#include "haptics/session/session.hpp"

namespace oph::haptics {

/// The columns of a tick log, in order.
/// The last eight are a 6-DOF tool's (docs/tools.md): the torque rendered, the proxy's
/// orientation and the contacts carrying a push; a log without them reads as zero torque, the
/// identity and no contacts.
inline constexpr std::array<const char*, 39> kTickLogColumns = {
    "time_s",           "reading_valid",     "reading_x_m",       "reading_y_m",
    "reading_z_m",      "device_x_m",        "device_y_m",        "device_z_m",
    "device_qw",        "device_qx",         "device_qy",         "device_qz",
    "proxy_x_m",        "proxy_y_m",         "proxy_z_m",         "force_x_N",
    "force_y_N",        "force_z_N",         "contact",           "penetration_m",
    "particle_x_m",     "particle_y_m",      "particle_z_m",      "force_gain",
    "reading_rejected", "reading_nonfinite", "passivity_energy_J", "passivity_damping_Ns_per_m",
    "compute_us",       "tick_index",        "dropped_before",    "torque_x_Nm",
    "torque_y_Nm",      "torque_z_Nm",       "proxy_qw",          "proxy_qx",
    "proxy_qy",         "proxy_qz",          "tool_contacts",
};

/// Longest row format_tick_row writes (bytes, with the newline).
inline constexpr std::size_t kMaxTickRowBytes = 1024;

/// Writes one row for `r` (tick `index`, `dropped_before` ticks lost to a full ring before
/// it) into `out`, newline-terminated; returns its length. Allocation-free.
std::size_t format_tick_row(const TickRecord& r, std::uint64_t index, std::uint64_t dropped_before,
                            std::array<char, kMaxTickRowBytes>& out);

/// The header row (column names joined by commas, newline-terminated).
std::string tick_log_header();

/// What ran, for the sidecar.
struct TickLogMeta {
    std::string scene;              ///< the scene file (absolute), as find_haptic_scene takes it
    std::uint64_t scene_hash = 0;   ///< FNV-1a 64 of the scene file's bytes when recorded (0: unknown)
    std::string device;             ///< the device kind ("trajectory", "hand", ...)
    double device_max_force_N = 20.0;  ///< the device's force limit (the tick clamps to it)
    std::string mode = "lockstep";  ///< "lockstep" (deterministic) or "realtime"
    CouplingDesc coupling;
    double haptic_rate_hz = 1000.0;
    double rate_hz = 1000.0;        ///< rows per second: the haptic rate, or a decimation of it
    double max_device_speed_mps = 10.0;
    bool passivity = true;
    double passivity_max_damping_Ns_per_m = 50.0;
    bool physics_guard = true;
    /// The reading the session started from (before its first tick): a replay starts there.
    Vec3 first_reading_m = Vec3::Zero();
    Quat first_orientation = Quat::Identity();
    /// Each object's solver as it ran (stiffness, n_s, substeps, dt), in the scene's object
    /// order: a run may differ from its scene file (a trial's setting, a panel change), and a
    /// replay must step what ran. Empty in logs written before it was recorded: the scene's own.
    std::vector<SolverSettings> solvers;
    std::uint64_t rows = 0;           ///< filled when the log is closed
    std::uint64_t dropped_ticks = 0;  ///< ticks the ring refused (full), filled when closed
};

/// The sidecar's JSON text for `meta`.
std::string tick_log_sidecar_json(const TickLogMeta& meta);
/// Parses a sidecar; std::runtime_error naming `path`, the field and the value.
TickLogMeta parse_tick_log_sidecar(std::string_view text, const std::string& path);

/// Where the sidecar of `csv_path` lies: the same path with .json for a trailing .csv, else
/// with .json appended.
std::string tick_log_sidecar_path(const std::string& csv_path);

/// The session settings a log's meta describes.
SessionSettings session_settings_of(const TickLogMeta& meta);
/// The meta for a session's settings and the reading it started from (rows and drops 0).
TickLogMeta tick_log_meta_of(const SessionSettings& settings, const DeviceSample& first_reading,
                             const DeviceCapabilities& device);

/// `world`'s solvers into meta.solvers.
void record_solvers(TickLogMeta& meta, const World& world);
/// meta.solvers onto `world`'s objects (nothing when empty); std::runtime_error naming
/// `path` when the counts differ (the log is of another scene).
void apply_solvers(const TickLogMeta& meta, World& world, const std::string& path);

/// FNV-1a 64 of a file's bytes, 0 when it cannot be read.
std::uint64_t file_hash(const std::string& path);

/// A log read back: its rows as TickRecords (time, reading, device pose, proxy, force,
/// contact, penetration, particle, gain, flags, passivity, compute time) and its meta.
struct TickLog {
    TickLogMeta meta;
    std::vector<TickRecord> ticks;
    std::vector<std::uint64_t> tick_index;  ///< per row
};

/// Parses the CSV text of a log (the sidecar apart). Columns are found by name; the ones a
/// replay needs must be there. std::runtime_error "PATH:LINE: column 'NAME': ..." for a
/// missing column, a short row or a value that is not a number.
std::vector<TickRecord> parse_tick_log_csv(std::string_view text, const std::string& path,
                                           std::vector<std::uint64_t>* tick_index = nullptr);

/// Reads `csv_path` and its sidecar; std::runtime_error naming the file that is missing or
/// wrong.
TickLog read_tick_log(const std::string& csv_path);

}  // namespace oph::haptics
