// This CPU's peak for the physics kernels' instruction mix (docs/benchmarks.md, "The
// limit"): independent double-precision multiply and add streams, no FMA (no path uses it),
// at each SIMD width the engine has a path for, on one core. Each width is its own function
// compiled for its target (GCC's target attribute) and run only where CPUID reports it.
//   build/oph_peak_flops
#include <chrono>
#include <cstdio>

namespace {

constexpr int kStreams = 16;  // enough independent chains to cover the latencies
constexpr long kRounds = 100000000;

using D2 = double __attribute__((vector_size(16)));
using D4 = double __attribute__((vector_size(32)));
using D8 = double __attribute__((vector_size(64)));

// x = x * m and y = y + a in kStreams chains each; the flops done per second (1e9).
#define OPH_STREAMS_BODY(T, W, broadcast)                                                    \
    const T m = broadcast(1.0 + 1e-9 * seed), a = broadcast(1e-12 * seed);                  \
    T x[kStreams], y[kStreams];                                                             \
    for (int c = 0; c < kStreams; ++c) {                                                    \
        x[c] = broadcast(1.0 + c);                                                          \
        y[c] = broadcast(static_cast<double>(c));                                           \
    }                                                                                       \
    const auto t0 = std::chrono::steady_clock::now();                                       \
    for (long r = 0; r < kRounds / (W); ++r)                                                \
        for (int c = 0; c < kStreams; ++c) {                                                \
            x[c] = x[c] * m;                                                                \
            y[c] = y[c] + a;                                                                \
        }                                                                                   \
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); \
    T sum = x[0] + y[0];                                                                    \
    for (int c = 1; c < kStreams; ++c) sum = sum + x[c] + y[c];                             \
    sink = reinterpret_cast<const double*>(&sum)[0];                                        \
    return 2.0 * kStreams * (W) * static_cast<double>(kRounds / (W)) / s / 1e9;

volatile double sink = 0.0;

double one(double x) { return x; }
D2 two(double x) { return D2{x, x}; }
__attribute__((target("avx2"))) D4 four(double x) { return D4{x, x, x, x}; }
__attribute__((target("avx512f"))) D8 eight(double x) { return D8{x, x, x, x, x, x, x, x}; }

// no vectorisation of the scalar streams: that would measure SSE2 under the scalar name (GCC;
// clang builds are the sanitizer trees, which are not for measuring)
#if defined(__clang__)
#define OPH_NO_AUTOVECTORISE
#else
#define OPH_NO_AUTOVECTORISE __attribute__((optimize("no-tree-vectorize", "no-tree-slp-vectorize")))
#endif
OPH_NO_AUTOVECTORISE double scalar_gflops(double seed) {
    OPH_STREAMS_BODY(double, 1, one)
}
double sse2_gflops(double seed) { OPH_STREAMS_BODY(D2, 2, two) }
__attribute__((target("avx2"))) double avx2_gflops(double seed) { OPH_STREAMS_BODY(D4, 4, four) }
__attribute__((target("avx512f"))) double avx512_gflops(double seed) { OPH_STREAMS_BODY(D8, 8, eight) }

}  // namespace

int main(int argc, char**) {
    const double seed = static_cast<double>(argc);  // not a compile-time constant
    __builtin_cpu_init();
    std::printf("peak of independent multiply + add streams (no FMA), one core:\n");
    std::printf("scalar %6.1f GFLOP/s\n", scalar_gflops(seed));
    std::printf("sse2   %6.1f GFLOP/s\n", sse2_gflops(seed));
    if (__builtin_cpu_supports("avx2")) std::printf("avx2   %6.1f GFLOP/s\n", avx2_gflops(seed));
    else std::printf("avx2   (this CPU has none)\n");
    if (__builtin_cpu_supports("avx512f")) std::printf("avx512 %6.1f GFLOP/s\n", avx512_gflops(seed));
    else std::printf("avx512 (this CPU has none)\n");
    return 0;
}
