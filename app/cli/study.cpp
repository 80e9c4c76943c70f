// `study`: what accuracy costs in time (issue 7, method.md section 8). Sweeps n_s,
// substeps, particle counts and couplings on the named scenarios, compares each with a
// converged reference and writes study.csv, study.md and study.png.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/cli/commands.hpp"
#include "app/cli/options.hpp"
#include "app/study/report.hpp"

namespace oph::cli {
namespace {

namespace fs = std::filesystem;

// A scenario by its name or by its scene's name ("bunny" -> "bunny-poke").
std::string scenario_name(const std::string& name) {
    for (const study::Scenario& s : study::builtin_scenarios())
        if (s.name == name || s.scene == name) return s.name;
    std::string known;
    for (const study::Scenario& s : study::builtin_scenarios()) {
        if (!known.empty()) known += ", ";
        known += s.name;
    }
    throw UsageError("--scene " + name + ": unknown scenario (known: " + known + ", or their scenes' names)");
}

// A bar of 40 cells, redrawn in place on stderr.
void progress_bar(int done, int total, const std::string& what) {
    const int width = 40;
    const int filled = total > 0 ? done * width / total : width;
    std::string bar(static_cast<std::size_t>(filled), '#');
    bar.resize(width, '.');
    std::fprintf(stderr, "\r[%s] %4d/%-4d %-48.48s", bar.c_str(), done, total, what.c_str());
    if (done == total) std::fprintf(stderr, "\n");
    std::fflush(stderr);
}

const char* kStudyAbout =
    "What accuracy costs in time. On each scenario (paper-box-press, bunny-poke, bar-sag,\n"
    "paper-box-capsule: the box pressed by a 6-DOF capsule; default all four; the scene names\n"
    "paper-box, bunny also work), sweeps n_s = 1..64,\n"
    "substeps 1..16, the couplings force, constraint and xpbd, and for the bunny 40, 80,\n"
    "160 and 320 particles; compares each with a converged reference (many substeps,\n"
    "Richardson-extrapolated in n_s and in the step, double precision); times each physics step as the\n"
    "median over N interleaved rounds (default 5; --quick: 3).\n"
    "Writes DIR/study.csv (scenario, coupling, iterations, substeps, particles, projections,\n"
    "time_us, time_min_us, vertex_rms_mm, vertex_max_mm, force_err_N, residual [m],\n"
    "reference_residual [m], energy_drift [J], diverged, common_rms_mm, common_max_mm,\n"
    "common_force_err_N: the particle series against the highest count's reference,\n"
    "torque_err_Nm: a 6-DOF tool's torque error, 0 otherwise),\n"
    "DIR/study.md (the equal-cost answer, the references, every row) and DIR/study.png\n"
    "(vertex and force error against step time, log scales).\n"
    "--scene repeats; a scenario named twice runs once. --out is checked before the sweep.";

struct StudyOptions {
    std::optional<std::string> out;
    std::vector<std::string> scenes;  ///< scenario names (a scene's name is rewritten to its scenario's)
    bool quick = false;
    std::optional<long long> rounds;  ///< default the spec's: 5, or 3 with --quick
};

int run_study_command(const StudyOptions& o) {
    if (!o.out) throw UsageError("--out DIR is required");
    std::vector<std::string> scenes;  // each once, in the order first named
    for (const std::string& s : o.scenes)
        if (std::find(scenes.begin(), scenes.end(), s) == scenes.end()) scenes.push_back(s);
    study::SweepSpec spec = o.quick ? study::quick_spec() : study::full_spec();
    if (!scenes.empty()) spec.scenarios = scenes;
    if (o.rounds) spec.timing_rounds = static_cast<int>(*o.rounds);
    if (const std::string p = study::spec_problem(spec); !p.empty()) throw UsageError(p);
    const fs::path out = writable_dir(*o.out);

    std::string command = "op-haptics-cli study --out " + out.string();
    for (const std::string& s : scenes) command += " --scene " + s;
    if (o.quick) command += " --quick";
    if (o.rounds) command += " --rounds " + std::to_string(*o.rounds);

    const study::StudyResult result = study::run_study(spec, progress_bar);
    // the table first: a plot that fails to write does not lose the run's numbers
    study::write_csv(result, (out / "study.csv").string());
    std::printf("wrote %s\n", (out / "study.csv").string().c_str());
    study::write_markdown(result, command, (out / "study.md").string());
    study::write_plot(result, (out / "study.png").string());
    std::printf("%zu configurations, %zu references in %.1f s\n", result.rows.size(), result.references.size(),
                result.wall_s);
    for (const study::EqualCost& e : study::equal_cost_pairs(result))
        std::printf("  %-16s %-10s P %2d: %2dx1 %9.4g mm %9.1f us | 1x%-2d %9.4g mm %9.1f us\n", e.scenario.c_str(),
                    to_string(e.coupling), e.projections, e.projections, e.iterations->vertex_rms_mm,
                    e.iterations->time_us, e.projections, e.substeps->vertex_rms_mm, e.substeps->time_us);
    std::printf("wrote %s/{study.csv, study.md, study.png}\n", out.string().c_str());
    return 0;
}

}  // namespace

void add_study(CLI::App& app, int& status) {
    auto o = std::make_shared<StudyOptions>();
    CLI::App* s = app.add_subcommand("study", "what accuracy costs in time: 'study --out DIR [--scene S ...] [--quick]'");
    s->add_option("--out", o->out, "the directory for study.csv, study.md and study.png (required)")->type_name("DIR");
    s->add_option("--scene", o->scenes, "a scenario, or its scene's name; repeats (default: all four)")
        ->type_name("S")
        ->transform(rewritten_by(scenario_name, ""));
    s->add_flag("--quick", o->quick, "n_s 1, 4, 16; substeps 1, 4, 16; bunny at 80 and 40; lighter references");
    s->add_option("--rounds", o->rounds, "interleaved timing rounds per configuration (default 5; --quick: 3)")
        ->type_name("N")
        ->check(integer_in(1, 100));
    s->footer(kStudyAbout);
    s->callback([o, &status] { status = run_study_command(*o); });
}

}  // namespace oph::cli
