// The hand-in-the-loop search of issue 13 (docs/experiment.md, "The search"): the paper's
// tests 1 and 2 with the device as the simulated SPIDAR-G6 in a simulated hand following
// the paper's motion (down, touch, hold, back up), over a grid of the knobs the paper does
// not give: the physics rate, the hand's mass, stiffness and damping. The force-based mass
// scale at each rate is the one at which the identification gives the paper's pairs
// (s = 190 at 100 Hz, scaled by (dt / 10 ms)^2: K = k m / ((1 - k) dt^2) stays the same).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "app/experiment/paper_experiment.hpp"
#include "app/experiment/paper_tests.hpp"

namespace oph::haptics {

/// The mass scale at which the paper box's identification gives the paper's pairs at 100 Hz.
inline constexpr double kPaperMassScaleAt100Hz = 190.0;

struct HandConfig {
    double dt_s = 0.01;       ///< physics step (s)
    double mass_scale = kPaperMassScaleAt100Hz;
    HandParams hand;
};

/// The paper box with the hand in the loop: device "spidar-sim" held by `c.hand`, the
/// physics step and the force-based mass scale of `c`.
HapticScene hand_in_loop_scene(const HapticScene& box, const HandConfig& c);

/// The five presses of each coupling: test 1 at k_f = 100, 200, 300 N/m (stiffness 0.5),
/// then test 2 at stiffness 0.4 and 0.3 (k_f = 300 N/m; the third of test 2, 0.5, is the
/// last of test 1).
inline constexpr int kSearchPresses = 5;
struct SearchOutcome {
    HandConfig config;
    std::array<double, kSearchPresses> force_p2p_N{}, constraint_p2p_N{};
    std::array<PressState, kSearchPresses> force_state{}, constraint_state{};
    bool force_grows_with_k_f = false;        ///< p2p(100) < p2p(200) < p2p(300), none diverged
    bool force_grows_as_stiffness_falls = false;  ///< p2p(0.5) < p2p(0.4) < p2p(0.3), none diverged
    bool constraint_steady = false;           ///< every constraint press stable
    bool force_oscillates = false;            ///< the hardest force-based press (k_f 300, k 0.3) chatters
    /// the identification at this rate and mass scale (static: the hand plays no part)
    std::array<double, 3> k_c{};
    bool pairs_match = false;                 ///< each matched and within kPairTolerance of the paper's
    /// force p2p / constraint p2p at the hardest press (k_f 300, k 0.3): how much more the
    /// force-based coupling oscillates there (0 when it diverged); the search's tie-break
    double separation = 0.0;
    bool passes() const {
        return pairs_match && force_grows_with_k_f && force_grows_as_stiffness_falls && force_oscillates &&
               constraint_steady;
    }
};

/// The spec of press `i` of the five (PressSpec defaults otherwise).
PressSpec search_press(int i, CouplingDesc::Kind coupling);

/// Runs the ten presses of one configuration.
SearchOutcome evaluate_hand_config(const HapticScene& box, const HandConfig& c);

/// The grid: physics rate {50, 100, 200} Hz x hand mass {0.02, 0.03, 0.05, 0.1} kg x
/// stiffness {30, 100, 300} N/m x damping ratio {0.05, 0.07, 0.1, 0.15, 0.2, 0.3} (216).
std::vector<HandConfig> search_grid();

/// The identification of one (rate, mass scale): its three k_c and whether they match the
/// paper's pairs (each matched, within kPairTolerance).
std::pair<std::array<double, 3>, bool> identify_pairs(const HapticScene& box, const HandConfig& c);

/// Every configuration, on `threads` threads, in grid order (the identification once per
/// rate and mass scale).
std::vector<SearchOutcome> search_hand_configs(const HapticScene& box, const std::vector<HandConfig>& grid, int threads);

/// The passing outcome with the largest separation, or nullptr when none passes.
const SearchOutcome* best_outcome(const std::vector<SearchOutcome>& outcomes);

}  // namespace oph::haptics
