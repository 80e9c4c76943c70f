// The benchmark report's cases (op-haptics-cli bench, docs/benchmarks.md): the headline
// workloads, each one unit of work a call, timed call by call and interleaved in rounds in
// one process, so their medians and tails compare within one run on a noisy machine.
//
// The physics cases run once per SIMD path this CPU supports (scalar, sse2, avx2, avx512:
// engine/simd_path.hpp), interleaved in the same rounds, so the paths' speed-ups are measured
// side by side; the haptic cases have one path (`default`).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace oph::bench {

struct BenchCase {
    std::string name;         ///< bunny_step, particles_10000, tick_full_bunny, refit_full_bunny
    std::string path = "default";  ///< a SIMD path's name, or default
    std::string what;         ///< one line: the workload
    double target_us = 0.0;   ///< the issue's target (0: none)
    bool target_is_p99 = false;  ///< the target bounds the p99 (else the median)
    int calls_per_round = 1;  ///< calls timed in each round
    std::function<void()> call;  ///< one unit of work (owns its state)
    /// Untimed, before each call (empty: none): the work a call's timing must leave out,
    /// e.g. the physics step's surface change the haptic tick then meets.
    std::function<void()> before;
};

/// The cases; `quick` makes the round sizes smaller (the same workloads).
std::vector<BenchCase> headline_cases(bool quick);

struct BenchResult {
    std::string name, path, what;
    double median_us = 0.0, p99_us = 0.0, target_us = 0.0;
    bool target_is_p99 = false;
    long samples = 0;
    /// The figure the target bounds (median or p99) over the target: <= 1 meets it.
    double target_ratio() const { return target_us > 0.0 ? (target_is_p99 ? p99_us : median_us) / target_us : 0.0; }
};

/// `rounds` rounds; in each, every case runs its calls_per_round calls, each timed alone
/// (steady_clock; its `before` runs outside the timing). Then each case's median and p99 over all its calls.
std::vector<BenchResult> run_cases(std::vector<BenchCase>& cases, int rounds);

/// r's median speed-up over the same case on base_path (base median / r's median), or 0
/// where the case has no such path.
double speedup_over(const std::vector<BenchResult>& results, const BenchResult& r, const std::string& base_path);

}  // namespace oph::bench
