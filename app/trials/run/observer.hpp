// A simulated participant (issue 14, `trials run --observer`): it feels each interval through
// the same haptic loop a person would (a press of the protocol's scene with the interval's
// setting, in lockstep, faster than real time), estimates the stiffness from its own peak
// force over its peak deflection (N/m), perceives that with Weber noise, and answers.
// It exists so that a whole session (plan, trials, files, resume, analysis) can be tested
// end to end and protocols piloted. Perception (Weber's law): K' = K (1 + W z), z ~ N(0, 1)
// drawn from its own seeded generator (Box-Muller on SeededRng, the same on every machine).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "app/trials/protocol.hpp"
#include "app/trials/seeded_rng.hpp"
#include "haptics/devices/trajectory_device.hpp"
#include "haptics/scene/haptic_scene.hpp"
#include "haptics/session/session.hpp"

namespace oph::trials {

struct ObserverParams {
    double weber = 0.15;      ///< W: the relative noise of a stiffness estimate (> 0, <= 2)
    double exponent = 1.0;    ///< a: magnitude estimation answers (perceived N/m)^a (Stevens), (0, 5]
    std::uint64_t seed = 1;
};
/// "weber=0.15,exponent=0.8,seed=3" (each part optional); std::invalid_argument naming the part.
ObserverParams parse_observer(const std::string& text);

/// What one interval felt like.
struct Felt {
    double peak_force_N = 0.0;       ///< largest |F| rendered
    double peak_deflection_m = 0.0;  ///< deepest the proxy went into the object from where it first touched
    double stiffness_N_per_m = 0.0;  ///< peak force / peak deflection (0 without contact)
    double duration_s = 0.0;         ///< the press's length (the interval's time)
    long ticks = 0;
    std::uint64_t dropped_ticks = 0; ///< ticks its log's ring refused (0: lockstep waits)
};

/// The protocol's scene with a setting applied (stiffness, iterations on every object; k_f,
/// k_c, b_f and coupling on the coupling). std::invalid_argument naming an unknown parameter.
haptics::HapticScene scene_with(const haptics::HapticScene& base, const std::string& coupling, const Setting& setting);

/// What a series of ticks felt like, for the observer and for a person alike: over the ticks
/// in contact, the peak |F|, and the deflection along the push at the peak (F_peak / |F_peak|, the surface's outward
/// normal): the farthest the proxy went into the object from where it first touched. Ticks
/// with a non-finite force or proxy are skipped.
Felt felt_from_ticks(const std::vector<haptics::TickRecord>& ticks);

/// The press an observer makes: straight down 5 mm into the object's top and back, short
/// (0.3 s approach, 0.4 s press, 0.3 s hold, 0.3 s release).
haptics::PressTiming observer_press_timing();

/// One interval: the press of `scene` in lockstep through `device_kind`, logged to `log_path` (a tick log with its
/// sidecar at `log_rate_hz`, lossless; "" logs nothing). std::runtime_error naming the log
/// when it cannot be written.
Felt feel_interval(const haptics::HapticScene& scene, const std::string& log_path, double log_rate_hz = 1000.0,
                   const std::string& device_kind = "trajectory");
/// `kind` is a simulated device of the device table (the observer's press is played exactly
/// by `trajectory`, followed by a simulated hand in `hand`, holding the simulated SPIDAR-G6
/// in `spidar-sim`); std::invalid_argument naming the kinds otherwise.
void check_observer_device(const std::string& kind);

/// Each trial's noise comes from a generator seeded by (observer seed, trial index), so a
/// resumed session answers exactly as an uninterrupted one.
class SimulatedObserver {
public:
    explicit SimulatedObserver(const ObserverParams& p) : p_(p) {}
    /// Two intervals: 1 or 2, the one perceived stiffer.
    int choose_stiffer(const Felt& first, const Felt& second, int trial) const;
    /// One interval: a magnitude estimate of its stiffness, (K (1 + W z))^exponent with K in N/m.
    double magnitude(const Felt& felt, int trial) const;
    const ObserverParams& params() const { return p_; }

private:
    ObserverParams p_;
};

}  // namespace oph::trials
