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
                          "force_err_N", "residual",    "reference_residual", "energy_drift"};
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
        f << c.scenario << "," << coupling_name(c.coupling) << "," << c.iterations << "," << c.substeps << ","
          << c.particles << "," << row.projections() << "," << g(row.time_us) << "," << g(row.time_min_us) << ","
          << g(row.vertex_rms_mm) << "," << g(row.vertex_max_mm) << "," << g(row.force_err_N) << ","
          << g(row.residual_m) << "," << g(row.reference_residual_m) << "," << g(row.energy_drift_J) << "\n";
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
            r.config.coupling = parse_coupling(cells[1]);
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
         "precision, many substeps, Richardson-extrapolated in n_s); time is the physics step (OP step with the\n"
         "coupling, blend, BVH refit), the median over rounds of each run's median step, rounds in shuffled order.\n"
         "`n_s x substeps` names a setting. Definitions: docs/notes/study.md.\n\n";

    // ---- the answer ----
    f << "## At equal cost: n_s = P with 1 substep, or 1 iteration with P substeps?\n\n";
    f << "| scenario | coupling | P | time P x 1 (us) | time 1 x P (us) | vertex RMS P x 1 (mm) | vertex RMS 1 x P (mm) "
         "| force err P x 1 (N) | force err 1 x P (N) | smaller vertex error |\n|---|---|---|---|---|---|---|---|---|---|\n";
    const std::vector<EqualCost> pairs = equal_cost_pairs(r);
    for (const EqualCost& e : pairs) {
        std::snprintf(line, sizeof line, "| %s | %s | %d | %.4g | %.4g | %.3g | %.3g | %.3g | %.3g | %s |\n",
                      e.scenario.c_str(), coupling_name(e.coupling), e.projections, e.iterations->time_us,
                      e.substeps->time_us, e.iterations->vertex_rms_mm, e.substeps->vertex_rms_mm,
                      e.iterations->force_err_N, e.substeps->force_err_N,
                      ratio_text(e.iterations->vertex_rms_mm, e.substeps->vertex_rms_mm).c_str());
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
                      coupling_name(e.coupling), e.projections, e.substeps->time_us, e.substeps->vertex_rms_mm, at);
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
        f << "- **" << gr.scenario << ", " << coupling_name(gr.coupling) << "**: ";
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
    f << "## References\n\n| scenario | coupling | particles | n_s (and 2 n_s) | substeps | step (us) | residual (m) "
         "| extrapolation correction (mm) |\n|---|---|---|---|---|---|---|---|\n";
    for (const ReferenceInfo& ref : r.references) {
        std::snprintf(line, sizeof line, "| %s | %s | %d | %d, %d | %d | %.4g | %.3g | %.3g |\n",
                      ref.config.scenario.c_str(), coupling_name(ref.config.coupling), ref.config.particles,
                      ref.config.iterations, 2 * ref.config.iterations, ref.config.substeps, ref.time_us,
                      ref.residual_m, ref.correction_mm);
        f << line;
    }
    f << "\n";

    // ---- particles ----
    f << "## Particle counts (haptic constraint; errors against each count's own reference)\n\n"
         "| scenario | particles | setting | time (us) | vertex RMS (mm) | force err (N) | residual (m) |\n"
         "|---|---|---|---|---|---|---|\n";
    for (const Group& gr : groups_of(r)) {
        bool several = false;
        for (const Group& o : groups_of(r))
            several = several || (o.scenario == gr.scenario && o.coupling == gr.coupling && o.particles != gr.particles);
        if (!several) continue;
        for (const Row* row : pareto_rows(r, gr.scenario, gr.coupling, gr.particles)) {
            std::snprintf(line, sizeof line, "| %s | %d | %s (front) | %.4g | %.3g | %.3g | %.3g |\n",
                          gr.scenario.c_str(), gr.particles, setting(*row).c_str(), row->time_us,
                          row->vertex_rms_mm, row->force_err_N, row->residual_m);
            f << line;
        }
    }
    f << "\n";

    // ---- everything ----
    f << "## Every configuration\n\n| scenario | coupling | n_s | substeps | particles | time (us) | vertex RMS (mm) "
         "| vertex max (mm) | force err (N) | residual (m) | energy drift (J) |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const Row& row : r.rows) {
        const Config& c = row.config;
        std::snprintf(line, sizeof line, "| %s | %s | %d | %d | %d | %.4g | %.3g | %.3g | %.3g | %.3g | %.3g |\n",
                      c.scenario.c_str(), coupling_name(c.coupling), c.iterations, c.substeps, c.particles,
                      row.time_us, row.vertex_rms_mm, row.vertex_max_mm, row.force_err_N, row.residual_m,
                      row.energy_drift_J);
        f << line;
    }
    if (!f) throw std::runtime_error(path + ": write failed");
}

namespace {

// One panel: every setting of a scenario, coupling and particle count (grey), the
// iterations series (1 substep), the substeps series (n_s 1) and the Pareto front.
report::Image panel(const StudyResult& r, const Group& gr, const std::vector<Group>& extra_counts) {
    report::PlotSpec p;
    p.title = gr.scenario + ", " + coupling_name(gr.coupling) + ", " + std::to_string(gr.particles) + " particles";
    p.x_label = "time per step (us)";
    p.y_label = "vertex RMS error (mm)";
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
        all.y.push_back(row.vertex_rms_mm);
        if (c.substeps == 1) {
            its.x.push_back(row.time_us);
            its.y.push_back(row.vertex_rms_mm);
        }
        if (c.iterations == 1) {
            subs.x.push_back(row.time_us);
            subs.y.push_back(row.vertex_rms_mm);
        }
    }
    report::Series front{"Pareto front", {}, {}, report::Color{0, 0, 0}};
    front.markers = true;
    front.marker_radius = 4.0;
    front.line_width = 1.2;
    for (const Row* row : pareto_rows(r, gr.scenario, gr.coupling, gr.particles)) {
        front.x.push_back(row->time_us);
        front.y.push_back(row->vertex_rms_mm);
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
            parts.y.push_back(row->vertex_rms_mm);
            if (parts.label.size() > 10) parts.label += ',';
            parts.label += std::to_string(c.particles);
        }
        parts.label += " (n_s " + std::to_string(it) + ")";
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
        row.push_back(panel(r, gr, extra));
        if (row.size() == 3) {
            rows.push_back(report::stack_horizontally(row));
            row.clear();
        }
    }
    if (!row.empty()) rows.push_back(report::stack_horizontally(row));
    if (rows.empty()) throw std::runtime_error(path + ": no rows to plot");
    report::write_png(report::stack_vertically(rows), path);
}

}  // namespace oph::study
