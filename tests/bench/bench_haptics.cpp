// Haptic benchmarks (method.md sections 3 and 5): one 1 kHz tick of the proxy (collision
// detection + proxy update) on the bunny, 8 cm tall, and a BVH refit after the surface moved.
// The main is in bench_engine.cpp. Per tick, besides the mean, counters p50_us / p99_us /
// max_us come from a separate loop of individually timed ticks.
//   build/oph_bench_engine --benchmark_filter='Haptic|Refit'
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include "engine/mesh.hpp"
#include "haptics/proxy/bvh.hpp"
#include "haptics/proxy/proxy.hpp"
#include "haptics/rt/stats.hpp"

namespace oph::haptics {
namespace {

TriMesh bunny_8cm(const char* file) {
    TriMesh m = load_mesh(std::string(OPH_ASSET_DIR) + "/meshes/" + file);
    const Aabb b = bounds(m.positions);
    const double k = 0.08 / b.size().y();
    transform_mesh(m, k, Vec3(-k * b.center().x(), -k * b.lo.y(), -k * b.center().z()));
    return m;
}

// A 1 mm proxy on the bunny's back, the device 2 mm below the surface going round a 5 mm
// circle once per 2000 ticks (about 16 mm/s): it stays in contact and slides over many
// triangles.
struct TickBench {
    TriMesh mesh;
    Bvh bvh;
    Proxy proxy;
    std::vector<Vec3> path;
    std::size_t k = 0;

    explicit TickBench(const char* file) : mesh(bunny_8cm(file)) {
        bvh.build(mesh.positions, mesh.triangles);
        const double x = 0.012, z = 0.0, radius = 0.005;
        const int n = 2000;
        for (int i = 0; i < n; ++i) {
            const double a = 2.0 * M_PI * i / n;
            const double px = x + radius * std::cos(a), pz = z + radius * std::sin(a);
            const SweepHit top = bvh.sweep_sphere(mesh.positions, Vec3(px, 0.2, pz), Vec3(px, -0.1, pz), 0.001);
            path.emplace_back(px, (top.hit ? top.center.y() : 0.04) - 0.002, pz);
        }
        proxy.reset(Vec3(path[0].x(), path[0].y() + 0.01, path[0].z()));
        for (std::size_t i = 0; i < path.size(); ++i) tick();  // settle into contact
    }
    void tick() {
        proxy.update(mesh.positions, mesh.normals, mesh.triangles, bvh, path[k]);
        k = k + 1 == path.size() ? 0 : k + 1;
    }
};

void run_tick(benchmark::State& st, const char* file) {
    TickBench b(file);
    for (auto _ : st) {
        b.tick();
        benchmark::DoNotOptimize(b.proxy.position().data());
    }
    // individually timed ticks for the tail
    const int n = 20000;
    std::vector<double> us(n);
    int in_contact = 0;
    long iterations = 0;
    for (int i = 0; i < n; ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        b.tick();
        const auto t1 = std::chrono::steady_clock::now();
        us[i] = std::chrono::duration<double, std::micro>(t1 - t0).count();
        in_contact += b.proxy.in_contact();
        iterations += b.proxy.last_iterations();
    }
    std::sort(us.begin(), us.end());
    st.counters["p50_us"] = haptics::percentile_sorted(us, 0.50);
    st.counters["p99_us"] = haptics::percentile_sorted(us, 0.99);
    st.counters["max_us"] = us[n - 1];
    st.counters["p90_us"] = haptics::percentile_sorted(us, 0.90);
    st.counters["contact"] = static_cast<double>(in_contact) / n;
    st.counters["iterations"] = static_cast<double>(iterations) / n;
    st.counters["triangles"] = static_cast<double>(b.mesh.triangles.size());
}

void run_refit(benchmark::State& st, const char* file) {
    const TriMesh m = bunny_8cm(file);
    Bvh bvh;
    bvh.build(m.positions, m.triangles);
    // two surfaces a physics step apart: every vertex moved
    std::vector<Vec3> moved = m.positions;
    for (Vec3& p : moved) p += Vec3(0.001 * std::sin(90 * p.y()), -0.0005, 0.001 * std::cos(70 * p.x()));
    bool flip = false;
    for (auto _ : st) {
        bvh.refit(flip ? m.positions : moved);
        flip = !flip;
        benchmark::ClobberMemory();
    }
    st.counters["triangles"] = static_cast<double>(m.triangles.size());
    st.counters["nodes"] = static_cast<double>(bvh.num_nodes());
}

void BM_HapticTickBunny458(benchmark::State& st) { run_tick(st, "bunny-458.obj"); }
void BM_HapticTickBunnyFull(benchmark::State& st) { run_tick(st, "bunny.obj"); }
void BM_BvhRefitBunny458(benchmark::State& st) { run_refit(st, "bunny-458.obj"); }
void BM_BvhRefitBunnyFull(benchmark::State& st) { run_refit(st, "bunny.obj"); }

BENCHMARK(BM_HapticTickBunny458)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_HapticTickBunnyFull)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_BvhRefitBunny458)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_BvhRefitBunnyFull)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace oph::haptics
