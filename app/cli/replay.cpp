// `replay LOG.csv`: re-runs a recorded haptic session from its tick log (docs/recording.md):
// the scene and settings from the sidecar, the device readings from the rows, in lockstep;
// then compares the forces tick by tick. A lockstep log replays exactly (0 N difference) as
// long as the code and the scene are unchanged, which makes a log a regression test; a
// real-time log replays its readings, but its physics steps fell between other ticks, so
// its difference measures that timing, not an error.
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/cli/commands.hpp"
#include "app/cli/json_output.hpp"
#include "app/cli/options.hpp"
#include "app/cli/usage_error.hpp"
#include "haptics/record/replay_device.hpp"
#include "haptics/record/tick_log.hpp"
#include "haptics/scene/haptic_scene.hpp"
#include "haptics/session/session.hpp"

namespace oph::cli {
namespace {

struct ReplayOptions {
    std::string log;
    bool json = false;
};

const char* kReplayAbout =
    "Reads LOG.csv and its sidecar (LOG.json: the scene, coupling, each object's solver as it\n"
    "ran and the session settings),\n"
    "feeds the logged device readings, tick by tick, to a new session of the same scene and\n"
    "settings in lockstep, and compares the forces it renders with the logged ones.\n"
    "A lockstep log (simulate --record without --realtime) replays exactly: a difference\n"
    "means the code or the scene changed. A real-time log's physics steps fell between other\n"
    "ticks, so its replay differs by that timing.\n"
    "The log must hold every tick ([record] rate_hz at the haptic rate) and none dropped.\n"
    "\n"
    "--json: one object: log, scene, mode, scene_changed (the scene file's hash differs from\n"
    "the sidecar's), ticks, max_force_diff_N, max_force_diff_tick (null when 0),\n"
    "differing_ticks.\n"
    "\n"
    "Exit status: 0 when replayed, 1 when the log, its sidecar or its scene cannot be used.";

struct ReplayResult {
    haptics::TickLog log;
    bool scene_changed = false;
    std::size_t ticks = 0;
    double max_diff_N = 0.0;
    std::optional<std::size_t> max_diff_tick;
    std::size_t differing = 0;
};

void require_whole(const haptics::TickLog& log, const std::string& path) {
    const haptics::TickLogMeta& m = log.meta;
    if (m.rate_hz != m.haptic_rate_hz)
        throw std::runtime_error(path + ": recorded at " + std::to_string(m.rate_hz) + " Hz of a " +
                                 std::to_string(m.haptic_rate_hz) +
                                 " Hz loop: a replay needs every tick ([record] rate_hz = the haptic rate)");
    if (m.dropped_ticks > 0)
        throw std::runtime_error(path + ": " + std::to_string(m.dropped_ticks) +
                                 " ticks were dropped while recording (the ring was full): it cannot be replayed");
    if (log.ticks.size() != m.rows)
        throw std::runtime_error(path + ": " + std::to_string(log.ticks.size()) + " rows, the sidecar says " +
                                 std::to_string(m.rows) + ": the log is incomplete");
}

ReplayResult replay(const std::string& path) {
    ReplayResult r;
    r.log = haptics::read_tick_log(path);
    require_whole(r.log, path);
    const haptics::TickLogMeta& m = r.log.meta;
    const haptics::HapticScene scene = haptics::find_haptic_scene(m.scene);
    r.scene_changed = m.scene_hash != 0 && haptics::file_hash(scene.source_path) != m.scene_hash;
    World world = haptics::make_haptic_world(scene, true);
    haptics::apply_solvers(m, world, haptics::tick_log_sidecar_path(path));  // what ran, not the file's defaults
    haptics::DeviceCapabilities caps;
    caps.name = "replay of " + path;
    caps.max_force_N = m.device_max_force_N;
    haptics::DeviceSample first;
    first.position_m = m.first_reading_m;
    first.orientation = m.first_orientation;
    haptics::ReplayDevice device(r.log.ticks, caps, first);
    haptics::HapticSession session(world, device, haptics::session_settings_of(m));
    std::vector<haptics::TickRecord> out;
    session.run_lockstep(static_cast<double>(r.log.ticks.size()) * session.tick_period_s(), &out);
    r.ticks = std::min(out.size(), r.log.ticks.size());
    for (std::size_t k = 0; k < r.ticks; ++k) {
        const double d = (out[k].force_N - r.log.ticks[k].force_N).norm();
        if (!(d == 0.0)) ++r.differing;  // NaN counts as a difference
        if (d > r.max_diff_N || (std::isnan(d) && !std::isnan(r.max_diff_N))) {
            r.max_diff_N = d;
            r.max_diff_tick = k;
        }
    }
    return r;
}

int run_replay(const ReplayOptions& o) {
    const ReplayResult r = replay(o.log);
    std::FILE* text = o.json ? stderr : stdout;
    if (r.scene_changed)
        std::fprintf(stderr, "op-haptics-cli replay: warning: scene '%s' changed since the log was written\n",
                     r.log.meta.scene.c_str());
    std::fprintf(text, "replayed %zu ticks of %s (%s log, %s coupling): max force difference %.6g N%s, %zu ticks differ\n",
                 r.ticks, o.log.c_str(), r.log.meta.mode.c_str(), to_string(r.log.meta.coupling.kind), r.max_diff_N,
                 r.max_diff_tick ? (" at tick " + std::to_string(*r.max_diff_tick)).c_str() : "", r.differing);
    if (o.json) {
        Json j;
        j["log"] = o.log;
        j["scene"] = r.log.meta.scene;
        j["mode"] = r.log.meta.mode;
        j["coupling"] = to_string(r.log.meta.coupling.kind);
        j["scene_changed"] = r.scene_changed;
        j["ticks"] = r.ticks;
        j["max_force_diff_N"] = json_number(r.max_diff_N);
        j["max_force_diff_tick"] = r.max_diff_tick ? Json(*r.max_diff_tick) : Json(nullptr);
        j["differing_ticks"] = r.differing;
        print_json(j);
    }
    return 0;
}

}  // namespace

void add_replay(CLI::App& app, int& status) {
    auto o = std::make_shared<ReplayOptions>();
    CLI::App* s = app.add_subcommand("replay", "re-run a recorded haptic session from its tick log and compare forces");
    s->add_option("log", o->log, "a tick log written by simulate --record (its sidecar LOG.json beside it)")
        ->type_name("LOG.csv")
        ->required();
    s->add_flag("--json", o->json, "one JSON object on stdout, the text on stderr (fields below)");
    s->footer(kReplayAbout);
    s->callback([o, &status] { status = run_replay(*o); });
}

}  // namespace oph::cli
