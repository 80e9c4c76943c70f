// The paper experiment's tables and JSON (experiment.cpp writes them): the sensitivity study
// and the hand-in-the-loop search. One place for their columns.
#pragma once

#include <string>
#include <vector>

#include "app/cli/json_output.hpp"
#include "app/experiment/paper_search.hpp"
#include "app/experiment/paper_sensitivity.hpp"

namespace oph::cli {

/// The sensitivity table in Markdown, one row per (s, dt).
std::string sensitivity_markdown(const std::vector<haptics::SensitivityRow>& rows);
/// summary.json's `sensitivity`: mass_scale, dt_s, K_N_per_m, loop_gain, k_c, k_c_predicted,
/// force_p2p_N (null where diverged), force_state, and saturated, m_eff_kg, loop_gains.
Json sensitivity_json(const std::vector<haptics::SensitivityRow>& rows);

/// The hand-in-the-loop search in Markdown (one row per configuration) and JSON.
std::string search_markdown(const std::vector<haptics::SearchOutcome>& outcomes);
Json search_json(const std::vector<haptics::SearchOutcome>& outcomes);

/// "0.209" or "1 (saturated)"; a p2p force "0.012 N (chatter)" or "diverged".
std::string k_c_text(const haptics::Identification& id);
std::string p2p_text(double p2p_N, haptics::PressState state);

}  // namespace oph::cli
