// `bench`: the benchmark report (app/bench/bench_cases.hpp): the headline cases in one
// process, interleaved in rounds, each call timed alone; medians, p99 and each target's ratio.
#include <cstdio>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "app/bench/bench_cases.hpp"
#include "app/cli/commands.hpp"
#include "app/cli/json_output.hpp"
#include "app/cli/options.hpp"
#include "engine/simd_path.hpp"

namespace oph::cli {

namespace {

const char* kBenchAbout =
    "Runs the headline cases (bunny_step: Deform + Blend of the default bunny; particles_10000;\n"
    "full_bunny_step and big_scene: the bunny-full and bunny-dense scenes, 1,839 and 117,570\n"
    "vertices; tick_full_bunny: the whole 1 kHz tick on the bunny-full scene, sliding in\n"
    "contact on its deforming back, the physics step untimed between ticks; tick_ear_full_bunny:\n"
    "that tick round the ear's tip; tool16_tick_full_bunny: the back's tick with a 6-DOF tool of\n"
    "16 spheres, whose ratio to tick_full_bunny is what the extra degrees cost;\n"
    "proxy_full_bunny: the proxy's part of the 3-DOF tick alone; refit_full_bunny) in one\n"
    "process: in each round every case runs its calls, each timed alone, so the cases see the\n"
    "same machine. Prints each case's median and p99 (us), its target (median, or p99 for the\n"
    "tick; proxy_full_bunny has none) and the ratio to it (<= 1 meets it). The physics\n"
    "cases run once per SIMD path this CPU supports (scalar, sse2, avx2, avx512), interleaved,\n"
    "with each path's median speed-up over sse2; the haptic cases have one path ('default').\n"
    "'simd' is the path the step uses (OPH_SIMD forces one). Timings are noisy: compare within\n"
    "a run. --json: one object {simd, widest_simd, rounds, results: [{case, path, median_us,\n"
    "p99_us, target_us?, target_on?, target_ratio?, samples, speedup_vs_sse2?}]}.\n"
    "docs/benchmarks.md.";

struct BenchOptions {
    bool quick = false;
    bool json = false;
    long long rounds = 0;  ///< 0: 20, or 5 with --quick
};

int run_bench(const BenchOptions& o) {
    std::vector<bench::BenchCase> cases = bench::headline_cases(o.quick);
    const int rounds = o.rounds > 0 ? static_cast<int>(o.rounds) : (o.quick ? 5 : 20);
    const std::vector<bench::BenchResult> results = bench::run_cases(cases, rounds);
    const std::string simd = simd_path_name(default_simd_path());
    const std::string widest = simd_path_name(widest_simd_path());
    if (o.json) {
        Json j;
        j["simd"] = simd;
        j["widest_simd"] = widest;
        j["rounds"] = rounds;
        Json list = Json::array();
        for (const bench::BenchResult& r : results) {
            Json e;
            e["case"] = r.name;
            e["path"] = r.path;
            e["median_us"] = json_number(r.median_us);
            e["p99_us"] = json_number(r.p99_us);
            if (r.target_us > 0.0) {  // a case with no target (proxy_full_bunny) has none of these
                e["target_us"] = json_number(r.target_us);
                e["target_on"] = r.target_is_p99 ? "p99" : "median";
                e["target_ratio"] = json_number(r.target_ratio());
            }
            e["samples"] = r.samples;
            const double speedup = bench::speedup_over(results, r, "sse2");
            if (speedup > 0.0) e["speedup_vs_sse2"] = json_number(speedup);
            list.push_back(e);
        }
        j["results"] = list;
        print_json(j);
        return 0;
    }
    std::printf("bench: %d rounds; simd: %s (the app's and the step's default; this CPU's widest: %s)\n", rounds,
                simd.c_str(), widest.c_str());
    std::printf("%-22s %-8s %12s %12s %14s %7s %10s %8s\n", "case", "path", "median us", "p99 us", "target us", "ratio",
                "vs sse2", "samples");
    for (const bench::BenchResult& r : results) {
        const double speedup = bench::speedup_over(results, r, "sse2");
        char vs[16] = "-";
        if (speedup > 0.0) std::snprintf(vs, sizeof vs, "%.2fx", speedup);
        if (r.target_us > 0.0)
            std::printf("%-22s %-8s %12.2f %12.2f %9.0f %-4s %7.2f %10s %8ld\n", r.name.c_str(), r.path.c_str(),
                        r.median_us, r.p99_us, r.target_us, r.target_is_p99 ? "p99" : "med", r.target_ratio(), vs,
                        r.samples);
        else
            std::printf("%-22s %-8s %12.2f %12.2f %14s %7s %10s %8ld\n", r.name.c_str(), r.path.c_str(), r.median_us,
                        r.p99_us, "-", "-", vs, r.samples);
    }
    for (std::size_t i = 0; i < results.size(); ++i)  // each case's workload once
        if (i == 0 || results[i].name != results[i - 1].name)
            std::printf("  %s: %s\n", results[i].name.c_str(), results[i].what.c_str());
    return 0;
}

}  // namespace

void add_bench(CLI::App& app, int& status) {
    auto o = std::make_shared<BenchOptions>();
    CLI::App* s = app.add_subcommand("bench", "the benchmark report: the headline cases timed side by side in one run");
    s->add_flag("--quick", o->quick, "smaller rounds (a few seconds)");
    s->add_flag("--json", o->json, "print one JSON object instead of the table");
    s->add_option("--rounds", o->rounds, "rounds (default 20, or 5 with --quick)")->type_name("N")->check(integer_in(1, 10000));
    s->footer(kBenchAbout);
    s->callback([o, &status] { status = run_bench(*o); });
}

}  // namespace oph::cli
