// The real haptic loop (method.md sections 5 and 8): the paced loop at 1 kHz for 10 s while a
// second thread steps 100 Hz dummy "physics" (4 ms of busy work per 10 ms step) and hands
// snapshots over through the triple buffer. Reports the period p50 / p99 / p99.9 / max and
// the overruns as counters (us). Target: p99 within 100 us of 1 ms.
//
// BM_RealLoop10s TAKES 10 SECONDS (one iteration). Skip it in a default run with
//   build/oph_bench_engine --benchmark_filter=-BM_RealLoop
// and run it alone with
//   build/oph_bench_engine --benchmark_filter=BM_RealLoop10s
// It asks for SCHED_FIFO (counter rt_granted, reason in the label); without it the numbers
// include ordinary scheduling jitter.
#include <benchmark/benchmark.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <string>
#include <thread>

#include "haptics/rt/paced_loop.hpp"
#include "haptics/rt/triple_buffer.hpp"

namespace oph::haptics {
namespace {

struct DummySnapshot {
    double time_s = 0.0;
    double values[64] = {};  ///< 512 bytes of "surface"
};

/// Busy work for about `seconds` of wall time (a stand-in for an OP step).
double busy_for(double seconds, double seed) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    double acc = seed;
    while (std::chrono::steady_clock::now() < until)
        for (int i = 0; i < 200; ++i) acc = std::sin(acc) + 1.0;
    return acc;
}

void BM_RealLoop10s(benchmark::State& state) {
    constexpr double kRun_s = 10.0;
    for (auto _ : state) {
        PacedLoop haptic_loop;  // 1 kHz, 200 us spin margin
        PacedLoopConfig physics_config;
        physics_config.rate_Hz = 100.0;
        PacedLoop physics_loop(physics_config);
        TripleBuffer<DummySnapshot> snapshots;
        std::atomic<bool> stop{false};
        RealtimeResult rt;

        std::thread physics([&] {
            physics_loop.run(
                [&](double t) {
                    DummySnapshot& s = snapshots.write_buffer();
                    s.time_s = t;
                    const double x = busy_for(4e-3, t);
                    for (double& v : s.values) v = x;
                    snapshots.publish();
                },
                stop);
        });
        double sink = 0.0;
        std::thread haptic([&] {
            rt = request_realtime_scheduling(80);
            haptic_loop.run(
                [&](double t) {
                    const DummySnapshot& s = snapshots.read();  // latest surface, never waits
                    sink += s.values[static_cast<int>(t * 1000.0) % 64] * 1e-9;
                    if (t >= kRun_s) stop.store(true, std::memory_order_release);
                },
                stop);
        });
        haptic.join();
        physics.join();
        benchmark::DoNotOptimize(sink);

        const TimingStats s = haptic_loop.stats();
        state.counters["period_mean_us"] = s.period_mean_s * 1e6;
        state.counters["period_sigma_us"] = s.period_stddev_s * 1e6;
        state.counters["period_p50_us"] = s.period_p50_s * 1e6;
        state.counters["period_p99_us"] = s.period_p99_s * 1e6;
        state.counters["period_p999_us"] = s.period_p999_s * 1e6;
        state.counters["period_max_us"] = s.period_max_s * 1e6;
        state.counters["overruns"] = static_cast<double>(s.overruns);
        state.counters["ticks"] = static_cast<double>(s.ticks);
        state.counters["compute_p99_us"] = s.compute_p99_s * 1e6;
        state.counters["physics_steps"] = static_cast<double>(physics_loop.ticks());
        state.counters["rt_granted"] = rt.granted ? 1.0 : 0.0;
        state.counters["p99_within_100us"] = std::abs(s.period_p99_s - 1e-3) <= 100e-6 ? 1.0 : 0.0;
        state.SetLabel(rt.message);
    }
}
BENCHMARK(BM_RealLoop10s)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace
}  // namespace oph::haptics
