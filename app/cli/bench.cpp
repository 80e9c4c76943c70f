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

namespace oph::cli {

namespace {

const char* kBenchAbout =
    "Runs the headline cases (bunny_step: Deform + Blend of the default bunny; particles_10000;\n"
    "tick_full_bunny: a proxy tick on the full bunny in contact on a moving surface;\n"
    "refit_full_bunny) in one process: in each round every case runs its calls, each timed\n"
    "alone, so the cases see the same machine. Prints each case's median and p99 (us), its\n"
    "target (median, or p99 for the tick) and the ratio to it (<= 1 meets it). Each case\n"
    "names its kernel path: today one per case ('default', the x86-64 baseline's SSE2\n"
    "pairs); 'simd' says the widest this CPU offers. Timings are noisy: compare within a run.\n"
    "--json: one object {simd, rounds, results: [{case, path, median_us, p99_us, target_us,\n"
    "target_on, target_ratio, samples}]}. docs/benchmarks.md.";

struct BenchOptions {
    bool quick = false;
    bool json = false;
    long long rounds = 0;  ///< 0: 20, or 5 with --quick
};

int run_bench(const BenchOptions& o) {
    std::vector<bench::BenchCase> cases = bench::headline_cases(o.quick);
    const int rounds = o.rounds > 0 ? static_cast<int>(o.rounds) : (o.quick ? 5 : 20);
    const std::vector<bench::BenchResult> results = bench::run_cases(cases, rounds);
    const std::string simd = bench::widest_simd();
    if (o.json) {
        Json j;
        j["simd"] = simd;
        j["rounds"] = rounds;
        Json list = Json::array();
        for (const bench::BenchResult& r : results) {
            Json e;
            e["case"] = r.name;
            e["path"] = r.path;
            e["median_us"] = json_number(r.median_us);
            e["p99_us"] = json_number(r.p99_us);
            e["target_us"] = json_number(r.target_us);
            e["target_on"] = r.target_is_p99 ? "p99" : "median";
            e["target_ratio"] = json_number(r.target_ratio());
            e["samples"] = r.samples;
            list.push_back(e);
        }
        j["results"] = list;
        print_json(j);
        return 0;
    }
    std::printf("bench: %d rounds; simd: %s (this CPU's widest); every case on its one path\n", rounds, simd.c_str());
    std::printf("%-18s %-8s %12s %12s %14s %7s %8s\n", "case", "path", "median us", "p99 us", "target us", "ratio", "samples");
    for (const bench::BenchResult& r : results)
        std::printf("%-18s %-8s %12.2f %12.2f %9.0f %-4s %7.2f %8ld\n", r.name.c_str(), r.path.c_str(), r.median_us, r.p99_us,
                    r.target_us, r.target_is_p99 ? "p99" : "med", r.target_ratio(), r.samples);
    for (const bench::BenchResult& r : results) std::printf("  %s: %s\n", r.name.c_str(), r.what.c_str());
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
