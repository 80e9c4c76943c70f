// `experiment paper`: the paper's evaluation (method.md section 6) reproduced headless:
// the k_c identification, test 1 (increasing k_f) and test 2 (decreasing stiffness), with
// a CSV per run at the haptic rate, one PNG per figure of the paper (2-5) and a summary.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "app/cli/commands.hpp"
#include "app/cli/experiment_report.hpp"
#include "app/cli/json_output.hpp"
#include "app/cli/options.hpp"
#include "app/report/plot.hpp"
#include "app/experiment/paper_experiment.hpp"
#include "app/experiment/paper_tests.hpp"
#include "app/experiment/parallel_for.hpp"
#include "haptics/session/session.hpp"
#include "engine/scenes.hpp"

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
    "Runs the paper's evaluation (method.md section 6) on a scene, by default\n"
    "paper-box-calibrated (the paper box with the force-based mass scale and the hand in\n"
    "the loop that `experiment search` found; docs/experiment.md):\n"
    "  sensitivity:    on the paper box under a scripted press, for mass scales s = 1, 3, 6,\n"
    "                  25, 190, 3125 and dt = 10, 1 ms: the K the force-based coupling meets,\n"
    "                  its loop gain, the identified k_c beside the model's, and how the\n"
    "                  force-based press behaved (--no-sensitivity skips it)\n"
    "  identification: for k_f = 100, 200, 300 N/m, the k_c whose static equilibrium depth\n"
    "                  of the particle nearest the contact equals the force-based one (the\n"
    "                  paper: 0.075, 0.15, 0.225)\n"
    "  test 1:         press, hold, release with each published (k_f, k_c) pair, both\n"
    "                  couplings, the scene's device following the press\n"
    "  test 2:         k_f = 300 N/m with stiffness 0.5, 0.4, 0.3, both couplings\n"
    "Writes DIR/<run>.csv (time_s, device_y_m, proxy_y_m, particle_y_m, force_y_N at the\n"
    "haptic rate), DIR/fig2.png .. fig5.png (the paper's figures 2-5), DIR/summary.md (with\n"
    "what reproduces and what does not) and DIR/summary.json (one object: scene, device,\n"
    "reproduced, identification, runs, sensitivity; docs/experiment.md lists every key; a\n"
    "number that is not finite, or the p2p force of a diverged run, is null).";

Json identification_json(const haptics::Identification& id) {
    Json j;
    j["k_f"] = json_number(id.k_f_N_per_m);
    j["k_c"] = json_number(id.k_c);
    j["k_c_predicted"] = json_number(id.k_c_predicted);
    j["paper_k_c"] = json_number(id.paper_k_c);
    j["h_f_m"] = json_number(id.depth_force_m);
    j["h_c_m"] = json_number(id.depth_constraint_m);
    j["proxy_drop_force_m"] = json_number(id.proxy_drop_force_m);
    j["proxy_drop_constraint_m"] = json_number(id.proxy_drop_constraint_m);
    j["force_static_N"] = json_number(id.force_force_N);
    j["h_f_dynamic_m"] = json_number(id.dynamic_depth_force_m);
    j["object_stiffness_N_per_m"] = json_number(id.object_stiffness_N_per_m());
    j["k_effective"] = json_number(id.k_effective);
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
    j["state"] = to_string(r.state);
    j["p2p_force_N"] = json_number(r.oscillation_p2p_N());
    j["mean_hold_force_N"] = json_number(r.mean_hold_force_N);
    j["particle_depth_m"] = json_number(r.particle_depth_m);
    j["zeta"] = json_number(m.zeta);
    j["passivity_J"] = json_number(m.passivity_J);
    j["max_penetration_m"] = json_number(m.max_penetration_m);
    j["pop_through"] = m.pop_through;
    j["max_torque_Nm"] = json_number(m.max_torque_Nm);
    return j;
}

Json verdict_json(const haptics::PaperVerdict& v) {
    Json j;
    j["identification"] = v.identification;
    j["max_k_c_error"] = json_number(v.max_k_c_error);
    j["test1_force_grows"] = v.test1_force_grows;
    j["test1_constraint_steady"] = v.test1_constraint_steady;
    j["test2_force_grows"] = v.test2_force_grows;
    j["test2_constraint_steady"] = v.test2_constraint_steady;
    j["force_diverged"] = v.force_diverged;
    j["test1_ratio"] = json_number(v.test1_ratio);
    j["test2_ratio"] = json_number(v.test2_ratio);
    j["all"] = v.all();
    return j;
}

struct ExperimentOptions {
    std::string out;
    std::string scene = "paper-box-calibrated";
    std::string tool = "sphere";  ///< what presses: sphere (the paper's proxy), capsule or a FILE
    bool sensitivity = true;
    std::vector<double> mass_scales{1, 3, 6, 25, 190, 3125};  ///< the sensitivity study's s
    std::vector<double> dts_s{0.01, 0.001};                   ///< and its physics steps (s)
};

int worker_threads() { return static_cast<int>(std::clamp(std::thread::hardware_concurrency(), 1u, 4u)); }

/// The sensitivity study on the paper's own box (scripted press): Markdown and JSON.
std::pair<std::string, Json> run_sensitivity(const ExperimentOptions& o) {
    const haptics::HapticScene box = haptics::find_haptic_scene("paper-box");
    const std::vector<double>& scales = o.mass_scales;
    const std::vector<double>& dts = o.dts_s;
    std::printf("sensitivity: the paper box under a scripted press, %zu mass scales x %zu steps...\n", scales.size(), dts.size());
    std::fflush(stdout);
    const auto rows = haptics::sensitivity_study(box, scales, dts, PressSpec{}, worker_threads());
    const std::string md = sensitivity_markdown(rows);
    std::printf("%s", md.c_str());
    return {md, sensitivity_json(rows)};
}

std::string identification_table(const std::vector<haptics::Identification>& ids) {
    std::string t =
        "| k_f (N/m) | k_c ours | model's k_c | k_c paper | k_c' ours (per iteration) | h_f particle (mm) | h_c particle (mm) | "
        "proxy drop, force / constraint (mm) | F_f static (N) | K met by force-based (N/m) | k effective | note |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const haptics::Identification& id : ids) {
        char line[768];
        std::snprintf(line, sizeof line, "| %.0f | %.4g | %.4g | %.3f | %.4g | %.3f | %.3f | %.3f / %.3f | %.4f | %.4g | %.3f | %s |\n",
                      id.k_f_N_per_m, id.k_c, id.k_c_predicted, id.paper_k_c, id.k_c_per_iteration, 1e3 * id.depth_force_m,
                      1e3 * id.depth_constraint_m, 1e3 * id.proxy_drop_force_m, 1e3 * id.proxy_drop_constraint_m,
                      id.force_force_N, id.object_stiffness_N_per_m(), id.k_effective, haptics::identification_note(id).c_str());
        t += line;
    }
    return t;
}

std::string run_row(const std::string& test, const PressRun& r) {
    const haptics::RunMetrics& m = r.metrics;
    char line[512];
    std::snprintf(line, sizeof line, "| %s | %s | %.0f | %.4g | %.2f | %s | %.3g | %.3f | %.3f | %.3g | %.3g | %d |\n", test.c_str(),
                  to_string(r.spec.coupling), r.spec.k_f_N_per_m,
                  r.spec.coupling == CouplingDesc::Kind::HapticConstraint ? r.spec.k_c : 0.0, r.spec.stiffness,
                  p2p_text(m.p2p_force_N, r.state).c_str(), r.mean_hold_force_N, 1e3 * r.particle_depth_m, m.zeta,
                  m.passivity_J, m.max_penetration_m, m.pop_through);
    return line;
}

void write_figures(const haptics::PaperTests& t, const fs::path& out) {
    const auto figure = [&](const std::array<PressRun, 3>& runs, bool test1, const std::string& title, const char* file) {
        std::vector<const PressRun*> v;
        std::vector<std::string> labels;
        for (const PressRun& r : runs) {
            v.push_back(&r);
            char l[64];
            if (test1) std::snprintf(l, sizeof l, "kf %.0f", r.spec.k_f_N_per_m);
            else std::snprintf(l, sizeof l, "k %.1f", r.spec.stiffness);
            labels.push_back(l);
        }
        const bool scripted = runs.front().device == "scripted path";
        write_figure(v, labels, title + (scripted ? ", scripted path" : ", hand in the loop"), (out / file).string());
    };
    figure(t.test1_force, true, "Fig. 2: force-based, increasing k_f", "fig2.png");
    figure(t.test1_constraint, true, "Fig. 3: haptic constraint, increasing k_f", "fig3.png");
    figure(t.test2_force, false, "Fig. 4: force-based, k_f 300 N/m, falling stiffness", "fig4.png");
    figure(t.test2_constraint, false, "Fig. 5: haptic constraint, k_f 300 N/m, falling stiffness", "fig5.png");
}

/// Why the scene needs its calibration, with the numbers of this scene: the force-based
/// coupling's loop gain with its mass scale and with the real mass, and the paper's and the
/// authors' later code's facts (method.md 6.1).
std::string configuration_markdown(const haptics::HapticScene& scene) {
    const World world = haptics::make_haptic_world(scene, true);
    const WorldObject& o = world.objects.front();
    const double s = scene.coupling.force_mass_scale, dt = o.model.solver.dt_s;
    const double m_eff = haptics::force_effective_mass_kg(o, haptics::top_of(o.model), s);
    const double g = haptics::loop_gain(300.0, dt, m_eff), g_real = haptics::loop_gain(300.0, dt, m_eff / s);
    char buf[1536];
    std::snprintf(buf, sizeof buf,
                  "- The force-based coupling's mass scale is %g: its prediction moves the contact's particles by "
                  "h^2 F / (%g m). At k_f = 300 N/m and dt = %g ms its explicit loop gain k_f dt^2 / m_eff is %.3g "
                  "(m_eff = %.3g g at the pressed point); with the real mass it would be %.3g, against linear "
                  "divergence at (4 - 3k) / (1 - k) = 5 for k = 0.5.\n"
                  "- Why a scale: with the real 8 g box the force-based coupling meets K ~ 2 N/m, diverges at every "
                  "k_f, and the identification saturates at k_c = 1 (the sensitivity table's first row). The paper's "
                  "pairs imply a contact about 190x heavier. The authors' later public code (Springhead, "
                  "PHOpParticle.h) sets the particle mass to 1 (the real mass commented out), as the paper's "
                  "mass-free pseudo-code v += dt f does, with a velocity damping of 0.05. The paper pressed with a "
                  "SPIDAR-G6 in a person's hand; here the device is the scene's (%s).\n",
                  s, s, 1e3 * dt, g, 1e3 * m_eff, g_real, scene.device.kind.c_str());
    return buf;
}

int run_paper(const ExperimentOptions& o) {
    if (o.out.empty()) throw UsageError("--out DIR is required");
    const auto started = std::chrono::steady_clock::now();
    const fs::path out = o.out;
    fs::create_directories(out);
    const haptics::HapticScene scene = haptics::find_haptic_scene(o.scene);
    PressSpec base;  // the tool is checked before anything runs
    try {
        base.tool = haptics::resolve_tool(o.tool);
    } catch (const SceneError& e) {
        throw UsageError(std::string("--tool: ") + e.what());
    }
    if (const std::string e = haptics::tool_coupling_problem(base.tool, scene.coupling); !e.empty())
        throw UsageError("--tool " + o.tool + ": " + e);
    std::pair<std::string, Json> sensitivity;
    if (o.sensitivity) sensitivity = run_sensitivity(o);

    std::vector<haptics::Identification> ids(3);
    std::printf("identification on %s (static equilibrium, device held %.1f mm below the top, stiffness %.2f, mass scale %g):\n",
                scene.name.c_str(), 1e3 * base.depth_m, base.stiffness, scene.coupling.force_mass_scale);
    std::fflush(stdout);
    haptics::parallel_for(3, worker_threads(), [&](std::size_t k) {
        ids[k] = haptics::identify_k_c(scene, haptics::kPaperKf[k], haptics::kPaperKc[k], base);
    });
    const std::string id_table = identification_table(ids);
    std::printf("%s", id_table.c_str());

    const haptics::PaperTests tests = haptics::run_paper_tests(scene, base);
    const haptics::PaperVerdict verdict = haptics::judge(ids, tests);
    const std::string verdict_md = haptics::verdict_markdown(verdict, ids, tests);

    std::ofstream md(out / "summary.md");
    md << "# The paper's evaluation on " << scene.name << " (device: " << tests.test1_force.front().device
       << "; pressed by: " << base.tool.name << ")\n\n";
    if (!base.tool.three_dof())
        md << "A 6-DOF tool presses, held at the calibration pose (docs/tools.md); the paper's figures are for its "
              "3-DOF sphere, so the verdict below compares this tool's runs with the paper's sphere.\n\n";
    md << "## What reproduces\n\n" << verdict_md << "\n";
    md << "## The configuration, and why\n\n" << configuration_markdown(scene) << "\n";
    md << "## Identification\n\n" << id_table << "\n## Runs\n\n";
    md << "| test | coupling | k_f (N/m) | k_c | stiffness | p2p force in the hold | mean hold force (N) | particle depth (mm) | zeta | passivity (J) | max penetration (m) | pop-through |\n";
    md << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    Json summary;
    summary["scene"] = scene.name;
    summary["device"] = tests.test1_force.front().device;
    summary["tool"] = base.tool.name;
    summary["reproduced"] = verdict_json(verdict);
    summary["identification"] = Json::array();
    for (const haptics::Identification& id : ids) summary["identification"].push_back(identification_json(id));
    summary["runs"] = Json::array();
    std::printf("runs:\n");
    const auto emit = [&](const char* test, const std::array<PressRun, 3>& force, const std::array<PressRun, 3>& constraint) {
        for (std::size_t k = 0; k < 3; ++k)
            for (const PressRun* r : {&force[k], &constraint[k]}) {
                write_csv(*r, (out / (run_name(test, r->spec) + ".csv")).string());
                const std::string row = run_row(test, *r);
                md << row;
                std::printf("  %s", row.c_str());
                summary["runs"].push_back(run_json(test, *r));
            }
    };
    emit("test1", tests.test1_force, tests.test1_constraint);
    emit("test2", tests.test2_force, tests.test2_constraint);
    if (o.sensitivity) {
        md << "\n## Sensitivity (the paper box, scripted press)\n\n" << sensitivity.first;
        summary["sensitivity"] = sensitivity.second;
    }
    if (!md) throw std::runtime_error((out / "summary.md").string() + ": cannot write");
    std::ofstream js(out / "summary.json");
    js << json_text(summary, 2) << "\n";
    if (!js) throw std::runtime_error((out / "summary.json").string() + ": cannot write");
    write_figures(tests, out);
    std::printf("what reproduces:\n%s", verdict_md.c_str());
    std::printf("wrote %s/{*.csv, fig2..fig5.png, summary.md, summary.json} in %.0f s\n", out.string().c_str(),
                std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
    return 0;
}

struct SearchOptions {
    std::string out;
    bool quick = false;
};

int run_search(const SearchOptions& o) {
    if (o.out.empty()) throw UsageError("--out DIR is required");
    const auto started = std::chrono::steady_clock::now();
    const fs::path out = o.out;
    fs::create_directories(out);
    const haptics::HapticScene box = haptics::find_haptic_scene("paper-box");
    std::vector<haptics::HandConfig> grid = haptics::search_grid();
    if (o.quick) grid.resize(std::min<std::size_t>(grid.size(), 3));
    std::printf("hand-in-the-loop search: %zu configurations x 10 presses...\n", grid.size());
    std::fflush(stdout);
    const auto outcomes = haptics::search_hand_configs(box, grid, worker_threads());
    const std::string md = search_markdown(outcomes);
    std::printf("%s", md.c_str());
    const haptics::SearchOutcome* best = haptics::best_outcome(outcomes);
    std::string verdict;
    char buf[256];
    if (best) {
        std::snprintf(buf, sizeof buf, "best: physics %.0f Hz, s %g, hand %g kg, %g N/m, zeta %g (separation %.3g)\n",
                      1.0 / best->config.dt_s, best->config.mass_scale, best->config.hand.mass_kg,
                      best->config.hand.stiffness_N_per_m, best->config.hand.damping_ratio, best->separation);
        verdict = buf;
    } else {
        verdict = "no configuration of the grid passes\n";
    }
    std::printf("%s", verdict.c_str());
    std::printf("wrote %s/{search.md, search.json} in %.0f s\n", out.string().c_str(),
                std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
    std::ofstream smd(out / "search.md");
    smd << md << "\n" << verdict;
    if (!smd) throw std::runtime_error((out / "search.md").string() + ": cannot write");
    Json j;
    j["configurations"] = search_json(outcomes);
    j["best"] = best ? search_json({*best}).front() : Json(nullptr);
    std::ofstream js(out / "search.json");
    js << json_text(j, 2) << "\n";
    if (!js) throw std::runtime_error((out / "search.json").string() + ": cannot write");
    return 0;
}

}  // namespace

void add_experiment(CLI::App& app, int& status) {
    CLI::App* experiment = app.add_subcommand("experiment", "the paper's evaluation: 'experiment paper --out DIR'");
    experiment->require_subcommand(0, 1);
    experiment->callback([experiment] {
        if (experiment->get_subcommands().empty())
            throw UsageError("expected 'experiment paper --out DIR' or 'experiment search --out DIR'");
    });
    auto o = std::make_shared<ExperimentOptions>();
    CLI::App* paper = experiment->add_subcommand("paper", "the k_c identification, test 1 and test 2 of the paper");
    paper->add_option("--out", o->out, "the directory for the CSVs, figures and summaries (required)")->type_name("DIR");
    paper->add_option("--scene", o->scene, "a shipped scene's name or a scene file (.toml)")
        ->type_name("NAME|FILE")
        ->capture_default_str();
    paper->add_option("--tool", o->tool,
                      "what presses: sphere (the paper's 3-DOF proxy), capsule (a 30 mm stylus, 6-DOF) or a tool "
                      "FILE.toml (docs/tools.md); every run of the identification and tests 1-2 (the sensitivity "
                      "study keeps the sphere)")
        ->type_name("TOOL")
        ->capture_default_str();
    paper->add_flag("!--no-sensitivity", o->sensitivity, "skip the sensitivity study (faster; summary.json then has no 'sensitivity')");
    paper->add_option("--mass-scales", o->mass_scales, "the sensitivity study's force-based mass scales s")
        ->check(CLI::Range(1e-6, 1e6))
        ->capture_default_str();
    paper->add_option("--steps", o->dts_s, "the sensitivity study's physics steps (s)")
        ->check(CLI::Range(1e-3, 0.02))
        ->capture_default_str();
    paper->footer(kExperimentAbout);
    paper->callback([o, &status] { status = run_paper(*o); });
    auto so = std::make_shared<SearchOptions>();
    CLI::App* search = experiment->add_subcommand(
        "search", "the hand-in-the-loop search behind paper-box-calibrated (docs/experiment.md, 'The search')");
    search->add_option("--out", so->out, "the directory for search.md and search.json (required)")->type_name("DIR");
    search->add_flag("--quick", so->quick, "only the grid's first 3 configurations (a smoke test)");
    search->callback([so, &status] { status = run_search(*so); });
}

}  // namespace oph::cli
