#include "app/experiment/paper_search.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "app/experiment/parallel_for.hpp"

namespace oph::haptics {

HapticScene hand_in_loop_scene(const HapticScene& box, const HandConfig& c) {
    HapticScene s = box;
    for (ObjectDesc& o : s.objects) o.solver.dt_s = c.dt_s;
    s.coupling.force_mass_scale = c.mass_scale;
    s.device.kind = "spidar-sim";
    s.device.hand = c.hand;
    return s;
}

PressSpec search_press(int i, CouplingDesc::Kind coupling) {
    PressSpec p;
    p.coupling = coupling;
    const int kf = i < 3 ? i : 2;
    p.k_f_N_per_m = kPaperKf[kf];
    p.k_c = kPaperKc[kf];
    p.stiffness = i < 3 ? 0.5 : (i == 3 ? 0.4 : 0.3);
    return p;
}

namespace {

bool increasing(const std::array<double, kSearchPresses>& p2p, const std::array<PressState, kSearchPresses>& state,
                std::array<int, 3> idx) {
    for (int i : idx)
        if (state[static_cast<std::size_t>(i)] == PressState::Diverged) return false;
    return p2p[static_cast<std::size_t>(idx[0])] < p2p[static_cast<std::size_t>(idx[1])] &&
           p2p[static_cast<std::size_t>(idx[1])] < p2p[static_cast<std::size_t>(idx[2])];
}

}  // namespace

SearchOutcome evaluate_hand_config(const HapticScene& box, const HandConfig& c) {
    SearchOutcome out;
    out.config = c;
    const HapticScene scene = hand_in_loop_scene(box, c);
    out.constraint_steady = true;
    for (int i = 0; i < kSearchPresses; ++i) {
        const std::size_t k = static_cast<std::size_t>(i);
        const PressRun f = run_press(scene, search_press(i, CouplingDesc::Kind::ForceBased));
        const PressRun h = run_press(scene, search_press(i, CouplingDesc::Kind::HapticConstraint));
        out.force_p2p_N[k] = f.metrics.p2p_force_N;
        out.force_state[k] = f.state;
        out.constraint_p2p_N[k] = h.metrics.p2p_force_N;
        out.constraint_state[k] = h.state;
        if (h.state != PressState::Stable) out.constraint_steady = false;
    }
    const std::size_t hardest = kSearchPresses - 1;
    const double ratio = out.force_p2p_N[hardest] / std::max(out.constraint_p2p_N[hardest], 1e-9);
    out.separation = out.force_state[hardest] == PressState::Diverged || !std::isfinite(ratio) ? 0.0 : ratio;
    out.force_grows_with_k_f = increasing(out.force_p2p_N, out.force_state, {0, 1, 2});
    out.force_grows_as_stiffness_falls = increasing(out.force_p2p_N, out.force_state, {2, 3, 4});
    out.force_oscillates = out.force_state[kSearchPresses - 1] == PressState::Chatter;
    return out;
}

std::vector<HandConfig> search_grid() {
    std::vector<HandConfig> grid;
    for (double rate_hz : {50.0, 100.0, 200.0})
        for (double mass : {0.02, 0.03, 0.05, 0.1})
            for (double stiffness : {30.0, 100.0, 300.0})
                for (double zeta : {0.05, 0.07, 0.1, 0.15, 0.2, 0.3}) {
                    HandConfig c;
                    c.dt_s = 1.0 / rate_hz;
                    const double r = c.dt_s / 0.01;
                    c.mass_scale = kPaperMassScaleAt100Hz * r * r;
                    c.hand.mass_kg = mass;
                    c.hand.stiffness_N_per_m = stiffness;
                    c.hand.damping_ratio = zeta;
                    grid.push_back(c);
                }
    return grid;
}

std::pair<std::array<double, 3>, bool> identify_pairs(const HapticScene& box, const HandConfig& c) {
    const HapticScene scene = hand_in_loop_scene(box, c);
    std::array<double, 3> k_c{};
    bool ok = true;
    for (std::size_t k = 0; k < kPaperKf.size(); ++k) {
        const Identification id = identify_k_c(scene, kPaperKf[k], kPaperKc[k], PressSpec{});
        k_c[k] = id.k_c;
        ok = ok && id.matched && std::abs(id.k_c - kPaperKc[k]) <= kPairTolerance * kPaperKc[k];
    }
    return {k_c, ok};
}

std::vector<SearchOutcome> search_hand_configs(const HapticScene& box, const std::vector<HandConfig>& grid, int threads) {
    // the identification of each distinct (rate, mass scale), then every configuration
    std::vector<std::size_t> first_of(grid.size());
    std::vector<std::size_t> distinct;
    for (std::size_t i = 0; i < grid.size(); ++i) {
        std::size_t j = 0;
        while (j < distinct.size() &&
               !(grid[distinct[j]].dt_s == grid[i].dt_s && grid[distinct[j]].mass_scale == grid[i].mass_scale))
            ++j;
        if (j == distinct.size()) distinct.push_back(i);
        first_of[i] = j;
    }
    std::vector<std::pair<std::array<double, 3>, bool>> pairs(distinct.size());
    parallel_for(distinct.size(), threads, [&](std::size_t j) { pairs[j] = identify_pairs(box, grid[distinct[j]]); });
    std::vector<SearchOutcome> out(grid.size());
    parallel_for(grid.size(), threads, [&](std::size_t i) {
        out[i] = evaluate_hand_config(box, grid[i]);
        std::tie(out[i].k_c, out[i].pairs_match) = pairs[first_of[i]];
    });
    return out;
}

const SearchOutcome* best_outcome(const std::vector<SearchOutcome>& outcomes) {
    const SearchOutcome* best = nullptr;
    for (const SearchOutcome& o : outcomes)
        if (o.passes() && (!best || o.separation > best->separation)) best = &o;
    return best;
}

}  // namespace oph::haptics
