// Engine benchmarks: Deform (the OP step) and Blend, separately, per 10 ms step.
//   build/oph_bench_engine --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "engine/blend.hpp"
#include "engine/scenes.hpp"
#include "engine/step.hpp"

namespace oph {
namespace {

// Plain OP (no gravity, no anchors) on a built-in scene's object, gently squashed so the
// solver has work to do, and kept deforming by re-squashing every 100 steps.
struct Bench {
    Model model;
    State state;
    Workspace workspace;
    Surface surface;
    static ObjectDesc plain(ObjectDesc d) {
        d.effects = {};
        d.fixed_regions.clear();
        return d;
    }
    explicit Bench(const ObjectDesc& d) : model(build_model(plain(d))) {
        state = make_rest_state(model);
        workspace.resize_for(model);
        surface = make_surface(model);
    }
    void disturb() {
        for (std::size_t i = 0; i < state.position_m.size(); ++i)
            state.position_m[i].y() = model.rest_position_m[i].y() * 0.8;
    }
};

ObjectDesc box(int iterations) {
    ObjectDesc d = builtin_scene("paper-box").objects.at(0);
    d.solver.iterations = iterations;
    return d;
}

ObjectDesc bunny(int particles) {
    ObjectDesc d = builtin_scene("bunny").objects.at(0);
    d.placement.particles = particles;
    if (particles > 400) {
        // the full-resolution bunny with an interior lattice offers enough candidates
        d.surface = load_asset_mesh("meshes/bunny.obj");
        fit_mesh(d.surface, 0.08, Vec3::Zero());
        d.placement.interior_cells = particles > 2000 ? 42 : 18;
    }
    return d;
}

void run_deform(benchmark::State& st, const ObjectDesc& d) {
    Bench b(d);
    long k = 0;
    for (auto _ : st) {
        if (++k % 100 == 0) {
            st.PauseTiming();
            b.disturb();
            st.ResumeTiming();
        }
        step(b.model, b.state, b.workspace);
        benchmark::ClobberMemory();
    }
    st.counters["particles"] = b.model.num_particles();
    st.counters["ns_per_particle"] = benchmark::Counter(
        static_cast<double>(st.iterations()) * b.model.num_particles(),
        benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void run_blend(benchmark::State& st, const ObjectDesc& d) {
    Bench b(d);
    b.disturb();
    for (int s = 0; s < 5; ++s) step(b.model, b.state, b.workspace);
    for (auto _ : st) {
        blend(b.model, b.state, b.surface);
        benchmark::ClobberMemory();
    }
    st.counters["vertices"] = b.model.num_vertices();
}

void BM_BoxDeform(benchmark::State& st) { run_deform(st, box(static_cast<int>(st.range(0)))); }
void BM_BoxBlend(benchmark::State& st) { run_blend(st, box(10)); }
void BM_BunnyDeform(benchmark::State& st) { run_deform(st, bunny(static_cast<int>(st.range(0)))); }
void BM_BunnyBlend(benchmark::State& st) { run_blend(st, bunny(static_cast<int>(st.range(0)))); }

BENCHMARK(BM_BoxDeform)->ArgName("ns")->Arg(1)->Arg(2)->Arg(4)->Arg(8)->Arg(10)->Arg(16)->Arg(32)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_BoxBlend)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_BunnyDeform)->ArgName("particles")->Arg(80)->Arg(1000)->Arg(10000)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_BunnyBlend)->ArgName("particles")->Arg(80)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace oph

BENCHMARK_MAIN();
