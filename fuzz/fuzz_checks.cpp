#include "fuzz/fuzz_checks.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <typeinfo>

#include "engine/mesh.hpp"
#include "engine/scenes.hpp"
#include "engine/trajectory.hpp"
#include "haptics/devices/spidar/spidar_frame.hpp"
#include "haptics/devices/spidar/spidar_pose.hpp"
#include "haptics/devices/spidar/uart/spidar_uart.hpp"
#include "haptics/devices/spidar/uart/spidar_uart_reader.hpp"
#include "haptics/devices/trajectory_device.hpp"
#include "haptics/scene/haptic_scene.hpp"

namespace oph::fuzz {
namespace {

namespace uart = haptics::uart;

std::string_view text_of(Bytes b) { return {reinterpret_cast<const char*>(b.data()), b.size()}; }

bool finite(double x) { return std::isfinite(x); }
bool finite(const Vec3& v) { return v.allFinite(); }

std::string str(double x) {
    std::ostringstream o;
    o.precision(17);
    o << x;
    return o.str();
}

/// "" when the error names the input, else the finding.
std::string names_input(const std::exception& e, const std::string& name, const char* type) {
    const std::string what = e.what();
    if (what.find(name) == std::string::npos) return std::string(type) + " does not name '" + name + "': " + what;
    return "";
}

/// A unit normal, or the documented (0, 1, 0) of a vertex with only zero-area triangles.
bool unit(const Vec3& n) { return n.allFinite() && std::abs(n.norm() - 1.0) < 1e-9; }

std::string surface_problem(const TriMesh& m, const std::string& what) {
    if (const std::string p = mesh_problem(m); !p.empty()) return what + ": " + p;
    if (m.normals.size() != m.positions.size())
        return what + ": " + std::to_string(m.normals.size()) + " normals for " + std::to_string(m.positions.size()) +
               " vertices";
    for (std::size_t i = 0; i < m.normals.size(); ++i)
        if (!unit(m.normals[i])) return what + ": normal " + std::to_string(i) + " is not a unit vector";
    return "";
}

// ---- scene ------------------------------------------------------------------------------

std::string object_problem(const ObjectDesc& o, int index) {
    const std::string what = "object[" + std::to_string(index) + "]";
    if (std::string p = surface_problem(o.surface, what + ".surface"); !p.empty()) return p;
    if (!(finite(o.mass_kg) && o.mass_kg > 0.0 && o.mass_kg <= 1e6)) return what + ".mass_kg = " + str(o.mass_kg);
    if (const std::string p = solver_problem(o.solver); !p.empty()) return what + ".solver: " + p;
    const PlacementSettings& pl = o.placement;
    if (pl.particles < 1 || pl.particles > kMaxParticles) return what + ".particles = " + std::to_string(pl.particles);
    if (pl.group_size < 1 || pl.group_size > 64) return what + ".group_size = " + std::to_string(pl.group_size);
    if (pl.skin_influences < 1 || pl.skin_influences > 16)
        return what + ".skin_influences = " + std::to_string(pl.skin_influences);
    if (pl.interior_cells < 0 || pl.interior_cells > 200)
        return what + ".interior_cells = " + std::to_string(pl.interior_cells);
    if (pl.interior_cells == 0 && pl.particles > static_cast<int>(o.surface.positions.size()))
        return what + ": more particles than vertices and no interior cells";
    for (const FixedRegion& r : o.fixed_regions)
        if (!unit(r.normal) || !finite(r.offset_m)) return what + ": a fixed region is not finite";
    for (const FixedBall& b : o.fixed_balls)
        if (!finite(b.center_m) || !(finite(b.radius_m) && b.radius_m > 0.0)) return what + ": an anchor is not finite";
    const Effects& e = o.effects;
    for (const auto& a : e.accelerations)
        if (!finite(a.acceleration_mps2)) return what + ": gravity is not finite";
    for (const auto& d : e.dampings)
        if (!(finite(d.rate_per_s) && d.rate_per_s >= 0.0)) return what + ": damping rate = " + str(d.rate_per_s);
    for (const auto& p : e.planes)
        if (!unit(p.normal) || !finite(p.offset_m) || !(finite(p.friction) && p.friction >= 0.0))
            return what + ": a plane is not finite or its normal not a unit vector";
    for (const auto& s : e.spheres)
        if (!finite(s.center_m) || !(finite(s.radius_m) && s.radius_m > 0.0) || !(finite(s.friction) && s.friction >= 0.0))
            return what + ": a sphere is not finite";
    return "";
}

std::string haptic_scene_problem(const haptics::HapticScene& s) {
    if (s.objects.empty()) return "a scene without objects was returned";
    for (std::size_t i = 0; i < s.objects.size(); ++i)
        if (std::string p = object_problem(s.objects[i], static_cast<int>(i)); !p.empty()) return p;
    if (!s.document) return "the scene does not hold its document";
    const SleepDesc& sl = s.sleep;
    if (!(finite(sl.speed_threshold_per_s) && sl.speed_threshold_per_s > 0.0) || !(finite(sl.time_s) && sl.time_s > 0.0))
        return "sleep settings out of range";
    const CouplingDesc& c = s.coupling;
    const double numbers[] = {c.k_f_N_per_m,    c.b_f_Ns_per_m,     c.k_c,        c.proxy_radius_m,
                              c.friction_static, c.friction_dynamic, c.max_force_N};
    for (double x : numbers)
        if (!finite(x) || x < 0.0) return "coupling: a value is not finite and >= 0: " + str(x);
    if (!(c.k_f_N_per_m > 0.0 && c.proxy_radius_m > 0.0 && c.max_force_N > 0.0 && c.k_c <= 1.0 &&
          c.friction_dynamic <= c.friction_static))
        return "coupling: a value is out of range";
    if (c.kind != CouplingDesc::Kind::None && s.device.none()) return "a coupling without a device was accepted";
    const haptics::DeviceDesc& d = s.device;
    if (!(finite(d.haptic_rate_hz) && d.haptic_rate_hz >= 100.0 && d.haptic_rate_hz <= 20000.0))
        return "device.haptic_rate_hz = " + str(d.haptic_rate_hz);
    if (!d.none() && !haptics::find_device_kind(d.kind)) return "device.kind = '" + d.kind + "' is not a device kind";
    if (d.reply_timeout_us < 0 || d.reply_timeout_us > 100000)
        return "device.reply_timeout_us = " + std::to_string(d.reply_timeout_us);
    if (!(finite(s.record.rate_hz) && s.record.rate_hz >= 1.0 && s.record.rate_hz <= 20000.0))
        return "record.rate_hz = " + str(s.record.rate_hz);
    return "";
}

// ---- mesh -------------------------------------------------------------------------------

/// The format the bytes say they are: PLY and OFF files begin with their magic word.
std::string mesh_format(Bytes b) {
    const std::string_view t = text_of(b).substr(0, 64);
    if (t.starts_with("ply")) return "ply";
    const std::size_t i = t.find_first_not_of(" \t\r\n");
    if (i != std::string_view::npos) {
        const std::string_view word = t.substr(i, t.find_first_of(" \t\r\n", i) - i);
        if (word.ends_with("OFF")) return "off";
    }
    return "obj";
}

std::string mesh_result_problem(const TriMesh& m, const MeshLoadStats& st) {
    if (std::string p = surface_problem(m, "mesh"); !p.empty()) return p;
    std::vector<bool> used(m.positions.size(), false);
    for (const auto& tri : m.triangles)
        for (int k : tri) used[static_cast<std::size_t>(k)] = true;  // in range: mesh_problem checked
    if (std::find(used.begin(), used.end(), false) != used.end()) return "a vertex no triangle uses was kept";
    if (st.welded_vertices != static_cast<int>(m.positions.size()))
        return "stats.welded_vertices = " + std::to_string(st.welded_vertices) + " for " +
               std::to_string(m.positions.size()) + " vertices";
    if (st.raw_triangles - st.collapsed_triangles != static_cast<int>(m.triangles.size()))
        return "stats: " + std::to_string(st.raw_triangles) + " raw - " + std::to_string(st.collapsed_triangles) +
               " collapsed triangles != " + std::to_string(m.triangles.size());
    if (st.welded_vertices + st.unreferenced_vertices > st.raw_vertices || st.source_meshes < 1)
        return "stats: the vertex counts do not add up";
    return "";
}

// ---- trajectory -------------------------------------------------------------------------

std::string trajectory_result_problem(const Trajectory& t) {
    if (t.time_s.size() < 2) return "a trajectory of " + std::to_string(t.time_s.size()) + " rows was returned";
    if (const std::string p = haptics::validate_trajectory(t); !p.empty()) return "returned a trajectory that " + p;
    if (!(finite(t.duration_s()) && t.duration_s() > 0.0)) return "duration_s() = " + str(t.duration_s());
    haptics::TrajectoryDevice device(t, haptics::virtual_capabilities("fuzz"));
    const double t0 = t.time_s.front(), t1 = t.time_s.back();
    auto probe = [&](double at) -> std::string {
        const Vec3 p = t.sample(at);
        if (!finite(p)) return "sample(" + str(at) + ") is not finite";
        const haptics::DeviceSample s = device.read(at);
        if (!finite(s.position_m) || !finite(s.velocity_mps))
            return "TrajectoryDevice::read(" + str(at) + ") is not finite";
        return "";
    };
    for (int k = 0; k <= 16; ++k)
        if (std::string p = probe(t0 + (t1 - t0) * k / 16.0); !p.empty()) return p;
    for (std::size_t i = 0; i + 1 < t.time_s.size() && i < 64; ++i) {
        if (std::string p = probe(t.time_s[i]); !p.empty()) return p;
        if (std::string p = probe(0.5 * (t.time_s[i] + t.time_s[i + 1])); !p.empty()) return p;
    }
    return "";
}

// ---- SPIDAR frame -----------------------------------------------------------------------

std::string frame_result_problem(const haptics::SpidarFrame& f) {
    if (const std::string p = haptics::validate(f); !p.empty()) return "returned a frame validate() refuses: " + p;
    if (!(f.tension_min_N >= 0.0 && f.tension_max_N > f.tension_min_N && finite(f.tension_max_N)))
        return "tension range out of order";
    for (int i = 0; i < haptics::kSpidarMotors; ++i)
        if (!(finite(f.max_volts(i)) && f.max_volts(i) > 0.0)) return "max_volts(" + std::to_string(i) + ") = " + str(f.max_volts(i));
    const haptics::SpidarLengths l = haptics::string_lengths(f, haptics::SpidarPose{});
    for (int i = 0; i < haptics::kSpidarMotors; ++i)
        if (!(finite(l[static_cast<std::size_t>(i)]) && l[static_cast<std::size_t>(i)] > 0.0))
            return "string " + std::to_string(i) + " has length " + str(l[static_cast<std::size_t>(i)]) + " at the centre";
    haptics::StructureMatrix w;
    haptics::structure_matrix(f, haptics::SpidarPose{}, w);
    if (!w.allFinite()) return "the structure matrix at the centre is not finite";
    if (!(finite(haptics::grip_radius_m(f)) && haptics::grip_radius_m(f) > 0.0)) return "grip radius not finite";
    haptics::SpidarPose pose;
    pose.position_m = Vec3(1e-3, -1e-3, 5e-4);
    const haptics::PoseSolveResult r = haptics::solve_pose(f, l, pose);
    if (!finite(pose.position_m) || !pose.orientation.coeffs().allFinite() || !finite(r.residual_rms_m))
        return "the pose solve near the centre returned a non-finite pose";
    return "";
}

// ---- UART replies -----------------------------------------------------------------------

class Input {
public:
    explicit Input(Bytes b) : b_(b) {}
    bool empty() const { return b_.empty(); }
    std::uint8_t byte() {
        if (b_.empty()) return 0;
        const std::uint8_t v = b_.front();
        b_ = b_.subspan(1);
        return v;
    }
    Bytes take(std::size_t n) {
        n = std::min(n, b_.size());
        const Bytes out = b_.first(n);
        b_ = b_.subspan(n);
        return out;
    }

private:
    Bytes b_;
};

std::int32_t wrapped_diff(std::int32_t after, std::int32_t before) {
    return static_cast<std::int32_t>(static_cast<std::uint32_t>(after) - static_cast<std::uint32_t>(before));
}

std::string board_info_problem(Bytes bytes) {
    for (int id = 0; id < uart::kMaxBoards; ++id) {
        const std::uint8_t* r = haptics::find_board_info_reply(bytes, id);
        if (!r) continue;
        if (r < bytes.data() || r + uart::kBoardInfoReplyLength > bytes.data() + bytes.size())
            return "find_board_info_reply points outside the bytes";
        if (*r != uart::header(uart::kBoardInfo, id)) return "find_board_info_reply found another header";
        const auto info = haptics::decode_board_info(
            std::span<const std::uint8_t, uart::kBoardInfoReplyLength>(r, uart::kBoardInfoReplyLength));
        if (!info) continue;
        const int channels = info->n_motor + info->n_current + info->n_force;
        if (info->id != id || info->model <= 0 || channels <= 0 || channels >= 100 ||
            info->known != uart::find_model(info->model))
            return "decode_board_info accepted an implausible board: " + info->summary();
        if (info->summary().empty()) return "an empty board summary";
    }
    return "";
}

std::string uart_problem(Bytes input) {
    Input in(input);
    if (std::string p = board_info_problem(input); !p.empty()) return p;
    const std::uint8_t mask = in.byte();
    constexpr int kSteps[] = {1, 2, 16, 100, 512, 1024, 8192, 32768};
    const int step = kSteps[in.byte() & 7];
    uart::ReplyReader reader(step);
    std::vector<int> ids;
    for (int id = 0; id < uart::kMaxBoards; ++id)
        if ((mask == 0 && id == 0) || (mask & (1u << id))) {
            reader.add_board(id, uart::kB5mMotors);
            ids.push_back(id);
        }
    const int boards = reader.board_count();
    // The reader's plausibility state, as the driver's ticks move it (an upper bound).
    std::vector<bool> rebase(static_cast<std::size_t>(boards), true);
    std::vector<std::uint64_t> ticks(static_cast<std::size_t>(boards), 0);
    std::uint64_t fed = 0;
    auto bound = [&]() {  // the largest move of one count one reply may make now
        std::uint64_t b = 0;
        for (int k = 0; k < boards; ++k)
            b = std::max<std::uint64_t>(b, rebase[static_cast<std::size_t>(k)]
                                               ? 32768u
                                               : std::min<std::uint64_t>(32768u, (ticks[static_cast<std::size_t>(k)] + 1) *
                                                                                     static_cast<std::uint64_t>(step)));
        return b;
    };
    auto counts = [&]() {
        std::vector<std::int32_t> c(static_cast<std::size_t>(reader.channels()));
        for (int i = 0; i < reader.channels(); ++i) c[static_cast<std::size_t>(i)] = reader.count(i);
        return c;
    };
    auto end_tick = [&]() {
        for (int k = 0; k < boards; ++k) {
            if (reader.answered(k)) {
                ticks[static_cast<std::size_t>(k)] = 0;
                rebase[static_cast<std::size_t>(k)] = false;
            } else {
                reader.missed(k);
                ++ticks[static_cast<std::size_t>(k)];
            }
        }
        reader.clear_answered();
        reader.drop_partial();
    };
    while (!in.empty()) {
        const std::uint8_t op = in.byte();
        const std::vector<std::int32_t> before = counts();
        const std::uint64_t replies_before = reader.replies();
        const std::uint64_t limit = bound();
        if (op == 0xFE) {  // the port came back, at the start of a tick as in SpidarUart::exchange:
            reader.discard();  // every board's next reply is taken as it is
            reader.rebase_all();
            reader.clear_answered();
            std::fill(rebase.begin(), rebase.end(), true);
            continue;
        }
        if (op == 0xFF) {  // a well-formed reply of one board, after the partial input is dropped
            const int k = in.byte() % boards;
            reader.drop_partial();
            const int cap = std::min(step, 32767);
            std::array<std::uint8_t, uart::ReplyReader::kReplyLength> packet{};
            packet[0] = uart::header(uart::kCurrent, ids[static_cast<std::size_t>(k)]);
            std::array<std::int32_t, uart::kB5mMotors> delta{};
            for (int m = 0; m < uart::kB5mMotors; ++m) {
                delta[static_cast<std::size_t>(m)] = static_cast<std::int8_t>(in.byte()) * cap / 128;
                const std::int32_t want = static_cast<std::int32_t>(
                    static_cast<std::uint32_t>(reader.count(k * uart::kB5mMotors + m)) +
                    static_cast<std::uint32_t>(delta[static_cast<std::size_t>(m)]));
                uart::put_i16(&packet[static_cast<std::size_t>(uart::kCurrentReplyPosOffset + 2 * m)],
                              static_cast<std::int16_t>(static_cast<std::uint16_t>(static_cast<std::uint32_t>(want) & 0xFFFF)));
            }
            reader.feed(packet);
            fed += packet.size();
            if (reader.replies() != replies_before + 1 || !reader.answered(k) || reader.buffered() != 0)
                return "a well-formed reply of board id " + std::to_string(ids[static_cast<std::size_t>(k)]) +
                       " was not taken (max_count_step " + std::to_string(step) + ")";
            const std::vector<std::int32_t> after = counts();
            for (int c = 0; c < reader.channels(); ++c) {
                const bool mine = c / uart::kB5mMotors == k;
                const std::int32_t want = mine ? delta[static_cast<std::size_t>(c % uart::kB5mMotors)] : 0;
                if (wrapped_diff(after[static_cast<std::size_t>(c)], before[static_cast<std::size_t>(c)]) != want)
                    return "a well-formed reply moved count " + std::to_string(c) + " by " +
                           std::to_string(wrapped_diff(after[static_cast<std::size_t>(c)], before[static_cast<std::size_t>(c)])) +
                           ", not " + std::to_string(want);
            }
            continue;
        }
        const Bytes chunk = in.take(op & 0x7f);
        reader.feed(chunk);
        fed += chunk.size();
        if (reader.buffered() >= uart::ReplyReader::kReplyLength)
            return "the reader kept " + std::to_string(reader.buffered()) + " bytes (a whole reply or more)";
        if (reader.room().empty()) return "the reader has no room";
        const std::uint64_t taken = reader.replies() - replies_before;
        const std::vector<std::int32_t> after = counts();
        for (int c = 0; c < reader.channels(); ++c) {
            const std::int64_t moved = std::abs(std::int64_t{wrapped_diff(after[static_cast<std::size_t>(c)], before[static_cast<std::size_t>(c)])});
            if (static_cast<std::uint64_t>(moved) > taken * limit)
                return "count " + std::to_string(c) + " moved by " + std::to_string(moved) + " in " + std::to_string(taken) +
                       " replies, beyond " + std::to_string(limit) + " each";
        }
        if (op & 0x80) end_tick();
    }
    if (reader.replies() * uart::ReplyReader::kReplyLength > fed) return "more replies taken than bytes could hold";
    if (reader.resyncs() > fed) return "more resyncs than bytes";
    return "";
}

}  // namespace

std::string check_scene(Bytes input) {
    const std::string path = asset_dir() + "/scenes/fuzz-input.toml";
    try {
        return haptic_scene_problem(haptics::load_haptic_scene_text(text_of(input), path));
    } catch (const SceneError& e) {
        return names_input(e, path, "SceneError");
    }
}

std::string check_mesh(Bytes input) {
    const std::string format = mesh_format(input);
    const std::string name = "fuzz-input." + format;
    try {
        MeshLoadStats stats;
        const TriMesh m = load_mesh_from_memory(input, format, name, {}, stats);
        return mesh_result_problem(m, stats);
    } catch (const MeshError& e) {
        return names_input(e, name, "MeshError");
    }
}

std::string check_trajectory(Bytes input) {
    const std::string path = "fuzz-input.csv";
    try {
        return trajectory_result_problem(parse_trajectory_csv(text_of(input), path));
    } catch (const std::runtime_error& e) {
        return names_input(e, path, "std::runtime_error");
    }
}

std::string check_spidar_frame(Bytes input) {
    const std::string path = "fuzz-input-frame.toml";
    try {
        return frame_result_problem(haptics::load_spidar_frame_text(text_of(input), path));
    } catch (const SceneError& e) {
        return names_input(e, path, "SceneError");
    }
}

std::string check_uart_reply(Bytes input) { return uart_problem(input); }

const std::vector<Target>& targets() {
    static const std::vector<Target> all{{"scene", check_scene},
                                         {"mesh", check_mesh},
                                         {"trajectory", check_trajectory},
                                         {"spidar_frame", check_spidar_frame},
                                         {"uart_reply", check_uart_reply}};
    return all;
}

std::string run_check(Check check, Bytes input) {
    try {
        return check(input);
    } catch (const std::exception& e) {
        return std::string("threw ") + typeid(e).name() + ": " + e.what();
    } catch (...) {
        return "threw an exception that is not a std::exception";
    }
}

int fuzz_one(const char* target, Check check, const std::uint8_t* data, std::size_t size) {
    const std::string finding = run_check(check, Bytes(data, size));
    if (!finding.empty()) {
        std::fprintf(stderr, "\nfuzz_%s: contract violated: %s\n", target, finding.c_str());
        std::abort();
    }
    return 0;
}

}  // namespace oph::fuzz
