// `experiment paper`: the paper's evaluation (method.md section 6) reproduced headless:
// the k_c identification, test 1 (increasing k_f) and test 2 (decreasing stiffness), with
// a CSV per run at the haptic rate, one PNG per figure of the paper (2-5) and a summary.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <sstream>
#include <string>
#include <vector>

#include "app/cli/commands.hpp"
#include "app/cli/json_output.hpp"
#include "app/cli/options.hpp"
#include "app/report/plot.hpp"
#include "app/experiment/paper_experiment.hpp"

namespace oph::cli {
namespace {

namespace fs = std::filesystem;
using haptics::PressRun;
using haptics::PressSpec;

std::string run_name(const std::string& test, const PressSpec& s) {
    std::ostringstream o;
    o << test << "_" << to_string(s.coupling) << "_kf" << s.k_f_N_per_m << "_k" << s.stiffness;
    return o.str();
}

void write_csv(const PressRun& run, const std::string& path) {
    std::ofstream f(path);
    if (!f) throw std::runtime_error(path + ": cannot write");
    f << "time_s,device_y_m,proxy_y_m,particle_y_m,force_y_N\n";
    for (const haptics::TickRecord& r : run.records)
        f << r.time_s << "," << r.device_m.y() << "," << r.proxy_m.y() << "," << r.particle_m.y() << ","
          << r.force_N.y() << "\n";
}

// A paper-style figure: force (y) of every run on top, positions below.
void write_figure(const std::vector<const PressRun*>& runs, const std::vector<std::string>& labels,
                  const std::string& title, const std::string& path) {
    report::PlotSpec force;
    force.title = title;
    force.x_label = "time (s)";
    force.y_label = "force y (N)";
    force.height = 380;
    report::PlotSpec pos;
    pos.x_label = "time (s)";
    pos.y_label = "y (mm)";
    pos.height = 420;
    // the box's scale: from 25 mm below the press's start to 10 mm above it, so a diverging
    // run (the force-based proxy thrown metres away) leaves the frame instead of flattening
    // every other curve; the title says when that happened
    double start_y_mm = 0.0;
    bool left_frame = false;
    if (!runs.empty() && !runs.front()->records.empty()) start_y_mm = 1e3 * runs.front()->records.front().device_m.y();
    pos.y_range = report::AxisRange{start_y_mm - 25.0, start_y_mm + 10.0};
    for (std::size_t k = 0; k < runs.size(); ++k) {
        report::Series f{labels[k], {}, {}, report::palette(k)};
        report::Series dev{labels[k] + " device", {}, {}, report::palette(k)};
        report::Series prox{labels[k] + " proxy", {}, {}, report::palette(k)};
        report::Series part{labels[k] + " particle", {}, {}, report::palette(k)};
        dev.line_width = 1.0;
        prox.line_width = 2.2;
        part.line_width = 1.0;
        part.markers = false;
        for (std::size_t i = 0; i < runs[k]->records.size(); i += 2) {
            const haptics::TickRecord& r = runs[k]->records[i];
            f.x.push_back(r.time_s);
            f.y.push_back(r.force_N.y());
            dev.x.push_back(r.time_s);
            dev.y.push_back(1e3 * r.device_m.y());
            prox.x.push_back(r.time_s);
            prox.y.push_back(1e3 * r.proxy_m.y());
            part.x.push_back(r.time_s);
            part.y.push_back(1e3 * r.particle_m.y());
            for (double y : {r.proxy_m.y(), r.particle_m.y()})
                if (1e3 * y < pos.y_range->lo || 1e3 * y > pos.y_range->hi) left_frame = true;
        }
        force.series.push_back(f);
        pos.series.push_back(dev);
        pos.series.push_back(prox);
        pos.series.push_back(part);
    }
    if (left_frame) pos.title = "proxy or particle left this frame: the coupling diverged";
    report::write_png(report::stack_vertically({report::render_plot(force), report::render_plot(pos)}), path);
}


const char* kExperimentAbout =
    "Runs the paper's evaluation on the paper-box scene (method.md section 6):\n"
    "  identification: for k_f = 100, 200, 300 N/m, the k_c whose static equilibrium\n"
    "                  depth equals the force-based one (the paper: 0.075, 0.15, 0.225)\n"
    "  test 1:         press, hold, release with each published (k_f, k_c) pair, both\n"
    "                  couplings\n"
    "  test 2:         k_f = 300 N/m with stiffness 0.5, 0.4, 0.3, both couplings\n"
    "Writes DIR/<run>.csv (time_s, device_y_m, proxy_y_m, particle_y_m, force_y_N at the\n"
    "haptic rate), DIR/fig2.png .. fig5.png (the paper's figures 2-5), DIR/summary.md and\n"
    "DIR/summary.json (one object; identification: k_f, k_c, k_c_per_iteration, paper_k_c,\n"
    "h_f_m, h_c_m, force_static_N, h_f_dynamic_m, object_stiffness_N_per_m,\n"
    "paper_implied_stiffness_N_per_m, saturated, converged, matched, note; runs: test,\n"
    "coupling, k_f, k_c, stiffness, p2p_force_N, zeta, passivity_J, max_penetration_m,\n"
    "pop_through; a number that is not finite is null).";

Json identification_json(const haptics::Identification& id) {
    Json j;
    j["k_f"] = json_number(id.k_f_N_per_m);
    j["k_c"] = json_number(id.k_c);
    j["paper_k_c"] = json_number(id.paper_k_c);
    j["h_f_m"] = json_number(id.depth_force_m);
    j["h_c_m"] = json_number(id.depth_constraint_m);
    j["force_static_N"] = json_number(id.force_force_N);
    j["h_f_dynamic_m"] = json_number(id.dynamic_depth_force_m);
    j["object_stiffness_N_per_m"] = json_number(id.object_stiffness_N_per_m());
    j["paper_implied_stiffness_N_per_m"] = json_number(id.paper_implied_stiffness_N_per_m());
    j["k_c_per_iteration"] = json_number(id.k_c_per_iteration);
    j["saturated"] = id.saturated;
    j["converged"] = id.converged;
    j["matched"] = id.matched;
    j["note"] = haptics::identification_note(id);
    return j;
}

Json run_json(const std::string& test, const PressRun& r) {
    const haptics::RunMetrics& m = r.metrics;
    Json j;
    j["test"] = test;
    j["coupling"] = to_string(r.spec.coupling);
    j["k_f"] = json_number(r.spec.k_f_N_per_m);
    j["k_c"] = json_number(r.spec.k_c);
    j["stiffness"] = json_number(r.spec.stiffness);
    j["p2p_force_N"] = json_number(m.p2p_force_N);
    j["zeta"] = json_number(m.zeta);
    j["passivity_J"] = json_number(m.passivity_J);
    j["max_penetration_m"] = json_number(m.max_penetration_m);
    j["pop_through"] = m.pop_through;
    return j;
}

struct ExperimentOptions {
    std::string out;
    std::string scene = "paper-box";
};

int run_paper(const ExperimentOptions& o) {
    if (o.out.empty()) throw UsageError("--out DIR is required");
    const fs::path out = o.out;
    fs::create_directories(out);
    const haptics::HapticScene scene = haptics::find_haptic_scene(o.scene);

    const double paper_kf[3] = {100.0, 200.0, 300.0};
    const double paper_kc[3] = {0.075, 0.15, 0.225};
    PressSpec base;
    std::vector<haptics::Identification> ids;
    std::printf("identification (static equilibrium, device held %.1f mm below the top, stiffness %.2f):\n",
                1e3 * base.depth_m, base.stiffness);
    const char* id_header =
        "| k_f (N/m) | k_c ours | k_c' ours (per iteration) | k_c paper | h_f static (mm) | h_c (mm) | F_f static (N) | K seen by force-based (N/m) | K the paper's pair implies (N/m) | h_f dynamic mean (mm) | note |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|\n";
    std::string id_table = id_header;
    for (int k = 0; k < 3; ++k) {
        ids.push_back(haptics::identify_k_c(scene, paper_kf[k], paper_kc[k], base));
        const auto& id = ids.back();
        char line[512];
        std::snprintf(line, sizeof line, "| %.0f | %.7f | %.4f | %.3f | %.3f | %.3f | %.4f | %.2f | %.0f | %.3f | %s |\n",
                      id.k_f_N_per_m, id.k_c, id.k_c_per_iteration, id.paper_k_c, 1e3 * id.depth_force_m,
                      1e3 * id.depth_constraint_m, id.force_force_N, id.object_stiffness_N_per_m(),
                      id.paper_implied_stiffness_N_per_m(), 1e3 * id.dynamic_depth_force_m,
                      haptics::identification_note(id).c_str());
        id_table += line;
    }
    std::printf("%s", id_table.c_str());

    std::vector<PressRun> runs;
    std::vector<std::string> tests;
    for (int k = 0; k < 3; ++k)
        for (auto kind : {CouplingDesc::Kind::ForceBased, CouplingDesc::Kind::HapticConstraint}) {
            PressSpec s = base;
            s.coupling = kind;
            s.k_f_N_per_m = paper_kf[k];
            s.k_c = paper_kc[k];  // the published pairs (ours are printed above)
            runs.push_back(haptics::run_press(scene, s));
            tests.push_back("test1");
        }
    for (double stiffness : {0.5, 0.4, 0.3})
        for (auto kind : {CouplingDesc::Kind::ForceBased, CouplingDesc::Kind::HapticConstraint}) {
            PressSpec s = base;
            s.coupling = kind;
            s.k_f_N_per_m = 300.0;
            s.k_c = paper_kc[2];
            s.stiffness = stiffness;
            runs.push_back(haptics::run_press(scene, s));
            tests.push_back("test2");
        }

    std::ofstream md(out / "summary.md");
    md << "## Identification\n\n" << id_table << "\n## Runs\n\n";
    md << "| test | coupling | k_f (N/m) | k_c | stiffness | p2p force (N) | zeta | passivity (J) | max penetration (m) | pop-through |\n";
    md << "|---|---|---|---|---|---|---|---|---|---|\n";
    Json summary;
    summary["identification"] = Json::array();
    for (const haptics::Identification& id : ids) summary["identification"].push_back(identification_json(id));
    summary["runs"] = Json::array();
    std::printf("runs:\n");
    for (std::size_t k = 0; k < runs.size(); ++k) {
        const PressRun& r = runs[k];
        const haptics::RunMetrics& m = r.metrics;
        write_csv(r, (out / (run_name(tests[k], r.spec) + ".csv")).string());
        char line[512];
        std::snprintf(line, sizeof line, "| %s | %s | %.0f | %.4f | %.2f | %.4g | %.3f | %.3g | %.3g | %d |\n",
                      tests[k].c_str(), to_string(r.spec.coupling), r.spec.k_f_N_per_m,
                      r.spec.coupling == CouplingDesc::Kind::HapticConstraint ? r.spec.k_c : 0.0, r.spec.stiffness,
                      m.p2p_force_N, m.zeta, m.passivity_J, m.max_penetration_m, m.pop_through);
        md << line;
        std::printf("  %s", line);
        summary["runs"].push_back(run_json(tests[k], r));
    }
    std::ofstream js(out / "summary.json");
    js << json_text(summary, 2) << "\n";
    if (!js) throw std::runtime_error((out / "summary.json").string() + ": cannot write");

    auto pick = [&](const std::string& test, CouplingDesc::Kind kind) {
        std::vector<const PressRun*> v;
        std::vector<std::string> labels;
        for (std::size_t k = 0; k < runs.size(); ++k)
            if (tests[k] == test && runs[k].spec.coupling == kind) {
                v.push_back(&runs[k]);
                char l[64];
                if (test == "test1") std::snprintf(l, sizeof l, "kf %.0f", runs[k].spec.k_f_N_per_m);
                else std::snprintf(l, sizeof l, "k %.1f", runs[k].spec.stiffness);
                labels.push_back(l);
            }
        return std::make_pair(v, labels);
    };
    const auto f2 = pick("test1", CouplingDesc::Kind::ForceBased);
    write_figure(f2.first, f2.second, "Fig. 2: force-based coupling, increasing k_f", (out / "fig2.png").string());
    const auto f3 = pick("test1", CouplingDesc::Kind::HapticConstraint);
    write_figure(f3.first, f3.second, "Fig. 3: haptic constraint, increasing k_f", (out / "fig3.png").string());
    const auto f4 = pick("test2", CouplingDesc::Kind::ForceBased);
    write_figure(f4.first, f4.second, "Fig. 4: force-based, k_f 300 N/m, decreasing stiffness", (out / "fig4.png").string());
    const auto f5 = pick("test2", CouplingDesc::Kind::HapticConstraint);
    write_figure(f5.first, f5.second, "Fig. 5: haptic constraint, k_f 300 N/m, decreasing stiffness", (out / "fig5.png").string());
    std::printf("wrote %s/{*.csv, fig2..fig5.png, summary.md, summary.json}\n", out.string().c_str());
    return 0;
}

}  // namespace

void add_experiment(CLI::App& app, int& status) {
    CLI::App* experiment = app.add_subcommand("experiment", "the paper's evaluation: 'experiment paper --out DIR'");
    experiment->require_subcommand(0, 1);
    experiment->callback([experiment] {
        if (experiment->get_subcommands().empty())
            throw UsageError("expected 'experiment paper --out DIR' (the only experiment so far)");
    });
    auto o = std::make_shared<ExperimentOptions>();
    CLI::App* paper = experiment->add_subcommand("paper", "the k_c identification, test 1 and test 2 of the paper");
    paper->add_option("--out", o->out, "the directory for the CSVs, figures and summaries (required)")->type_name("DIR");
    paper->add_option("--scene", o->scene, "a shipped scene's name or a scene file (.toml)")
        ->type_name("NAME|FILE")
        ->capture_default_str();
    paper->footer(kExperimentAbout);
    paper->callback([o, &status] { status = run_paper(*o); });
}

}  // namespace oph::cli
