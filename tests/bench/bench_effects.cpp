// What each effect costs: the same object (the paper box, 25 particles, n_s = 10) with no
// optional effect, then with each one added, then with all. "none" must match the plain OP
// step of bench_engine.cpp (BM_BoxDeform/ns:10 there is the same object and settings).
#include <benchmark/benchmark.h>

#include "engine/world.hpp"

namespace oph {
namespace {

enum EffectSet { kNone, kGravity, kDamping, kPlane, kSphere, kAnchors, kAll };

ObjectDesc with_effects(int set) {
    ObjectDesc d = find_scene("paper-box").objects.at(0);
    d.effects = {};
    d.fixed_regions.clear();
    const bool all = set == kAll;
    if (set == kGravity || all) d.effects.accelerations.push_back({});
    if (set == kDamping || all) d.effects.dampings.push_back({1.0});
    if (set == kPlane || all) d.effects.planes.push_back({Vec3::UnitY(), -0.001, 0.5});
    if (set == kSphere || all) d.effects.spheres.push_back({Vec3(0.0, 0.03, 0.0), 0.005, 0.2});
    if (set == kAnchors || all) d.fixed_regions.push_back({Vec3::UnitY(), 1e-4});
    return d;
}

void BM_EffectCost(benchmark::State& st) {
    const Model model = build_model(with_effects(static_cast<int>(st.range(0))));
    State state = make_rest_state(model);
    Workspace w;
    w.resize_for(model);
    long k = 0;
    for (auto _ : st) {
        if (++k % 100 == 0) {  // keep it deforming, as bench_engine.cpp does
            st.PauseTiming();
            for (std::size_t i = 0; i < state.position_m.size(); ++i)
                state.position_m[i].y() = model.rest_position_m[i].y() * 0.8;
            st.ResumeTiming();
        }
        step(model, state, w);
        benchmark::ClobberMemory();
    }
}

BENCHMARK(BM_EffectCost)->ArgName("effects")
    ->Arg(kNone)->Arg(kGravity)->Arg(kDamping)->Arg(kPlane)->Arg(kSphere)->Arg(kAnchors)->Arg(kAll)
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace oph
