#include "app/study/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "app/report/plot.hpp"

namespace oph::study {

namespace {

const char* kColumns[] = {"scenario",  "coupling",      "iterations",    "substeps",    "particles",
                          "projections", "time_us",     "time_min_us",   "vertex_rms_mm", "vertex_max_mm",
                          "force_err_N", "residual",    "reference_residual", "energy_drift",
                          "diverged", "common_rms_mm", "common_max_mm", "common_force_err_N", "torque_err_Nm"};
constexpr int kNumColumns = static_cast<int>(sizeof kColumns / sizeof kColumns[0]);

std::string g(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.6g", v);
    return b;
}

std::vector<std::string> split(const std::string& line) {
    std::vector<std::string> out;
    std::string cell;
    std::istringstream in(line);
    while (std::getline(in, cell, ',')) out.push_back(cell);
    if (!line.empty() && line.back() == ',') out.push_back("");
    return out;
}

}  // namespace

std::string csv_header() {
    std::string h;
    for (int c = 0; c < kNumColumns; ++c) {
        if (c) h += ',';
        h += kColumns[c];
    }
    return h;
}

void write_csv(const StudyResult& r, const std::string& path) {
    std::ofstream f(path);
    if (!f) throw std::runtime_error(path + ": cannot write");
    f << csv_header() << "\n";
    for (const Row& row : r.rows) {
        const Config& c = row.config;
        f << c.scenario << "," << to_string(c.coupling) << "," << c.iterations << "," << c.substeps << ","
          << c.particles << "," << row.projections() << "," << g(row.time_us) << "," << g(row.time_min_us) << ","
          << g(row.vertex_rms_mm) << "," << g(row.vertex_max_mm) << "," << g(row.force_err_N) << ","
          << g(row.residual_m) << "," << g(row.reference_residual_m) << "," << g(row.energy_drift_J) << ","
          << (row.diverged ? 1 : 0) << "," << g(row.common_rms_mm) << "," << g(row.common_max_mm) << ","
          << g(row.common_force_err_N) << "," << g(row.torque_err_Nm) << "\n";
    }
    if (!f) throw std::runtime_error(path + ": write failed");
}

std::vector<Row> read_csv(const std::string& path) {
    std::ifstream f(path);
    if (!f) throw std::runtime_error(path + ": cannot read");
    std::string line;
    if (!std::getline(f, line) || line != csv_header())
        throw std::runtime_error(path + ":1: header is not '" + csv_header() + "'");
    std::vector<Row> rows;
    for (int n = 2; std::getline(f, line); ++n) {
        if (line.empty()) continue;
        const std::vector<std::string> cells = split(line);
        const std::string where = path + ":" + std::to_string(n);
        if (static_cast<int>(cells.size()) != kNumColumns)
            throw std::runtime_error(where + ": " + std::to_string(cells.size()) + " columns, expected " +
                                     std::to_string(kNumColumns));
        auto num = [&](int c) {
            char* end = nullptr;
            const double v = std::strtod(cells[c].c_str(), &end);
            if (cells[c].empty() || *end != '\0')
                throw std::runtime_error(where + ": " + kColumns[c] + " = '" + cells[c] + "': not a number");
            return v;
        };
        auto whole = [&](int c) {
            const double v = num(c);
            if (v != std::floor(v) || v < 0 || v > 1e9)
                throw std::runtime_error(where + ": " + kColumns[c] + " = '" + cells[c] + "': not a count");
            return static_cast<int>(v);
        };
        Row r;
        r.config.scenario = cells[0];
        try {
            r.config.coupling = haptics::coupling_kind_of(cells[1]);
        } catch (const std::invalid_argument& e) {
            throw std::runtime_error(where + ": " + e.what());
        }
        r.config.iterations = whole(2);
        r.config.substeps = whole(3);
        r.config.particles = whole(4);
        if (whole(5) != r.projections())
            throw std::runtime_error(where + ": projections = " + cells[5] + ": not iterations x substeps");
        r.time_us = num(6);
        r.time_min_us = num(7);
        r.vertex_rms_mm = num(8);
        r.vertex_max_mm = num(9);
        r.force_err_N = num(10);
        r.residual_m = num(11);
        r.reference_residual_m = num(12);
        r.energy_drift_J = num(13);
        const int diverged = whole(14);
        if (diverged > 1) throw std::runtime_error(where + ": diverged = " + cells[14] + ": expected 0 or 1");
        r.diverged = diverged == 1;
        r.common_rms_mm = num(15);
        r.common_max_mm = num(16);
        r.common_force_err_N = num(17);
        r.torque_err_Nm = num(18);
        rows.push_back(r);
    }
    return rows;
}

namespace {

int own_particles(const StudyResult& r, const std::string& scenario) {
    // the first row of a scenario carries its own (first) particle count
    for (const Row& row : r.rows)
        if (row.config.scenario == scenario) return row.config.particles;
    return 0;
}

const Row* find_row(const StudyResult& r, const std::string& s, CouplingDesc::Kind k, int p, int it, int sub) {
    for (const Row& row : r.rows)
        if (row.config.scenario == s && row.config.coupling == k && row.config.particles == p &&
            row.config.iterations == it && row.config.substeps == sub)
            return &row;
    return nullptr;
}

struct Group {
    std::string scenario;
    CouplingDesc::Kind coupling;
    int particles;
};

std::vector<Group> groups_of(const StudyResult& r) {
    std::vector<Group> out;
    for (const Row& row : r.rows) {
        bool seen = false;
        for (const Group& gr : out)
            seen = seen || (gr.scenario == row.config.scenario && gr.coupling == row.config.coupling &&
                            gr.particles == row.config.particles);
        if (!seen) out.push_back({row.config.scenario, row.config.coupling, row.config.particles});
    }
    return out;
}

// Groups of the particle series (rows with common errors), by scenario then count.
std::vector<Group> particle_groups(const StudyResult& r) {
    std::vector<Group> out;
    for (const Group& gr : groups_of(r))
        for (const Row& row : r.rows)
            if (row.config.scenario == gr.scenario && row.config.coupling == gr.coupling &&
                row.config.particles == gr.particles && std::isfinite(row.common_rms_mm)) {
                out.push_back(gr);
                break;
            }
    std::stable_sort(out.begin(), out.end(), [](const Group& a, const Group& b) {
        return a.scenario != b.scenario ? a.scenario < b.scenario : a.particles < b.particles;
    });
    return out;
}

// The settings the particle table lists for each count: n_s = substeps (1x1, 2x2, ...)
// and the sweep's largest n_s at 1 substep and at the most substeps.
bool particle_setting(const StudyResult& r, const Config& c) {
    const int it_hi = *std::max_element(r.spec.iterations.begin(), r.spec.iterations.end());
    const int sub_hi = *std::max_element(r.spec.substeps.begin(), r.spec.substeps.end());
    return c.iterations == c.substeps || (c.iterations == it_hi && (c.substeps == 1 || c.substeps == sub_hi));
}

}  // namespace

std::vector<EqualCost> equal_cost_pairs(const StudyResult& r) {
    std::vector<EqualCost> out;
    for (const Group& gr : groups_of(r)) {
        if (gr.particles != own_particles(r, gr.scenario)) continue;
        for (int P : r.spec.substeps) {
            if (P < 2) continue;
            const Row* a = find_row(r, gr.scenario, gr.coupling, gr.particles, P, 1);
            const Row* b = find_row(r, gr.scenario, gr.coupling, gr.particles, 1, P);
            if (a && b) out.push_back({gr.scenario, gr.coupling, P, a, b});
        }
    }
    return out;
}

double error_at_time(const StudyResult& r, const std::string& s, CouplingDesc::Kind k, int p, bool iterations_series,
                     double time_us) {
    std::vector<std::pair<double, double>> pts;  // (time, error) of the series, sorted by time
    for (const Row& row : r.rows) {
        const Config& c = row.config;
        if (c.scenario != s || c.coupling != k || c.particles != p) continue;
        if (iterations_series ? c.substeps != 1 : c.iterations != 1) continue;
        pts.push_back({row.time_us, row.vertex_rms_mm});
    }
    std::sort(pts.begin(), pts.end());
    for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
        const auto [t0, e0] = pts[i];
        const auto [t1, e1] = pts[i + 1];
        if (time_us < t0 || time_us > t1 || !(t0 > 0.0 && t1 > t0 && e0 > 0.0 && e1 > 0.0)) continue;
        const double a = std::log(time_us / t0) / std::log(t1 / t0);  // log-log interpolation
        return std::exp((1.0 - a) * std::log(e0) + a * std::log(e1));
    }
    return std::nan("");
}

std::vector<const Row*> pareto_rows(const StudyResult& r, const std::string& s, CouplingDesc::Kind k, int p) {
    std::vector<const Row*> rows;
    std::vector<double> x, y;
    for (const Row& row : r.rows)
        if (row.config.scenario == s && row.config.coupling == k && row.config.particles == p) {
            rows.push_back(&row);
            x.push_back(row.time_us);
            y.push_back(row.vertex_rms_mm);
        }
    std::vector<const Row*> out;
    for (std::size_t i : report::pareto_front(x, y)) out.push_back(rows[i]);
    return out;
}

namespace {

std::string setting(const Row& r) {
    return std::to_string(r.config.iterations) + "x" + std::to_string(r.config.substeps);
}

std::string ratio_text(double a, double b) {
    char t[64];
    if (a >= b) std::snprintf(t, sizeof t, "substeps %.3gx smaller", a / b);
    else std::snprintf(t, sizeof t, "iterations %.3gx smaller", b / a);
    return t;
}

std::string diverged_text(const Row& iterations, const Row& substeps) {
    if (iterations.diverged && substeps.diverged) return " (both diverged)";
    if (iterations.diverged) return " (P x 1 diverged)";
    if (substeps.diverged) return " (1 x P diverged)";
    return "";
}

}  // namespace

void write_markdown(const StudyResult& r, const std::string& command, const std::string& path) {
    std::ofstream f(path);
    if (!f) throw std::runtime_error(path + ": cannot write");
    char line[1024];
    f << "# What accuracy costs in time\n\n";
    f << "Command: `" << command << "` (" << r.rows.size() << " configurations, " << r.references.size()
      << " references, " << r.spec.timing_rounds << " timing rounds, ";
    std::snprintf(line, sizeof line, "%.0f s wall", r.wall_s);
    f << line << ").\n\n";
    f << "Errors are against each scenario's converged reference (same coupling and particle count, double\n"
         "precision, Richardson-extrapolated in n_s (from n and 2n) at S/4, S/2 and S substeps, then in the step\n"
         "at the order those three levels show; see References). The particle counts are also compared with one\n"
         "common fine reference, the highest count swept (see Particle counts). Time is the physics step (OP step\n"
         "with the coupling, blend, BVH refit), the median over rounds of each run's median step, rounds in\n"
         "shuffled order. `n_s x substeps` names a setting; a run marked diverged ended further from the\n"
         "reference than the object's own size. Definitions: README.md, \"What accuracy costs in time\".\n\n";

    // ---- the answer ----
    f << "## At equal cost: n_s = P with 1 substep, or 1 iteration with P substeps?\n\n";
    f << "| scenario | coupling | P | time P x 1 (us) | time 1 x P (us) | vertex RMS P x 1 (mm) | vertex RMS 1 x P (mm) "
         "| force err P x 1 (N) | force err 1 x P (N) | smaller vertex error |\n|---|---|---|---|---|---|---|---|---|---|\n";
    const std::vector<EqualCost> pairs = equal_cost_pairs(r);
    for (const EqualCost& e : pairs) {
        std::snprintf(line, sizeof line, "| %s | %s | %d | %.4g | %.4g | %.3g | %.3g | %.3g | %.3g | %s |\n",
                      e.scenario.c_str(), to_string(e.coupling), e.projections, e.iterations->time_us,
                      e.substeps->time_us, e.iterations->vertex_rms_mm, e.substeps->vertex_rms_mm,
                      e.iterations->force_err_N, e.substeps->force_err_N,
                      (ratio_text(e.iterations->vertex_rms_mm, e.substeps->vertex_rms_mm) +
                       diverged_text(*e.iterations, *e.substeps))
                          .c_str());
        f << line;
    }
    f << "\n";
    f << "Equal time (the series' measured times differ from their projection counts): the vertex error of\n"
         "the iterations series (1 substep) interpolated, log-log, at the time of each substeps-series\n"
         "point (n_s 1), where the iterations series spans that time.\n\n"
         "| scenario | coupling | 1 x P | time (us) | vertex RMS 1 x P (mm) | iterations series at that time (mm) |\n"
         "|---|---|---|---|---|---|\n";
    for (const EqualCost& e : pairs) {
        const double at = error_at_time(r, e.scenario, e.coupling, e.substeps->config.particles, true,
                                        e.substeps->time_us);
        if (!std::isfinite(at)) continue;
        std::snprintf(line, sizeof line, "| %s | %s | 1 x %d | %.4g | %.3g | %.3g |\n", e.scenario.c_str(),
                      to_string(e.coupling), e.projections, e.substeps->time_us, e.substeps->vertex_rms_mm, at);
        f << line;
    }
    f << "\n";
    // verdict per scenario and coupling: which knob wins at the largest P, and the front
    f << "### Verdict\n\n";
    for (const Group& gr : groups_of(r)) {
        if (gr.particles != own_particles(r, gr.scenario)) continue;
        int wins_sub = 0, wins_it = 0;
        const EqualCost* last = nullptr;
        for (const EqualCost& e : pairs)
            if (e.scenario == gr.scenario && e.coupling == gr.coupling) {
                (e.substeps->vertex_rms_mm < e.iterations->vertex_rms_mm ? wins_sub : wins_it)++;
                last = &e;
            }
        const std::vector<const Row*> front = pareto_rows(r, gr.scenario, gr.coupling, gr.particles);
        int front_sub = 0, front_it = 0;
        std::string names;
        for (const Row* row : front) {
            if (row->config.substeps > row->config.iterations) ++front_sub;
            if (row->config.iterations > row->config.substeps) ++front_it;
            if (!names.empty()) names += ", ";
            names += setting(*row);
        }
        f << "- **" << gr.scenario << ", " << to_string(gr.coupling) << "**: ";
        if (last) {
            std::snprintf(line, sizeof line,
                          "substeps give the smaller vertex error in %d of %d equal-cost pairs, iterations in %d; "
                          "at P = %d: %.3g mm with %d x 1 (%.4g us) against %.3g mm with 1 x %d (%.4g us). ",
                          wins_sub, wins_sub + wins_it, wins_it, last->projections, last->iterations->vertex_rms_mm,
                          last->projections, last->iterations->time_us, last->substeps->vertex_rms_mm,
                          last->projections, last->substeps->time_us);
            f << line;
        }
        f << "Pareto front (vertex RMS against time): " << names << " (" << front_sub << " with more substeps than "
          << "iterations, " << front_it << " with more iterations).\n";
    }
    f << "\n";

    // ---- references ----
    f << "## References\n\nEach: n_s extrapolated from n and 2n at S/4, S/2 and S substeps; the observed order p in\n"
         "the step h = dt/S is log2(|R(S/2) - R(S/4)| / |R(S) - R(S/2)|) (surface RMS), and the reference is\n"
         "R(S) + (R(S) - R(S/2)) / (2^p - 1) where p >= 1; where p < 1 the levels do not converge in the step\n"
         "and R(S) is kept, uncertain by about its last level change |R(S) - R(S/2)| (errors near that size are\n"
         "not resolved). The corrections are the RMS sizes of the two extrapolations.\n\n"
         "| scenario | coupling | particles | n_s (and 2 n_s) | substeps S | step at 2n, S (us) | residual (m) "
         "| n_s correction (mm) | order p in h | last level change (mm) | step correction (mm) |\n"
         "|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const ReferenceInfo& ref : r.references) {
        std::snprintf(line, sizeof line,
                      "| %s | %s | %d%s | %d, %d | %d | %.4g | %.3g | %.3g | %.3g%s | %.3g | %.3g |\n",
                      ref.config.scenario.c_str(), to_string(ref.config.coupling), ref.config.particles,
                      ref.common ? " (common)" : "", ref.config.iterations, 2 * ref.config.iterations,
                      ref.config.substeps, ref.time_us, ref.residual_m, ref.correction_mm, ref.order_h,
                      ref.converged_in_step ? "" : " (not converged)", ref.level_change_mm, ref.step_correction_mm);
        f << line;
    }
    f << "\n";

    // ---- particles ----
    f << "## Particle counts (against one common fine reference)\n\n"
         "Every count's surface (all counts share the surface mesh) is compared with the converged reference at\n"
         "the highest count swept, marked (common) under References: the error includes what the particle count\n"
         "costs. The highest count's own error is then only its n_s and substeps error. Setting: n_s x substeps.\n\n"
         "| scenario | coupling | particles | setting | time (us) | vertex RMS (mm) | vertex max (mm) | force err (N) "
         "| own-count vertex RMS (mm) |\n|---|---|---|---|---|---|---|---|---|\n";
    for (const Group& gr : particle_groups(r)) {
        for (const Row& row : r.rows) {
            const Config& c = row.config;
            if (c.scenario != gr.scenario || c.coupling != gr.coupling || c.particles != gr.particles) continue;
            if (!std::isfinite(row.common_rms_mm) || !particle_setting(r, c)) continue;
            std::snprintf(line, sizeof line, "| %s | %s | %d | %s | %.4g | %.3g | %.3g | %.3g | %.3g |\n",
                          gr.scenario.c_str(), to_string(gr.coupling), gr.particles, setting(row).c_str(),
                          row.time_us, row.common_rms_mm, row.common_max_mm, row.common_force_err_N,
                          row.vertex_rms_mm);
            f << line;
        }
    }
    f << "\n";

    // ---- everything ----
    f << "## Every configuration\n\n| scenario | coupling | n_s | substeps | particles | time (us) | vertex RMS (mm) "
         "| vertex max (mm) | force err (N) | torque err (N m) | residual (m) | energy drift (J) | diverged |\n"
         "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const Row& row : r.rows) {
        const Config& c = row.config;
        std::snprintf(line, sizeof line,
                      "| %s | %s | %d | %d | %d | %.4g | %.3g | %.3g | %.3g | %.3g | %.3g | %.3g | %s |\n",
                      c.scenario.c_str(), to_string(c.coupling), c.iterations, c.substeps, c.particles,
                      row.time_us, row.vertex_rms_mm, row.vertex_max_mm, row.force_err_N, row.torque_err_Nm,
                      row.residual_m, row.energy_drift_J, row.diverged ? "yes" : "");
        f << line;
    }
    if (!f) throw std::runtime_error(path + ": write failed");
}

namespace {

// One panel: every setting of a scenario, coupling and particle count (grey), the
// iterations series (1 substep), the substeps series (n_s 1) and the Pareto front.
enum class Metric { Vertex, Force };

double metric_of(const Row& row, Metric m) { return m == Metric::Vertex ? row.vertex_rms_mm : row.force_err_N; }
// The particle series' value: against the common fine reference where the row has one.
double common_metric_of(const Row& row, Metric m) {
    const double v = m == Metric::Vertex ? row.common_rms_mm : row.common_force_err_N;
    return std::isfinite(v) ? v : metric_of(row, m);
}

report::Image panel(const StudyResult& r, const Group& gr, const std::vector<Group>& extra_counts, Metric m) {
    report::PlotSpec p;
    p.title = gr.scenario + ", " + to_string(gr.coupling) + ", " + std::to_string(gr.particles) + " particles";
    p.x_label = "time per step (us)";
    p.y_label = m == Metric::Vertex ? "vertex RMS error (mm)" : "device force error (N, RMS)";
    p.log_x = p.log_y = true;
    p.width = 620;
    p.height = 440;
    p.text_scale = 1;
    report::Series all{"all n_s x substeps", {}, {}, report::Color{170, 170, 170}};
    all.line = false;
    all.markers = true;
    all.marker_radius = 2.0;
    const auto [it_lo, it_hi] = std::minmax_element(r.spec.iterations.begin(), r.spec.iterations.end());
    const auto [sub_lo, sub_hi] = std::minmax_element(r.spec.substeps.begin(), r.spec.substeps.end());
    report::Series its{"n_s " + std::to_string(*it_lo) + ".." + std::to_string(*it_hi) + ", 1 substep", {}, {},
                       report::palette(0)};
    its.markers = true;
    report::Series subs{"substeps " + std::to_string(*sub_lo) + ".." + std::to_string(*sub_hi) + ", n_s 1", {}, {},
                        report::palette(1)};
    subs.markers = true;
    for (const Row& row : r.rows) {
        const Config& c = row.config;
        if (c.scenario != gr.scenario || c.coupling != gr.coupling || c.particles != gr.particles) continue;
        all.x.push_back(row.time_us);
        all.y.push_back(metric_of(row, m));
        if (c.substeps == 1) {
            its.x.push_back(row.time_us);
            its.y.push_back(metric_of(row, m));
        }
        if (c.iterations == 1) {
            subs.x.push_back(row.time_us);
            subs.y.push_back(metric_of(row, m));
        }
    }
    report::Series front{"Pareto front", {}, {}, report::Color{0, 0, 0}};
    front.markers = true;
    front.marker_radius = 4.0;
    front.line_width = 1.2;
    {
        std::vector<double> x, y;
        for (const Row& row : r.rows)
            if (row.config.scenario == gr.scenario && row.config.coupling == gr.coupling &&
                row.config.particles == gr.particles) {
                x.push_back(row.time_us);
                y.push_back(metric_of(row, m));
            }
        for (std::size_t i : report::pareto_front(x, y)) {
            front.x.push_back(x[i]);
            front.y.push_back(y[i]);
        }
    }
    p.series = {all, its, subs};
    // the particle knob: one point per count at the iteration count nearest 8, 1 substep
    if (!extra_counts.empty()) {
        int it = r.spec.iterations.front();
        for (int v : r.spec.iterations)
            if (std::abs(v - 8) < std::abs(it - 8)) it = v;
        report::Series parts{"particles " , {}, {}, report::palette(2)};
        parts.markers = true;
        std::vector<Group> counts = extra_counts;
        counts.push_back(gr);
        std::sort(counts.begin(), counts.end(), [](const Group& a, const Group& b) { return a.particles < b.particles; });
        for (const Group& c : counts) {
            const Row* row = find_row(r, c.scenario, c.coupling, c.particles, it, 1);
            if (!row) continue;
            parts.x.push_back(row->time_us);
            parts.y.push_back(common_metric_of(*row, m));
            if (parts.label.size() > 10) parts.label += ',';
            parts.label += std::to_string(c.particles);
        }
        parts.label += " (n_s " + std::to_string(it) + ", vs " + std::to_string(counts.back().particles) + ")";
        p.series.push_back(parts);
    }
    p.series.push_back(front);
    return report::render_plot(p);
}

}  // namespace

void write_plot(const StudyResult& r, const std::string& path) {
    const std::vector<Group> groups = groups_of(r);
    std::vector<report::Image> rows;
    std::vector<report::Image> row;
    std::vector<std::string> done;
    for (const Group& gr : groups) {
        if (gr.particles != own_particles(r, gr.scenario)) continue;
        std::vector<Group> extra;
        for (const Group& o : groups)
            if (o.scenario == gr.scenario && o.coupling == gr.coupling && o.particles != gr.particles) extra.push_back(o);
        // left: vertex error; right: device force error (coupled scenarios only)
        row.push_back(panel(r, gr, extra, Metric::Vertex));
        if (find_scenario(gr.scenario).coupled()) row.push_back(panel(r, gr, extra, Metric::Force));
        rows.push_back(report::stack_horizontally(row));
        row.clear();
    }
    if (rows.empty()) throw std::runtime_error(path + ": no rows to plot");
    report::write_png(report::stack_vertically(rows), path);
}

}  // namespace oph::study
