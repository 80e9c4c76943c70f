// This CPU's peak for the physics kernels' instruction mix: independent double-precision
// multiply and add streams (no FMA, which no path uses), at each SIMD width. Not built by
// CMake (it needs -mavx512f and runs only where the CPU has it); docs/benchmarks.md, "The
// limit", gives its figures and this command:
//   g++ -O2 -std=c++20 -mavx512f -ffp-contract=off -fno-tree-vectorize -fno-tree-slp-vectorize \
//       -Wno-psabi tools/peak_flops.cpp -o /tmp/peak_flops && /tmp/peak_flops
#include <chrono>
#include <cstdio>
template <class T, int W>
double run(long n, T m, T a) {
    constexpr int C = 16;
    T x[C], y[C];
    for (int c = 0; c < C; ++c) { x[c] = m * (1.0 + c); y[c] = a * c; }
    auto t0 = std::chrono::steady_clock::now();
    for (long i = 0; i < n; ++i) {
#pragma GCC unroll 16
        for (int c = 0; c < C; ++c) { x[c] = x[c] * m; y[c] = y[c] + a; }
    }
    double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    T sum = x[0] + y[0];
    for (int c = 1; c < C; ++c) sum = sum + x[c] + y[c];
    if (((double*)&sum)[0] == 42) std::printf("!");
    return 2.0 * C * W * n / s / 1e9;
}
typedef double D2 __attribute__((vector_size(16)));
typedef double D4 __attribute__((vector_size(32)));
typedef double D8 __attribute__((vector_size(64)));
int main(int argc, char**) {
    long n = 100000000;
    double m = 1.0000001 + argc * 1e-12, a = 1e-9;
    std::printf("scalar %.1f GFLOP/s\n", run<double, 1>(n, m, a));
    std::printf("sse2   %.1f GFLOP/s\n", run<D2, 2>(n, D2{m, m}, D2{a, a}));
    std::printf("avx2   %.1f GFLOP/s\n", run<D4, 4>(n, D4{m, m, m, m}, D4{a, a, a, a}));
    std::printf("avx512 %.1f GFLOP/s\n", run<D8, 8>(n, D8{m, m, m, m, m, m, m, m}, D8{a, a, a, a, a, a, a, a}));
}
