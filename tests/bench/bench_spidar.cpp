// SPIDAR-G6 benchmarks (method.md section 7): one device tick's model work, the pose from the
// encoder counts (damped Gauss-Newton, warm-started) and the eight tensions for a wrench
// (active-set bounded least squares), on the X5 frame; and the whole device tick with the
// simulated hardware's exchange. Target: p99 <= 20 us. The main is in bench_engine.cpp;
// p50_us / p99_us / max_us come from a separate loop of individually timed ticks.
//   build/oph_bench_engine --benchmark_filter=Spidar
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "haptics/devices/spidar/spidar_device.hpp"
#include "haptics/devices/spidar/spidar_sim.hpp"
#include "haptics/rt/stats.hpp"

namespace oph::haptics {
namespace {

// The grip moving on a 2 cm, 20 degree figure (about 0.1 m/s), pressing with a force that
// turns round; counts quantised as the hardware gives them.
struct SpidarTickBench {
    SpidarFrame frame = find_spidar_frame("X5");
    SimulatedSpidarHardware hw{frame, SpidarSimParams{}, [](double) { return Vec3::Zero(); }};
    SpidarCalibration cal = calibrate(frame, hw.counts_at(SpidarPose{}));
    std::vector<SpidarCounts> counts;
    std::vector<Vec3> force;
    SpidarPose pose;
    Tensions tension = Tensions::Constant(0.3);
    StructureMatrix w;
    SpidarLengths l{};
    std::size_t k = 0;
    double radius = grip_radius_m(frame);
    int pose_iterations = 0, tension_iterations = 0;

    SpidarTickBench() {
        const int n = 4000;
        for (int i = 0; i < n; ++i) {
            const double t = 1e-3 * i;
            SpidarPose p;
            p.position_m = Vec3(0.02 * std::sin(5.0 * t), 0.015 * std::sin(7.0 * t), 0.01 * std::cos(3.0 * t));
            p.orientation = quat_exp(0.35 * Vec3(std::sin(2.0 * t), std::cos(3.0 * t), 0.5 * std::sin(t)));
            counts.push_back(hw.counts_at(p));
            force.push_back(3.0 * Vec3(std::cos(4.0 * t), std::sin(4.0 * t), 0.3));
        }
        for (std::size_t i = 0; i < counts.size(); ++i) tick();  // warm
    }
    void tick() {
        lengths_from_counts(frame, cal, counts[k], l);
        pose_iterations += solve_pose(frame, l, pose).iterations;
        structure_matrix(frame, pose, w);
        const TensionResult r = solve_tensions(w, force[k], Vec3::Zero(), frame.tension_min_N, frame.tension_max_N,
                                               tension, TensionSettings{}, radius);
        tension = r.tension_N;
        tension_iterations += r.iterations;
        k = k + 1 == counts.size() ? 0 : k + 1;
    }
};

template <class Tick>
void tail(benchmark::State& st, Tick&& tick) {
    const int n = 20000;
    std::vector<double> us(n);
    for (int i = 0; i < n; ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        tick();
        const auto t1 = std::chrono::steady_clock::now();
        us[static_cast<std::size_t>(i)] = std::chrono::duration<double, std::micro>(t1 - t0).count();
    }
    std::sort(us.begin(), us.end());
    st.counters["p50_us"] = haptics::percentile_sorted(us, 0.50);
    st.counters["p99_us"] = haptics::percentile_sorted(us, 0.99);
    st.counters["max_us"] = us[n - 1];
}

void BM_SpidarTick(benchmark::State& st) {
    SpidarTickBench b;
    for (auto _ : st) {
        b.tick();
        benchmark::DoNotOptimize(b.tension.data());
    }
    b.pose_iterations = b.tension_iterations = 0;
    tail(st, [&] { b.tick(); });
    st.counters["pose_iterations"] = b.pose_iterations / 20000.0;
    st.counters["tension_iterations"] = b.tension_iterations / 20000.0;
}

// the device: simulated exchange (10 integration sub-steps) + pose + safety + tensions + volts
void BM_SpidarDeviceTick(benchmark::State& st) {
    const SpidarFrame frame = find_spidar_frame("X5");
    auto target = [](double t) { return Vec3(0.02 * std::sin(5.0 * t), 0.015 * std::sin(7.0 * t), 0.0); };
    SpidarDevice dev(frame, std::make_unique<SimulatedSpidarHardware>(frame, SpidarSimParams{}, target));
    long k = 0;
    auto tick = [&] {
        const double t = 1e-3 * static_cast<double>(k++);
        dev.read(t);
        dev.set_force(Vec3(2.0 * std::cos(4.0 * t), 2.0 * std::sin(4.0 * t), 0.5));
    };
    for (int i = 0; i < 1000; ++i) tick();
    for (auto _ : st) tick();
    tail(st, tick);
    // the device's own histograms: pose + tensions, and the (simulated) exchange on its own
    st.counters["device_p99_us"] = dev.tick_times().quantile(0.99);
    st.counters["exchange_p99_us"] = dev.exchange_times().quantile(0.99);
}

BENCHMARK(BM_SpidarTick)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SpidarDeviceTick)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace oph::haptics
