// The tick log (haptics/record/): the lock-free ring, the CSV and sidecar round trip, the
// writer thread (decimation, drops, errors before the run), nothing real-time-unsafe in the
// tick's push, and the replay: a lockstep session replayed from its own log renders the same
// forces, bit for bit, through a device glitch and with a device that yields to the force.
#include <gtest/gtest.h>

#include <unistd.h>

#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/scenes.hpp"
#include "haptics/devices/simulated_hand.hpp"
#include "haptics/devices/trajectory_device.hpp"
#include "haptics/record/replay_device.hpp"
#include "haptics/record/tick_log.hpp"
#include "haptics/record/tick_log_writer.hpp"
#include "haptics/rt/spsc_ring.hpp"
#include "haptics/scene/haptic_scene.hpp"
#include "haptics/session/session.hpp"
#include "tests/rt_probe.hpp"
#include "tests/support/cli_runner.hpp"

namespace oph {
namespace {

namespace fs = std::filesystem;
using haptics::SpscRing;
using haptics::TickLogMeta;
using haptics::TickLogWriter;
using haptics::TickRecord;

/// A folder of this process's own under /tmp, removed at the end.
struct ScratchDir {
    fs::path path;
    explicit ScratchDir(const std::string& name)
        : path(fs::temp_directory_path() / (name + "_" + std::to_string(::getpid()))) {
        fs::remove_all(path);
        fs::create_directories(path);
    }
    ~ScratchDir() {
        std::error_code ec;
        fs::remove_all(path, ec);
    }
    std::string file(const std::string& leaf) const { return (path / leaf).string(); }
};

std::string read_text(const std::string& path) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

TickRecord sample_tick(int k) {
    TickRecord r;
    r.time_s = 1e-3 * (k + 1);
    r.reading_m = Vec3(0.1 / 3.0 * k, -1.0 / 7.0, 2e-300);
    r.device_m = r.reading_m;
    r.device_orientation = Quat(Eigen::AngleAxisd(0.3 + 0.01 * k, Vec3(1, 2, 3).normalized()));
    r.proxy_m = Vec3(1.0 / 3.0, 0.1, -0.2 * k);
    r.force_N = Vec3(std::sqrt(2.0), -std::numbers::pi, 1e-17 * k);
    r.contact = k % 2 == 1;
    r.penetration_m = -1.234567890123456789e-5;
    r.particle_m = Vec3(0.5, 0.25, 0.125 + k);
    r.force_gain = 0.75;
    r.passivity_energy_J = 1.0 / 9.0;
    r.passivity_damping_Ns_per_m = 0.0;
    r.compute_us = 3.25;
    r.torque_Nm = Vec3(1.0 / 3.0 * 1e-3, -2e-310, 0.125 * k);  // a subnormal too
    r.proxy_orientation = Quat(Eigen::AngleAxisd(-0.7 + 0.02 * k, Vec3(3, -1, 2).normalized()));
    r.tool_contacts = 7 * k;
    return r;
}

// ---- the ring ------------------------------------------------------------------------------

TEST(SpscRing, KeepsOrderRefusesWhenFullAndCountsTheRefusals) {
    SpscRing<int> ring(4);
    for (int k = 0; k < 4; ++k) EXPECT_TRUE(ring.try_push(k));
    EXPECT_TRUE(ring.full());
    EXPECT_FALSE(ring.try_push(99));
    EXPECT_FALSE(ring.try_push(100));
    EXPECT_EQ(ring.dropped(), 2u);
    std::array<int, 3> out{};
    ASSERT_EQ(ring.pop(out), 3u);
    EXPECT_EQ(out, (std::array<int, 3>{0, 1, 2}));
    EXPECT_TRUE(ring.try_push(4));
    EXPECT_TRUE(ring.try_push(5));
    std::array<int, 8> rest{};
    ASSERT_EQ(ring.pop(rest), 3u);
    EXPECT_EQ(rest[0], 3);
    EXPECT_EQ(rest[1], 4);
    EXPECT_EQ(rest[2], 5);
    EXPECT_EQ(ring.pop(rest), 0u);
    EXPECT_THROW(SpscRing<int>(3), std::invalid_argument);
    EXPECT_THROW(SpscRing<int>(0), std::invalid_argument);
}

TEST(SpscRing, ThreadedProducerAndConsumerPassEveryValueInOrder) {
    // a small ring, so the two threads meet at full and at empty many times
    SpscRing<std::uint64_t> ring(64);
    constexpr std::uint64_t kCount = 50000;
    std::atomic<bool> order_ok{true};
    std::uint64_t received = 0;
    std::thread consumer([&] {
        std::array<std::uint64_t, 16> batch{};
        while (received < kCount) {
            const std::size_t n = ring.pop(batch);
            for (std::size_t k = 0; k < n; ++k)
                if (batch[k] != received++) order_ok = false;
            if (n == 0) std::this_thread::yield();
        }
    });
    for (std::uint64_t v = 0; v < kCount; ++v)
        while (!ring.try_push(v)) std::this_thread::yield();
    consumer.join();
    EXPECT_TRUE(order_ok);
    EXPECT_EQ(received, kCount);
    EXPECT_GT(ring.dropped(), 0u) << "the producer met a full ring (each retry was counted)";
}

// ---- the CSV and the sidecar ---------------------------------------------------------------

TEST(TickLog, ARowReadsBackBitForBitNonFiniteReadingsIncluded) {
    std::vector<TickRecord> ticks;
    for (int k = 0; k < 5; ++k) ticks.push_back(sample_tick(k));
    ticks[2].reading_m = Vec3(std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                              -std::numeric_limits<double>::infinity());
    ticks[2].reading_valid = true;
    ticks[2].reading_rejected = ticks[2].reading_nonfinite = true;
    ticks[3].reading_valid = false;
    std::string csv = haptics::tick_log_header();
    std::array<char, haptics::kMaxTickRowBytes> row{};
    for (std::size_t k = 0; k < ticks.size(); ++k) csv.append(row.data(), haptics::format_tick_row(ticks[k], 10 + k, k, row));
    std::vector<std::uint64_t> index;
    const std::vector<TickRecord> back = haptics::parse_tick_log_csv(csv, "mem.csv", &index);
    ASSERT_EQ(back.size(), ticks.size());
    for (std::size_t k = 0; k < ticks.size(); ++k) {
        const TickRecord &a = ticks[k], &b = back[k];
        EXPECT_EQ(b.time_s, a.time_s);
        if (k != 2) {
            EXPECT_EQ(b.reading_m, a.reading_m) << k;
        }
        EXPECT_EQ(b.reading_valid, a.reading_valid);
        EXPECT_EQ(b.device_m, a.device_m);
        EXPECT_EQ(b.device_orientation.coeffs(), a.device_orientation.coeffs());
        EXPECT_EQ(b.proxy_m, a.proxy_m);
        EXPECT_EQ(b.force_N, a.force_N);
        EXPECT_EQ(b.contact, a.contact);
        EXPECT_EQ(b.penetration_m, a.penetration_m);
        EXPECT_EQ(b.particle_m, a.particle_m);
        EXPECT_EQ(b.force_gain, a.force_gain);
        EXPECT_EQ(b.reading_rejected, a.reading_rejected);
        EXPECT_EQ(b.passivity_energy_J, a.passivity_energy_J);
        EXPECT_EQ(b.compute_us, a.compute_us);
        EXPECT_EQ(b.torque_Nm, a.torque_Nm);
        EXPECT_EQ(b.proxy_orientation.coeffs(), a.proxy_orientation.coeffs());
        EXPECT_EQ(b.tool_contacts, a.tool_contacts);
        EXPECT_EQ(index[k], 10 + k);
    }
    EXPECT_TRUE(std::isnan(back[2].reading_m.x()));
    EXPECT_EQ(back[2].reading_m.y(), std::numeric_limits<double>::infinity());
    EXPECT_EQ(back[2].reading_m.z(), -std::numeric_limits<double>::infinity());
}

// A log written before the tool's columns (a 3-DOF session's) still reads: no torque, the
// proxy's orientation the identity, no tool contacts.
TEST(TickLog, ALogWithoutTheToolColumnsReadsAsThreeDof) {
    std::string header = haptics::tick_log_header();
    const std::size_t cut = header.find(",torque_x_Nm");
    ASSERT_NE(cut, std::string::npos);
    header = header.substr(0, cut) + "\n";
    std::array<char, haptics::kMaxTickRowBytes> row{};
    std::string line(row.data(), haptics::format_tick_row(sample_tick(3), 0, 0, row));
    for (int k = 0; k < 8; ++k) line = line.substr(0, line.rfind(',')) + "\n";  // the last 8 fields
    const std::vector<TickRecord> back = haptics::parse_tick_log_csv(header + line, "old.csv", nullptr);
    ASSERT_EQ(back.size(), 1u);
    EXPECT_EQ(back[0].force_N, sample_tick(3).force_N);
    EXPECT_EQ(back[0].torque_Nm, Vec3::Zero());
    EXPECT_EQ(back[0].proxy_orientation.coeffs(), Quat::Identity().coeffs());
    EXPECT_EQ(back[0].tool_contacts, 0);
}

TEST(TickLog, BadRowsAreErrorsNamingTheLineAndColumn) {
    const std::string header = haptics::tick_log_header();
    std::array<char, haptics::kMaxTickRowBytes> row{};
    const std::string good(row.data(), haptics::format_tick_row(sample_tick(0), 0, 0, row));
    auto message = [](const std::string& text) {
        try {
            haptics::parse_tick_log_csv(text, "log.csv");
        } catch (const std::runtime_error& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    std::string bad = good;
    bad.replace(0, bad.find(','), "abc");
    EXPECT_NE(message(header + good + bad).find("log.csv:3: column 'time_s': 'abc' is not a number"), std::string::npos)
        << message(header + good + bad);
    EXPECT_NE(message(header + "1,2,3\n").find("log.csv:2: 3 fields, the header has 39"), std::string::npos)
        << message(header + "1,2,3\n");
    EXPECT_NE(message("time_s,force_x_N\n").find("log.csv:1: column 'reading_valid' is missing"), std::string::npos);
    EXPECT_NE(message(header + good + good).find("log.csv:3: time_s"), std::string::npos) << "time must advance";
    EXPECT_NE(message("").find("log.csv: empty"), std::string::npos);
}

TEST(TickLog, TheSidecarReadsBackAndNamesABadField) {
    TickLogMeta m;
    m.scene = "/some/scene.toml";
    m.scene_hash = 0xfedcba9876543210ull;
    m.device = "hand";
    m.mode = "realtime";
    m.coupling.kind = CouplingDesc::Kind::Xpbd;
    m.coupling.k_f_N_per_m = 123.5;
    m.coupling.proxy_radius_m = 0.002;
    m.haptic_rate_hz = 2000;
    m.rate_hz = 500;
    m.first_reading_m = Vec3(1.0 / 3.0, -0.1, 0.7);
    m.rows = 42;
    m.dropped_ticks = 3;
    const std::string text = haptics::tick_log_sidecar_json(m);
    const nlohmann::json j = nlohmann::json::parse(text);
    EXPECT_EQ(j.at("SamplingFrequency"), 500.0);
    EXPECT_EQ(j.at("Columns").size(), haptics::kTickLogColumns.size());
    const TickLogMeta b = haptics::parse_tick_log_sidecar(text, "s.json");
    EXPECT_EQ(b.scene, m.scene);
    EXPECT_EQ(b.scene_hash, m.scene_hash);
    EXPECT_EQ(b.mode, "realtime");
    EXPECT_EQ(b.coupling.kind, CouplingDesc::Kind::Xpbd);
    EXPECT_EQ(b.coupling.k_f_N_per_m, 123.5);
    EXPECT_EQ(b.coupling.proxy_radius_m, 0.002);
    EXPECT_EQ(b.rate_hz, 500.0);
    EXPECT_EQ(b.first_reading_m, m.first_reading_m);
    EXPECT_EQ(b.rows, 42u);
    EXPECT_EQ(b.dropped_ticks, 3u);

    nlohmann::json broken = j;
    broken["oph"]["coupling"]["kind"] = "spring";
    try {
        haptics::parse_tick_log_sidecar(broken.dump(), "s.json");
        ADD_FAILURE() << "an unknown coupling was accepted";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("s.json: oph.coupling.kind = 'spring'"), std::string::npos) << e.what();
    }
    broken = j;
    broken["oph"]["rate_hz"] = 4000;
    EXPECT_THROW(haptics::parse_tick_log_sidecar(broken.dump(), "s.json"), std::runtime_error);
    EXPECT_EQ(haptics::tick_log_sidecar_path("/a/b.csv"), "/a/b.json");
    EXPECT_EQ(haptics::tick_log_sidecar_path("/a/b.log"), "/a/b.log.json");
}

// ---- the writer ----------------------------------------------------------------------------

TEST(TickLogWriter, WritesEveryTickInOrderOrOneInEveryNAtALowerRate) {
    ScratchDir dir("oph_tick_log_writer");
    for (const double rate : {1000.0, 250.0, 300.0}) {
        TickLogMeta m;
        m.haptic_rate_hz = 1000;
        m.rate_hz = rate;
        const std::string path = dir.file("r" + std::to_string(static_cast<int>(rate)) + ".csv");
        TickLogWriter w(path, m);
        for (int k = 0; k < 3000; ++k) w.on_tick(sample_tick(k));
        const haptics::TickLogSummary s = w.close();
        const std::size_t expected = static_cast<std::size_t>(3000 * rate / 1000.0);
        EXPECT_EQ(s.rows, expected) << rate;
        EXPECT_EQ(s.dropped_ticks, 0u);
        const haptics::TickLog log = haptics::read_tick_log(path);
        ASSERT_EQ(log.ticks.size(), expected) << rate;
        EXPECT_EQ(log.meta.rows, expected);
        EXPECT_EQ(log.ticks.front().time_s, sample_tick(0).time_s) << "the first tick is kept";
        if (rate == 250.0) {
            for (std::size_t k = 0; k < log.ticks.size(); ++k)
                ASSERT_EQ(log.ticks[k].time_s, sample_tick(static_cast<int>(4 * k)).time_s) << k;
        }
        for (std::size_t k = 0; k < log.tick_index.size(); ++k) ASSERT_EQ(log.tick_index[k], k);
    }
}

TEST(TickLogWriter, AFullRingDropsTicksAndEachRowSaysHowManyWereLostBeforeIt) {
    ScratchDir dir("oph_tick_log_drops");
    TickLogMeta m;
    const std::string path = dir.file("drops.csv");
    // a ring of 8 fed 5000 ticks at once: far faster than any writer drains
    TickLogWriter w(path, m, false, 8);
    for (int k = 0; k < 5000; ++k) w.on_tick(sample_tick(k));
    const haptics::TickLogSummary s = w.close();
    EXPECT_GT(s.dropped_ticks, 0u);
    EXPECT_EQ(s.rows + s.dropped_ticks, 5000u) << "every tick is written or counted";
    const haptics::TickLog log = haptics::read_tick_log(path);
    EXPECT_EQ(log.meta.dropped_ticks, s.dropped_ticks);
    // a row's index counts the ticks before it, kept or dropped: its time says which tick it is
    for (std::size_t k = 0; k < log.ticks.size(); ++k)
        ASSERT_EQ(log.ticks[k].time_s, sample_tick(static_cast<int>(log.tick_index[k])).time_s) << k;

    // lossless (lockstep): the same flood loses nothing
    TickLogWriter whole(dir.file("whole.csv"), m, true, 8);
    for (int k = 0; k < 5000; ++k) whole.on_tick(sample_tick(k));
    const haptics::TickLogSummary ws = whole.close();
    EXPECT_EQ(ws.rows, 5000u);
    EXPECT_EQ(ws.dropped_ticks, 0u);
}

TEST(TickLogWriter, AnUnwritablePathIsAnErrorBeforeTheFirstTick) {
    TickLogMeta m;
    try {
        TickLogWriter w("/nonexistent_dir_oph/log.csv", m);
        ADD_FAILURE() << "no error";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("cannot write tick log '/nonexistent_dir_oph/log.csv': No such file"),
                  std::string::npos)
            << e.what();
    }
    // a full disk: /dev/full refuses the header's flush
    try {
        TickLogWriter w("/dev/full", m);
        ADD_FAILURE() << "no error";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("No space left on device"), std::string::npos) << e.what();
    }
    m.rate_hz = 2000;
    EXPECT_THROW(TickLogWriter("/tmp/oph_never.csv", m), std::invalid_argument);
}

TEST(TickLogWriter, ATickPushAllocatesLocksAndWritesNothing) {
    ScratchDir dir("oph_tick_log_rt");
    TickLogMeta m;
    TickLogWriter w(dir.file("rt.csv"), m);
    const TickRecord r = sample_tick(1);
    const test::RtCounts c = test::measure_rt([&] {
        for (int k = 0; k < 5000; ++k) w.on_tick(r);
    });
    EXPECT_EQ(c.allocations, 0);
    if (test::counts_locks_and_writes()) {
        EXPECT_EQ(c.locks, 0);
        EXPECT_EQ(c.writes, 0);
        EXPECT_EQ(c.port_calls, 0);
    }
    EXPECT_EQ(w.close().rows + w.dropped_ticks(), 5000u);
}

// ---- the replay ----------------------------------------------------------------------------

struct Replayed {
    double max_diff_N = -1.0;   ///< largest force difference over the ticks; -1: the tick counts differ
    std::size_t ticks = 0;      ///< replayed
    double max_force_N = 0.0;   ///< of the recorded run
};

/// Records `seconds` of a lockstep session on `scene` driven by `device`, then replays the
/// log with a fresh world and compares the forces tick by tick.
Replayed record_and_replay(const std::string& scene_name, haptics::Device& device, CouplingDesc::Kind kind,
                           double seconds, const std::string& path) {
    Replayed out;
    const haptics::HapticScene scene = haptics::find_haptic_scene(scene_name);
    haptics::SessionSettings ss;
    ss.coupling = scene.coupling;
    ss.coupling.kind = kind;
    std::vector<TickRecord> original;
    {
        World world = haptics::make_haptic_world(scene, true);
        haptics::HapticSession session(world, device, ss);
        TickLogMeta meta = haptics::tick_log_meta_of(ss, session.first_reading(), device.capabilities());
        meta.scene = scene.source_path;
        TickLogWriter log(path, meta, true);
        session.set_tick_sink(&log);
        session.run_lockstep(seconds, &original);
        session.set_tick_sink(nullptr);
        log.close();
    }
    for (const TickRecord& r : original) out.max_force_N = std::max(out.max_force_N, r.force_N.norm());
    const haptics::TickLog log = haptics::read_tick_log(path);
    if (log.ticks.size() != original.size()) return out;
    World world = haptics::make_haptic_world(haptics::find_haptic_scene(log.meta.scene), true);
    haptics::DeviceCapabilities caps;
    caps.max_force_N = log.meta.device_max_force_N;
    haptics::DeviceSample first;
    first.position_m = log.meta.first_reading_m;
    first.orientation = log.meta.first_orientation;
    haptics::ReplayDevice replay(log.ticks, caps, first);
    haptics::HapticSession session(world, replay, haptics::session_settings_of(log.meta));
    std::vector<TickRecord> again;
    session.run_lockstep(static_cast<double>(log.ticks.size()) * session.tick_period_s(), &again);
    if (again.size() != original.size()) return out;
    out.ticks = again.size();
    out.max_diff_N = 0.0;
    for (std::size_t k = 0; k < again.size(); ++k) {
        const double d = (again[k].force_N - original[k].force_N).norm();
        if (!(d <= out.max_diff_N)) out.max_diff_N = d;  // a NaN is the worst
    }
    return out;
}

TEST(TickLogReplay, ALockstepPressReplaysToTheSameForcesWithEveryCoupling) {
    ScratchDir dir("oph_tick_log_replay");
    const World probe = haptics::make_haptic_world(haptics::find_haptic_scene("paper-box"), true);
    const Vec3 top = haptics::top_of(probe.objects.at(0).model);
    for (auto kind : {CouplingDesc::Kind::ForceBased, CouplingDesc::Kind::HapticConstraint, CouplingDesc::Kind::Xpbd}) {
        haptics::TrajectoryDevice device(haptics::make_press_trajectory(top, 0.004), haptics::DeviceCapabilities{});
        const Replayed r = record_and_replay("paper-box", device, kind, 2.6, dir.file("press.csv"));
        EXPECT_EQ(r.max_diff_N, 0.0) << to_string(kind);
        EXPECT_EQ(r.ticks, 2600u);
        EXPECT_GT(r.max_force_N, 0.02) << to_string(kind) << ": the press must have touched";
    }
}

TEST(TickLogReplay, AGlitchAndAYieldingHandReplayExactly) {
    // The reading jumps 5 cm into the box for 10 ticks (refused and held, then accepted once
    // a hand could have got there): the replay must feed the raw readings, not the held ones,
    // or the check would refuse different ticks.
    ScratchDir dir("oph_tick_log_glitch");
    const World probe = haptics::make_haptic_world(haptics::find_haptic_scene("paper-box"), true);
    const Vec3 top = haptics::top_of(probe.objects.at(0).model);
    Trajectory path = haptics::make_press_trajectory(top, 0.003);
    for (std::size_t k = 0; k < path.time_s.size(); ++k)
        if (path.time_s[k] > 1.6 && path.time_s[k] < 1.61) path.position_m[k].y() -= 0.05;
    {
        haptics::TrajectoryDevice device(path, haptics::DeviceCapabilities{});
        const Replayed r =
            record_and_replay("paper-box", device, CouplingDesc::Kind::HapticConstraint, 2.5, dir.file("glitch.csv"));
        EXPECT_EQ(r.max_diff_N, 0.0);
        EXPECT_EQ(r.ticks, 2500u);
        const haptics::TickLog log = haptics::read_tick_log(dir.file("glitch.csv"));
        int rejected = 0;
        for (const TickRecord& r : log.ticks) rejected += r.reading_rejected ? 1 : 0;
        EXPECT_GT(rejected, 0) << "the glitch must have been refused at least once";
    }
    {
        // a simulated hand that yields to the rendered force: its readings depend on the forces
        haptics::SimulatedHand hand(haptics::make_press_trajectory(top, 0.004), haptics::HandParams{},
                                    haptics::DeviceCapabilities{});
        const Replayed r = record_and_replay("paper-box", hand, CouplingDesc::Kind::ForceBased, 2.5, dir.file("hand.csv"));
        EXPECT_EQ(r.max_diff_N, 0.0);
        EXPECT_GT(r.max_force_N, 0.1) << "the hand must have pressed";
    }
}

TEST(TickLogReplay, SimulateRecordsAndReplayReportsNoDifference) {
    ScratchDir dir("oph_tick_log_cli");
    const std::string log = dir.file("run.csv");
    const test::CliResult rec =
        test::run_cli("simulate --scene paper-box --trajectory press --coupling constraint --record " + log + " --json");
    ASSERT_EQ(rec.status, 0) << rec.out;
    ASSERT_TRUE(fs::exists(log));
    ASSERT_TRUE(fs::exists(dir.file("run.json")));
    const test::CliResult r = test::run_cli("replay " + log + " --json 2>/dev/null");
    ASSERT_EQ(r.status, 0) << r.out;
    const nlohmann::json j = nlohmann::json::parse(r.out.substr(r.out.find('{')));
    EXPECT_EQ(j.at("mode"), "lockstep");
    EXPECT_EQ(j.at("coupling"), "constraint");
    EXPECT_GT(j.at("ticks").get<long>(), 3000);
    EXPECT_EQ(j.at("max_force_diff_N").get<double>(), 0.0);
    EXPECT_EQ(j.at("differing_ticks").get<long>(), 0);
    EXPECT_FALSE(j.at("scene_changed").get<bool>());

    // a log with a row missing is refused, naming the file
    std::string text = read_text(log);
    text.erase(text.rfind('\n', text.size() - 2) + 1);
    std::ofstream(log) << text;
    const test::CliResult cut = test::run_cli("replay " + log);
    EXPECT_EQ(cut.status, 1) << cut.out;
    EXPECT_NE(cut.out.find("the log is incomplete"), std::string::npos) << cut.out;
    // an unwritable --record fails before the run
    const test::CliResult bad = test::run_cli("simulate --scene paper-box --trajectory press --record /nonexistent_oph/x.csv");
    EXPECT_EQ(bad.status, 1) << bad.out;
    EXPECT_NE(bad.out.find("cannot write tick log '/nonexistent_oph/x.csv'"), std::string::npos) << bad.out;
}

}  // namespace
}  // namespace oph
