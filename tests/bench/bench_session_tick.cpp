// The whole haptic tick as the 1 kHz loop runs it (HapticSide::tick: device read, proxy
// update, coupling force, the record's penetration query and contact particle), on the
// default bunny scene (458 vertices, 80 particles) held in a press, with the coupled physics
// step every tenth tick left out of the timing. BM_HapticTick* time the proxy update alone.
//   build/oph_bench_engine --benchmark_filter=HapticSessionTick
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "engine/scenes.hpp"
#include "haptics/session/session.hpp"
#include "haptics/devices/trajectory_device.hpp"
#include "haptics/rt/stats.hpp"

namespace oph::haptics {
namespace {

void BM_HapticSessionTickBunny(benchmark::State& st) {
    World world = make_world(find_scene("bunny"), true);
    PressTiming timing;
    timing.hold_s = 600.0;  // held at depth for as long as the benchmark runs (knots every 1 ms)
    TrajectoryDevice device(make_press_trajectory(top_of(world.objects.at(0).model), 0.005, timing),
                            DeviceCapabilities{});
    SessionSettings ss;
    ss.coupling.kind = CouplingDesc::Kind::HapticConstraint;
    HapticSession session(world, device, ss);
    session.run_lockstep(timing.approach_s + timing.press_s + 0.2);  // into the hold
    const int per_step = session.ticks_per_step();
    long k = std::lround(session.time_s() / session.tick_period_s());
    std::vector<double> us;
    us.reserve(200000);
    int in_contact = 0;
    for (auto _ : st) {
        ++k;
        const auto t0 = std::chrono::steady_clock::now();
        const TickRecord r = session.tick(static_cast<double>(k) * session.tick_period_s());
        const auto t1 = std::chrono::steady_clock::now();
        if (us.size() < us.capacity()) us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
        in_contact += r.contact ? 1 : 0;
        if (k % per_step == 0) {
            st.PauseTiming();
            session.physics_step();
            st.ResumeTiming();
        }
    }
    std::sort(us.begin(), us.end());
    const std::size_t n = us.size();
    st.counters["p50_us"] = n ? haptics::percentile_sorted(us, 0.50) : 0.0;
    st.counters["p99_us"] = n ? haptics::percentile_sorted(us, 0.99) : 0.0;
    st.counters["max_us"] = n ? us[n - 1] : 0.0;
    st.counters["contact"] = n ? static_cast<double>(in_contact) / static_cast<double>(st.iterations()) : 0.0;
}

BENCHMARK(BM_HapticSessionTickBunny)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace oph::haptics
