#include "app/cli/experiment_report.hpp"

#include <cmath>
#include <cstdio>

namespace oph::cli {

std::string k_c_text(const haptics::Identification& id) {
    char buf[64];
    std::snprintf(buf, sizeof buf, id.saturated ? "%.3g (saturated)" : "%.3g", id.k_c);
    return buf;
}

std::string p2p_text(double p2p_N, haptics::PressState state) {
    if (state == haptics::PressState::Diverged) return "diverged";
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.3g N (%s)", p2p_N, to_string(state));
    return buf;
}

std::string sensitivity_markdown(const std::vector<haptics::SensitivityRow>& rows) {
    std::string md =
        "| s | dt (ms) | K met by force-based (N/m) | m_eff (g) | loop gain g at k_f 300 | k_c at k_f 100 / 200 / 300 | "
        "model's k_c | force-based press: p2p in the hold (state) at k_f 100 / 200 / 300 |\n"
        "|---|---|---|---|---|---|---|---|\n";
    for (const haptics::SensitivityRow& r : rows) {
        std::string kc, pred, p2p;
        for (std::size_t k = 0; k < r.ids.size(); ++k) {
            const haptics::Identification& id = r.ids[k];
            const char* sep = k ? " / " : "";
            char buf[64];
            kc += sep + k_c_text(id);
            std::snprintf(buf, sizeof buf, "%s%.3g", sep, id.k_c_predicted);
            pred += buf;
            p2p += sep + p2p_text(id.force_p2p_N, id.force_state);
        }
        char line[768];
        std::snprintf(line, sizeof line, "| %g | %g | %.4g | %.3g | %.3g | %s | %s | %s |\n", r.mass_scale, 1e3 * r.dt_s,
                      r.K_N_per_m, 1e3 * r.m_eff_kg, r.loop_gain, kc.c_str(), pred.c_str(), p2p.c_str());
        md += line;
    }
    return md;
}

Json sensitivity_json(const std::vector<haptics::SensitivityRow>& rows) {
    Json out = Json::array();
    for (const haptics::SensitivityRow& r : rows) {
        Json j;
        j["mass_scale"] = json_number(r.mass_scale);
        j["dt_s"] = json_number(r.dt_s);
        j["K_N_per_m"] = json_number(r.K_N_per_m);
        j["loop_gain"] = json_number(r.loop_gain);
        Json kc = Json::array(), pred = Json::array(), p2p = Json::array(), state = Json::array(),
             saturated = Json::array(), gains = Json::array();
        for (std::size_t k = 0; k < r.ids.size(); ++k) {
            const haptics::Identification& id = r.ids[k];
            kc.push_back(json_number(id.k_c));
            pred.push_back(json_number(id.k_c_predicted));
            p2p.push_back(json_number(id.force_state == haptics::PressState::Diverged ? std::nan("") : id.force_p2p_N));
            state.push_back(to_string(id.force_state));
            saturated.push_back(id.saturated);
            gains.push_back(json_number(haptics::loop_gain(id.k_f_N_per_m, r.dt_s, r.m_eff_kg)));
        }
        j["k_c"] = kc;
        j["k_c_predicted"] = pred;
        j["force_p2p_N"] = p2p;
        j["force_state"] = state;
        j["saturated"] = saturated;
        j["m_eff_kg"] = json_number(r.m_eff_kg);
        j["loop_gains"] = gains;
        out.push_back(j);
    }
    return out;
}

std::string search_markdown(const std::vector<haptics::SearchOutcome>& outcomes) {
    std::string md =
        "| physics (Hz) | s | k_c at 100 / 200 / 300 N/m | hand mass (kg) | hand k (N/m) | hand zeta | force-based p2p: k_f 100 / 200 / 300, then k 0.4 / 0.3 | "
        "haptic constraint p2p, same order | grows with k_f | grows as k falls | force-based chatters at k 0.3 | constraint steady | separation | passes |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const haptics::SearchOutcome& o : outcomes) {
        std::string f, c;
        for (std::size_t k = 0; k < o.force_p2p_N.size(); ++k) {
            f += (k ? " / " : "") + p2p_text(o.force_p2p_N[k], o.force_state[k]);
            c += (k ? " / " : "") + p2p_text(o.constraint_p2p_N[k], o.constraint_state[k]);
        }
        char line[1024];
        char kc[96];
        std::snprintf(kc, sizeof kc, "%.3g / %.3g / %.3g%s", o.k_c[0], o.k_c[1], o.k_c[2], o.pairs_match ? "" : " (not the paper's)");
        std::snprintf(line, sizeof line, "| %.0f | %g | %s | %g | %g | %g | %s | %s | %s | %s | %s | %s | %.3g | %s |\n",
                      1.0 / o.config.dt_s, o.config.mass_scale, kc, o.config.hand.mass_kg, o.config.hand.stiffness_N_per_m, o.config.hand.damping_ratio,
                      f.c_str(), c.c_str(), o.force_grows_with_k_f ? "yes" : "no",
                      o.force_grows_as_stiffness_falls ? "yes" : "no", o.force_oscillates ? "yes" : "no",
                      o.constraint_steady ? "yes" : "no", o.separation, o.passes() ? "**yes**" : "no");
        md += line;
    }
    return md;
}

Json search_json(const std::vector<haptics::SearchOutcome>& outcomes) {
    Json out = Json::array();
    for (const haptics::SearchOutcome& o : outcomes) {
        Json j;
        j["physics_rate_hz"] = json_number(1.0 / o.config.dt_s);
        j["mass_scale"] = json_number(o.config.mass_scale);
        j["hand_mass_kg"] = json_number(o.config.hand.mass_kg);
        j["hand_stiffness_N_per_m"] = json_number(o.config.hand.stiffness_N_per_m);
        j["hand_damping_ratio"] = json_number(o.config.hand.damping_ratio);
        Json f = Json::array(), fs = Json::array(), c = Json::array(), cs = Json::array();
        for (std::size_t k = 0; k < o.force_p2p_N.size(); ++k) {
            f.push_back(json_number(o.force_state[k] == haptics::PressState::Diverged ? std::nan("") : o.force_p2p_N[k]));
            fs.push_back(to_string(o.force_state[k]));
            c.push_back(json_number(o.constraint_state[k] == haptics::PressState::Diverged ? std::nan("") : o.constraint_p2p_N[k]));
            cs.push_back(to_string(o.constraint_state[k]));
        }
        j["force_p2p_N"] = f;
        j["force_state"] = fs;
        j["constraint_p2p_N"] = c;
        j["constraint_state"] = cs;
        j["force_grows_with_k_f"] = o.force_grows_with_k_f;
        j["force_grows_as_stiffness_falls"] = o.force_grows_as_stiffness_falls;
        j["force_oscillates"] = o.force_oscillates;
        j["k_c"] = {json_number(o.k_c[0]), json_number(o.k_c[1]), json_number(o.k_c[2])};
        j["pairs_match"] = o.pairs_match;
        j["constraint_steady"] = o.constraint_steady;
        j["separation"] = json_number(o.separation);
        j["passes"] = o.passes();
        out.push_back(j);
    }
    return out;
}

}  // namespace oph::cli
