#include "app/trials/run/observer.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <memory>

#include "haptics/devices/trajectory_device.hpp"
#include "haptics/devices/registry/device_registry.hpp"
#include "haptics/record/tick_log_writer.hpp"

namespace oph::trials {

ObserverParams parse_observer(const std::string& text) {
    ObserverParams p;
    std::size_t at = 0;
    while (at < text.size()) {
        const std::size_t comma = text.find(',', at);
        const std::string part = text.substr(at, comma == std::string::npos ? std::string::npos : comma - at);
        at = comma == std::string::npos ? text.size() : comma + 1;
        const std::size_t eq = part.find('=');
        const std::string key = part.substr(0, eq), value = eq == std::string::npos ? "" : part.substr(eq + 1);
        try {
            std::size_t used = 0;
            if (key == "weber") {
                p.weber = std::stod(value, &used);
                if (used != value.size() || !(p.weber > 0.0 && p.weber <= 2.0)) throw std::invalid_argument("range");
            } else if (key == "exponent") {
                p.exponent = std::stod(value, &used);
                if (used != value.size() || !(p.exponent > 0.0 && p.exponent <= 5.0)) throw std::invalid_argument("range");
            } else if (key == "seed") {
                p.seed = std::stoull(value, &used);
                if (used != value.size()) throw std::invalid_argument("digits");
            } else {
                throw std::invalid_argument("key");
            }
        } catch (const std::exception&) {
            throw std::invalid_argument("--observer '" + text + "': '" + part +
                                        "': expected weber=W (0 < W <= 2), exponent=A (0 < A <= 5) or seed=S (a whole number)");
        }
    }
    return p;
}

haptics::HapticScene scene_with(const haptics::HapticScene& base, const std::string& coupling, const Setting& setting) {
    haptics::HapticScene s = base;
    s.coupling.kind = haptics::coupling_kind_of(coupling);
    for (const auto& [key, level] : setting) {
        if (key == "stiffness") {
            for (ObjectDesc& o : s.objects) o.solver.stiffness = level.number;
        } else if (key == "iterations") {
            for (ObjectDesc& o : s.objects) o.solver.iterations = static_cast<int>(level.number);
        } else if (key == "k_f") {
            s.coupling.k_f_N_per_m = level.number;
        } else if (key == "k_c") {
            s.coupling.k_c = level.number;
        } else if (key == "b_f") {
            s.coupling.b_f_Ns_per_m = level.number;
        } else if (key == "coupling") {
            s.coupling.kind = haptics::coupling_kind_of(level.text);
        } else {
            throw std::invalid_argument("setting: unknown parameter '" + key + "'");
        }
    }
    return s;
}

Felt felt_from_ticks(const std::vector<haptics::TickRecord>& ticks) {
    Felt felt;
    felt.ticks = static_cast<long>(ticks.size());
    std::size_t touch = ticks.size(), peak = ticks.size();
    for (std::size_t k = 0; k < ticks.size(); ++k) {
        const double f = ticks[k].force_N.norm();
        if (!ticks[k].contact || !std::isfinite(f)) continue;  // only what the object pushed back
        if (f > 0.0 && touch == ticks.size()) touch = k;
        if (f > felt.peak_force_N) {
            felt.peak_force_N = f;
            peak = k;
        }
    }
    if (peak == ticks.size()) return felt;  // no contact: nothing felt
    // the deflection along the push at the peak (the surface's outward normal, near enough):
    // how far the proxy went into the object from where it first touched
    const Vec3 n = ticks[peak].force_N.normalized();
    for (std::size_t k = touch; k < ticks.size(); ++k)
        if (ticks[k].proxy_m.allFinite())
            felt.peak_deflection_m = std::max(felt.peak_deflection_m, (ticks[touch].proxy_m - ticks[k].proxy_m).dot(n));
    felt.stiffness_N_per_m = felt.peak_deflection_m > 0.0 ? felt.peak_force_N / felt.peak_deflection_m : 0.0;
    return felt;
}

haptics::PressTiming observer_press_timing() {
    haptics::PressTiming t;
    t.approach_s = 0.3;
    t.press_s = 0.4;
    t.hold_s = 0.3;
    t.release_s = 0.3;
    return t;
}

void check_observer_device(const std::string& kind) {
    const haptics::DeviceKindInfo* row = haptics::find_device_kind(kind);
    if (!row || row->drive == haptics::DeviceDrive::Hardware) {
        std::string kinds;
        for (const haptics::DeviceKindInfo& r : haptics::device_table())
            if (r.drive != haptics::DeviceDrive::Hardware) kinds += (kinds.empty() ? "" : ", ") + r.key;
        throw std::invalid_argument("device = '" + kind + "': the simulated observer presses through a simulated device: " +
                                    kinds);
    }
}

Felt feel_interval(const haptics::HapticScene& scene, const std::string& log_path, double log_rate_hz,
                   const std::string& device_kind) {
    check_observer_device(device_kind);
    World world = haptics::make_haptic_world(scene, true);
    const Vec3 top = haptics::top_of(world.objects.front().model);
    const haptics::PressTiming timing = observer_press_timing();
    const Trajectory path = haptics::make_press_trajectory(top, 0.005, timing);
    std::unique_ptr<haptics::Device> owned;
    if (device_kind == "trajectory") {
        haptics::DeviceCapabilities c;
        c.name = "observer's press";
        c.max_force_N = scene.coupling.max_force_N;
        owned = std::make_unique<haptics::TrajectoryDevice>(path, c);
    } else {  // the press through a simulated hand (and SPIDAR-G6): the scene's [device] frame and hand
        haptics::DeviceRequest q = haptics::device_request(scene.device, path);
        q.kind = device_kind;
        owned = haptics::make_device(q);
    }
    haptics::Device& device = *owned;
    const haptics::DeviceCapabilities caps = device.capabilities();
    haptics::SessionSettings ss;
    ss.coupling = scene.coupling;
    ss.haptic_rate_hz = scene.device.haptic_rate_hz;
    haptics::HapticSession session(world, device, ss);
    std::unique_ptr<haptics::TickLogWriter> log;
    if (!log_path.empty()) {
        haptics::TickLogMeta meta = haptics::tick_log_meta_of(session.settings(), session.first_reading(), caps);
        meta.scene = scene.source_path;
        meta.scene_hash = haptics::file_hash(scene.source_path);
        haptics::record_solvers(meta, world);  // the interval's stiffness and n_s: replay steps what was felt
        meta.device = device_kind;
        meta.rate_hz = std::min(log_rate_hz, ss.haptic_rate_hz);
        log = std::make_unique<haptics::TickLogWriter>(log_path, meta, true);
        session.set_tick_sink(log.get());
    }
    Felt felt;
    felt.duration_s = timing.approach_s + timing.press_s + timing.hold_s + timing.release_s + 0.1;
    std::vector<haptics::TickRecord> records;
    session.run_lockstep(felt.duration_s, &records, nullptr);
    session.set_tick_sink(nullptr);
    if (log) felt.dropped_ticks = log->close().dropped_ticks;
    felt.ticks = static_cast<long>(records.size());
    const Felt measured = felt_from_ticks(records);
    felt.peak_force_N = measured.peak_force_N;
    felt.peak_deflection_m = measured.peak_deflection_m;
    felt.stiffness_N_per_m = measured.stiffness_N_per_m;
    return felt;
}

namespace {

/// The trial's generator: splitmix64 of the observer's seed and the trial index.
SeededRng trial_rng(std::uint64_t seed, int trial) {
    std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (static_cast<std::uint64_t>(trial) + 1);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return SeededRng(z ^ (z >> 31));
}

/// Box-Muller on two uniforms in (0, 1].
double normal(SeededRng& rng) {
    const double u1 = 1.0 - rng.unit(), u2 = rng.unit();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

}  // namespace

int SimulatedObserver::choose_stiffer(const Felt& first, const Felt& second, int trial) const {
    SeededRng rng = trial_rng(p_.seed, trial);
    const double a = first.stiffness_N_per_m * (1.0 + p_.weber * normal(rng));
    const double b = second.stiffness_N_per_m * (1.0 + p_.weber * normal(rng));
    return b > a ? 2 : 1;
}

double SimulatedObserver::magnitude(const Felt& felt, int trial) const {
    SeededRng rng = trial_rng(p_.seed, trial);
    const double perceived = felt.stiffness_N_per_m * (1.0 + p_.weber * normal(rng));
    // Stevens' power law on the perceived stiffness; a noise draw below -1/W would make it
    // negative, which no one answers: floor it at 1 % of the felt stiffness
    return std::pow(std::max(perceived, 0.01 * felt.stiffness_N_per_m), p_.exponent);
}

}  // namespace oph::trials
