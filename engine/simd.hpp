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
//
// The same vocabulary exists for plain double / bool: select, any, sqrt_lanes, abs_lanes,
// is_finite.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace oph::simd {

using D2 = double __attribute__((vector_size(16)));         ///< two doubles
using B2 = std::int64_t __attribute__((vector_size(16)));   ///< two lane masks (0 or ~0)

/// Two doubles from p[0], p[1] (any alignment).
inline D2 load2(const double* p) {
    D2 v;
    std::memcpy(&v, p, sizeof v);
    return v;
}
/// Stores v to p[0], p[1] (any alignment).
inline void store2(double* p, D2 v) { std::memcpy(p, &v, sizeof v); }
/// (x, x).
inline D2 splat2(double x) { return D2{x, x}; }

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
inline M4 operator<=(F4 a, F4 b) { return {a.lo <= b.lo, a.hi <= b.hi}; }
inline M4 operator>=(F4 a, F4 b) { return {a.lo >= b.lo, a.hi >= b.hi}; }

inline M4 operator&(M4 a, M4 b) { return {a.lo & b.lo, a.hi & b.hi}; }
inline M4 operator|(M4 a, M4 b) { return {a.lo | b.lo, a.hi | b.hi}; }
inline M4 operator!(M4 a) { return {~a.lo, ~a.hi}; }

/// Lane-wise m ? a : b, branch free (bitwise, so NaN payloads pass through unchanged).
inline F4 select(M4 m, F4 a, F4 b) {
    const auto pick = [](B2 mask, D2 x, D2 y) {
        return reinterpret_cast<D2>((mask & reinterpret_cast<B2>(x)) | (~mask & reinterpret_cast<B2>(y)));
    };
    return {pick(m.lo, a.lo, b.lo), pick(m.hi, a.hi, b.hi)};
}
inline M4 select(M4 m, M4 a, M4 b) { return (m & a) | ((!m) & b); }

/// True where any lane is true.
inline bool any(M4 m) { return ((m.lo[0] | m.lo[1]) | (m.hi[0] | m.hi[1])) != 0; }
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

/// |a|: clears the sign bit, as std::abs does.
inline F4 abs_lanes(F4 a) {
    const B2 magnitude = {INT64_MAX, INT64_MAX};
    return {reinterpret_cast<D2>(reinterpret_cast<B2>(a.lo) & magnitude),
            reinterpret_cast<D2>(reinterpret_cast<B2>(a.hi) & magnitude)};
}

/// Neither NaN nor infinite.
inline M4 is_finite(F4 a) {
    const F4 m = abs_lanes(a);
    return m <= F4(std::numeric_limits<double>::max());
}

/// Lane-wise max(a, b) as (a < b ? b : a).
inline F4 max_lanes(F4 a, F4 b) { return select(a < b, b, a); }

// ---- the same vocabulary for one lane (double / bool) -----------------------------------
inline double select(bool m, double a, double b) { return m ? a : b; }
inline bool select(bool m, bool a, bool b) { return m ? a : b; }
inline bool any(bool m) { return m; }
inline double sqrt_lanes(double a) { return std::sqrt(a); }
inline double abs_lanes(double a) { return std::abs(a); }
inline bool is_finite(double a) { return std::isfinite(a); }
inline double max_lanes(double a, double b) { return a < b ? b : a; }

/// The mask type that goes with a lane type: bool for double, M4 for F4.
template <class T> struct MaskOf;
template <> struct MaskOf<double> { using type = bool; };
template <> struct MaskOf<F4> { using type = M4; };
template <class T> using Mask = typename MaskOf<T>::type;

}  // namespace oph::simd
