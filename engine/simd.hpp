// Four doubles processed together: the lane type of engine/step.cpp's turn_centres, which
// turns four groups' centre particles at once. (The group solve's lanes, per SIMD path, are
// in engine/group_kernel_impl.hpp.)
//
// Baseline x86-64 has SSE2 (two doubles per register) and no FMA, so a 4-lane value is two
// 2-lane GCC/Clang vectors: every operation issues two independent instructions, which
// hides the latency of the long divide/square-root chain of one extraction. Each lane
// performs exactly the IEEE operations (+ - * / sqrt, correctly rounded) that the scalar
// code performs, in the same order, so a lane's result is bit-identical to the scalar one.
// No -march flag is needed; without SSE2 (another architecture) the compiler lowers the
// vectors to scalar code.

#pragma once

#include <cmath>
#include <cstdint>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace oph::simd {

using D2 = double __attribute__((vector_size(16)));         ///< two doubles
using B2 = std::int64_t __attribute__((vector_size(16)));   ///< two lane masks (0 or ~0)

/// Lane mask of F4: each lane all ones (true) or all zeros (false).
struct M4 {
    B2 lo, hi;
};

/// Four doubles, lanes 0-1 in lo and 2-3 in hi.
struct F4 {
    D2 lo, hi;

    F4() = default;
    F4(D2 l, D2 h) : lo(l), hi(h) {}
    /// Every lane x (a broadcast; lets scalar constants mix with lanes).
    F4(double x) : lo(D2{x, x}), hi(D2{x, x}) {}  // NOLINT: implicit on purpose

    static F4 load(const double* p) { return {D2{p[0], p[1]}, D2{p[2], p[3]}}; }
    void store(double* p) const {
        p[0] = lo[0];
        p[1] = lo[1];
        p[2] = hi[0];
        p[3] = hi[1];
    }
};

inline F4 operator+(F4 a, F4 b) { return {a.lo + b.lo, a.hi + b.hi}; }
inline F4 operator-(F4 a, F4 b) { return {a.lo - b.lo, a.hi - b.hi}; }
inline F4 operator*(F4 a, F4 b) { return {a.lo * b.lo, a.hi * b.hi}; }
inline F4 operator/(F4 a, F4 b) { return {a.lo / b.lo, a.hi / b.hi}; }
inline F4 operator-(F4 a) { return {-a.lo, -a.hi}; }

// Comparisons give lane masks; like the scalar ones they are false where a lane is NaN.
inline M4 operator<(F4 a, F4 b) { return {a.lo < b.lo, a.hi < b.hi}; }
inline M4 operator>(F4 a, F4 b) { return {a.lo > b.lo, a.hi > b.hi}; }

/// Lane-wise m ? a : b, branch free (bitwise, so NaN payloads pass through unchanged).
inline F4 select(M4 m, F4 a, F4 b) {
    const auto pick = [](B2 mask, D2 x, D2 y) {
        return reinterpret_cast<D2>((mask & reinterpret_cast<B2>(x)) | (~mask & reinterpret_cast<B2>(y)));
    };
    return {pick(m.lo, a.lo, b.lo), pick(m.hi, a.hi, b.hi)};
}

/// Lane l as a bool.
inline bool lane(M4 m, int l) { return (l < 2 ? m.lo[l] : m.hi[l - 2]) != 0; }

inline F4 sqrt_lanes(F4 a) {
#if defined(__SSE2__)
    return {reinterpret_cast<D2>(_mm_sqrt_pd(reinterpret_cast<__m128d>(a.lo))),
            reinterpret_cast<D2>(_mm_sqrt_pd(reinterpret_cast<__m128d>(a.hi)))};
#else
    return {D2{std::sqrt(a.lo[0]), std::sqrt(a.lo[1])}, D2{std::sqrt(a.hi[0]), std::sqrt(a.hi[1])}};
#endif
}

}  // namespace oph::simd
