// The group solve and the rotation extraction written once over a lane type T: double
// (one group) or Pack<D, K> (K registers of W doubles, L = K W groups). Included by exactly
// one translation unit per SIMD path, after it defines OPH_KERNEL_NS, so each path's
// functions live in their own namespace (never merged by the linker with another path's).
// Nothing from the standard library or Eigen is called here: all of it is compiled with the
// path's flags. Each lane performs the scalar code's IEEE operations (+ - * / sqrt,
// correctly rounded) in its order, so a lane is bit-identical to the scalar path.
#pragma once

#include <cstdint>
#include <cstring>

#if defined(__SSE2__)
#include <immintrin.h>
#endif

// GCC 12's AVX-512 intrinsics start some results from an undefined register and then flag
// it as maybe uninitialised where they inline; every lane used here is written first.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#endif

#include "engine/group_kernel.hpp"

#ifndef OPH_KERNEL_NS
#error "define OPH_KERNEL_NS (the path's namespace) before including group_kernel_impl.hpp"
#endif

namespace oph::kernels::OPH_KERNEL_NS {

// ---- lanes ----------------------------------------------------------------------------------

using I64 = std::int64_t;
using D2 = double __attribute__((vector_size(16)));
using I2 = I64 __attribute__((vector_size(16)));
#if defined(__AVX__)
using D4 = double __attribute__((vector_size(32)));
using I4 = I64 __attribute__((vector_size(32)));
#endif
#if defined(__AVX512F__)
using D8 = double __attribute__((vector_size(64)));
using I8 = I64 __attribute__((vector_size(64)));
#endif

template <class D> struct Reg;
// Members are gathered lane by lane with plain loads: on the Zen 4/5 machines here the
// vgatherdpd forms ran the bunny step 1.6x slower (104 against 66 us).
template <> struct Reg<D2> {
    using I = I2;
    static constexpr int W = 2;
    static D2 splat(double x) { return D2{x, x}; }
    static D2 sqrt(D2 a) {
#if defined(__SSE2__)
        return reinterpret_cast<D2>(_mm_sqrt_pd(reinterpret_cast<__m128d>(a)));
#else
        return D2{__builtin_sqrt(a[0]), __builtin_sqrt(a[1])};
#endif
    }
    static D2 gather(const double* base, const std::int32_t* idx) { return D2{base[idx[0]], base[idx[1]]}; }
    /// out[c] = lanes' base[idx + c], c < C: a member's C consecutive doubles, transposed
    template <int C>
    static void gather_rows(const double* base, const std::int32_t* idx, D2 (&out)[C]) {
        for (int c = 0; c < C; ++c) out[c] = gather(base + c, idx);
    }
    /// base[idx + c] = lane's in[c], c < C, for the first `lanes` lanes: gather_rows' inverse
    template <int C>
    static void scatter_rows(double* base, const std::int32_t* idx, const D2 (&in)[C], int lanes) {
        for (int l = 0; l < 2 && l < lanes; ++l)
            for (int c = 0; c < C; ++c) base[idx[l] + c] = in[c][l];
    }
    /// out[c] = lanes' p[3 l + c]: W consecutive 3-vectors, transposed
    static void load_vectors3(const double* p, D2 (&out)[3]) {
        for (int c = 0; c < 3; ++c) out[c] = D2{p[c], p[3 + c]};
    }
    /// p[3 l + c] = lane l's in[c]: load_vectors3's inverse
    static void store_vectors3(double* p, const D2 (&in)[3]) {
        for (int l = 0; l < 2; ++l)
            for (int c = 0; c < 3; ++c) p[3 * l + c] = in[c][l];
    }
};
#if defined(__AVX__)
template <> struct Reg<D4> {
    using I = I4;
    static constexpr int W = 4;
    static D4 splat(double x) { return D4{x, x, x, x}; }
    static D4 sqrt(D4 a) { return reinterpret_cast<D4>(_mm256_sqrt_pd(reinterpret_cast<__m256d>(a))); }
    static D4 gather(const double* base, const std::int32_t* idx) {
        return D4{base[idx[0]], base[idx[1]], base[idx[2]], base[idx[3]]};
    }
    static void load_vectors3(const double* p, D4 (&out)[3]) {
        for (int c = 0; c < 3; ++c) out[c] = D4{p[c], p[3 + c], p[6 + c], p[9 + c]};
    }
    static void store_vectors3(double* p, const D4 (&in)[3]) {
        for (int l = 0; l < 4; ++l)
            for (int c = 0; c < 3; ++c) p[3 * l + c] = in[c][l];
    }
    /// out[c] = lanes' base[idx + c], c < C <= 4: one 4-double load per lane (masked to C,
    /// so nothing past a member's C doubles is touched), then a 4x4 transpose
    template <int C>
    static void gather_rows(const double* base, const std::int32_t* idx, D4 (&out)[C]) {
        static_assert(C == 3 || C == 4 || C == 9 || C == 12);
        if constexpr (C == 12) {  // three 4x4 transposes
            for (int k = 0; k < 3; ++k) {
                D4 part[4];
                gather_rows<4>(base + 4 * k, idx, part);
                for (int c = 0; c < 4; ++c) out[4 * k + c] = part[c];
            }
            return;
        } else if constexpr (C == 9) {  // two 4x4 transposes (doubles 0-3, 4-7), the ninth lane by lane
            D4 lo[4], hi[4];
            gather_rows<4>(base, idx, lo);
            gather_rows<4>(base + 4, idx, hi);
            for (int c = 0; c < 4; ++c) {
                out[c] = lo[c];
                out[4 + c] = hi[c];
            }
            out[8] = gather(base + 8, idx);
            return;
        } else {
        const __m256i mask = _mm256_set_epi64x(C == 4 ? -1 : 0, -1, -1, -1);
        __m256d r[4];
        for (int l = 0; l < 4; ++l) r[l] = _mm256_maskload_pd(base + idx[l], mask);
        const __m256d t0 = _mm256_unpacklo_pd(r[0], r[1]);  // x0 x1 z0 z1
        const __m256d t1 = _mm256_unpackhi_pd(r[0], r[1]);  // y0 y1 w0 w1
        const __m256d t2 = _mm256_unpacklo_pd(r[2], r[3]);  // x2 x3 z2 z3
        const __m256d t3 = _mm256_unpackhi_pd(r[2], r[3]);  // y2 y3 w2 w3
        out[0] = reinterpret_cast<D4>(_mm256_permute2f128_pd(t0, t2, 0x20));
        out[1] = reinterpret_cast<D4>(_mm256_permute2f128_pd(t1, t3, 0x20));
        out[2] = reinterpret_cast<D4>(_mm256_permute2f128_pd(t0, t2, 0x31));
        if constexpr (C == 4) out[3] = reinterpret_cast<D4>(_mm256_permute2f128_pd(t1, t3, 0x31));
        }
    }
    /// base[idx + c] = lane's in[c], c < 4, for the first `lanes` lanes: the 4x4 transpose
    /// back, then one plain 4-double store per lane (a 3-double row would need masked stores,
    /// which made the blend 9 % slower on Zen 5)
    template <int C>
    static void scatter_rows(double* base, const std::int32_t* idx, const D4 (&in)[C], int lanes) {
        static_assert(C == 4 || C == 9);
        if constexpr (C == 9) {  // doubles 0-3 and 4-7 by the transposes, the ninth lane by lane
            const D4 lo[4] = {in[0], in[1], in[2], in[3]}, hi[4] = {in[4], in[5], in[6], in[7]};
            scatter_rows<4>(base, idx, lo, lanes);
            scatter_rows<4>(base + 4, idx, hi, lanes);
            for (int l = 0; l < 4 && l < lanes; ++l) base[idx[l] + 8] = in[8][l];
            return;
        } else {
        const __m256d x = reinterpret_cast<__m256d>(in[0]), y = reinterpret_cast<__m256d>(in[1]),
                      z = reinterpret_cast<__m256d>(in[2]), w = reinterpret_cast<__m256d>(in[3]);
        const __m256d t0 = _mm256_unpacklo_pd(x, y);  // x0 y0 x2 y2
        const __m256d t1 = _mm256_unpackhi_pd(x, y);  // x1 y1 x3 y3
        const __m256d t2 = _mm256_unpacklo_pd(z, w);  // z0 w0 z2 w2
        const __m256d t3 = _mm256_unpackhi_pd(z, w);  // z1 w1 z3 w3
        const __m256d r[4] = {_mm256_permute2f128_pd(t0, t2, 0x20), _mm256_permute2f128_pd(t1, t3, 0x20),
                              _mm256_permute2f128_pd(t0, t2, 0x31), _mm256_permute2f128_pd(t1, t3, 0x31)};
        for (int l = 0; l < 4 && l < lanes; ++l) _mm256_storeu_pd(base + idx[l], r[l]);
        }
    }
};
#endif
#if defined(__AVX512F__)
template <> struct Reg<D8> {
    using I = I8;
    static constexpr int W = 8;
    static D8 splat(double x) { return D8{x, x, x, x, x, x, x, x}; }
    static D8 sqrt(D8 a) {  // masked form: the plain one reads an undefined register (GCC 12 warns)
        const __m512d x = reinterpret_cast<__m512d>(a);
        return reinterpret_cast<D8>(_mm512_mask_sqrt_pd(x, static_cast<__mmask8>(0xff), x));
    }
    static D8 gather(const double* base, const std::int32_t* idx) {
        return D8{base[idx[0]], base[idx[1]], base[idx[2]], base[idx[3]],
                  base[idx[4]], base[idx[5]], base[idx[6]], base[idx[7]]};
    }
    /// out[c] = lanes' p[3 l + c]: 8 consecutive 3-vectors (24 doubles, three loads), each
    /// component picked from the first two loads by one two-source permute and its last two or
    /// three lanes from the third by a masked one
    static void load_vectors3(const double* p, D8 (&out)[3]) {
        alignas(64) static constexpr long long first[3][8] = {{0, 3, 6, 9, 12, 15, 0, 0}, {1, 4, 7, 10, 13, 0, 0, 0}, {2, 5, 8, 11, 14, 0, 0, 0}};
        alignas(64) static constexpr long long last[3][8] = {{0, 0, 0, 0, 0, 0, 2, 5}, {0, 0, 0, 0, 0, 0, 3, 6}, {0, 0, 0, 0, 0, 1, 4, 7}};
        static constexpr __mmask8 from_last[3] = {0xc0, 0xe0, 0xe0};
        const __m512d a = _mm512_loadu_pd(p), b = _mm512_loadu_pd(p + 8), c = _mm512_loadu_pd(p + 16);
        for (int k = 0; k < 3; ++k) {
            const __m512d t = _mm512_permutex2var_pd(a, _mm512_load_si512(first[k]), b);
            out[k] = reinterpret_cast<D8>(_mm512_mask_permutexvar_pd(t, from_last[k], _mm512_load_si512(last[k]), c));
        }
    }
    /// p[3 l + c] = lane l's in[c]: load_vectors3's inverse (each 8-double store's x and y
    /// lanes by a two-source permute, its z lanes by a masked one)
    static void store_vectors3(double* p, const D8 (&in)[3]) {
        alignas(64) static constexpr long long xy[3][8] = {{0, 8, 0, 1, 9, 0, 2, 10}, {0, 3, 11, 0, 4, 12, 0, 5}, {13, 0, 6, 14, 0, 7, 15, 0}};
        alignas(64) static constexpr long long zs[3][8] = {{0, 0, 0, 0, 0, 1, 0, 0}, {2, 0, 0, 3, 0, 0, 4, 0}, {0, 5, 0, 0, 6, 0, 0, 7}};
        static constexpr __mmask8 z_lanes[3] = {0x24, 0x49, 0x92};
        const __m512d x = reinterpret_cast<__m512d>(in[0]), y = reinterpret_cast<__m512d>(in[1]), z = reinterpret_cast<__m512d>(in[2]);
        for (int k = 0; k < 3; ++k) {
            const __m512d t = _mm512_permutex2var_pd(x, _mm512_load_si512(xy[k]), y);
            _mm512_storeu_pd(p + 8 * k, _mm512_mask_permutexvar_pd(t, z_lanes[k], _mm512_load_si512(zs[k]), z));
        }
    }
    /// r[j][k] <- r[k][j]: pairs of doubles, then pairs of pairs, then halves
    static void transpose8(__m512d (&r)[8]) {
        __m512d t[8];
        for (int k = 0; k < 4; ++k) {
            t[2 * k] = _mm512_unpacklo_pd(r[2 * k], r[2 * k + 1]);      // a0 b0 a2 b2 a4 b4 a6 b6
            t[2 * k + 1] = _mm512_unpackhi_pd(r[2 * k], r[2 * k + 1]);  // a1 b1 a3 b3 a5 b5 a7 b7
        }
        const __m512i even = _mm512_set_epi64(13, 12, 5, 4, 9, 8, 1, 0);  // pairs 0, 2 of a, b
        const __m512i odd = _mm512_set_epi64(15, 14, 7, 6, 11, 10, 3, 2);  // pairs 1, 3
        __m512d u[8];
        for (int h = 0; h < 2; ++h)  // rows 4h .. 4h + 3
            for (int k = 0; k < 2; ++k) {
                u[4 * h + k] = _mm512_permutex2var_pd(t[4 * h + k], even, t[4 * h + 2 + k]);      // column k, k + 4
                u[4 * h + 2 + k] = _mm512_permutex2var_pd(t[4 * h + k], odd, t[4 * h + 2 + k]);  // column k + 2, k + 6
            }
        for (int c = 0; c < 4; ++c) {
            r[c] = _mm512_shuffle_f64x2(u[c], u[4 + c], 0x44);      // column c: rows 0-3 of u[c], 4-7 of u[4 + c]
            r[c + 4] = _mm512_shuffle_f64x2(u[c], u[4 + c], 0xee);  // column c + 4
        }
    }
    /// out[c] = lanes' base[idx + c], c < C <= 4: one masked 4-double load per lane (nothing
    /// past a member's C doubles is touched), two lanes a register, then two rounds of
    /// two-source permutes (an 8x4 transpose)
    template <int C>
    static void gather_rows(const double* base, const std::int32_t* idx, D8 (&out)[C]) {
        static_assert(C == 3 || C == 4 || C == 9 || C == 12);
        if constexpr (C == 12) {  // an 8x8 transpose (doubles 0-7), an 8x4 one (8-11)
            __m512d r[8];
            for (int l = 0; l < 8; ++l) r[l] = _mm512_loadu_pd(base + idx[l]);
            transpose8(r);
            for (int c = 0; c < 8; ++c) out[c] = reinterpret_cast<D8>(r[c]);
            D8 tail[4];
            gather_rows<4>(base + 8, idx, tail);
            for (int c = 0; c < 4; ++c) out[8 + c] = tail[c];
            return;
        } else if constexpr (C == 9) {  // one 8-double load per lane and an 8x8 transpose, the ninth lane by lane
            __m512d r[8];
            for (int l = 0; l < 8; ++l) r[l] = _mm512_loadu_pd(base + idx[l]);
            transpose8(r);
            for (int c = 0; c < 8; ++c) out[c] = reinterpret_cast<D8>(r[c]);
            out[8] = gather(base + 8, idx);
            return;
        } else {
        const __mmask8 mask = C == 4 ? 0x0f : 0x07;
        __m512d z[4];
        for (int k = 0; k < 4; ++k) {
            const __m256d lo = _mm256_maskz_loadu_pd(mask, base + idx[2 * k]);
            const __m256d hi = _mm256_maskz_loadu_pd(mask, base + idx[2 * k + 1]);
            z[k] = _mm512_mask_broadcast_f64x4(_mm512_zextpd256_pd512(lo), 0xf0, hi);  // (insertf64x4 reads an undefined register)
        }
        // z[k] = lane 2k's (x y z w), lane 2k+1's (x y z w)
        const __m512i xy = _mm512_set_epi64(13, 9, 5, 1, 12, 8, 4, 0);
        const __m512i zw = _mm512_set_epi64(15, 11, 7, 3, 14, 10, 6, 2);
        const __m512d u0 = _mm512_permutex2var_pd(z[0], xy, z[1]);  // x0..x3 y0..y3
        const __m512d u1 = _mm512_permutex2var_pd(z[0], zw, z[1]);  // z0..z3 w0..w3
        const __m512d u2 = _mm512_permutex2var_pd(z[2], xy, z[3]);  // x4..x7 y4..y7
        const __m512d u3 = _mm512_permutex2var_pd(z[2], zw, z[3]);  // z4..z7 w4..w7
        const __m512i low = _mm512_set_epi64(11, 10, 9, 8, 3, 2, 1, 0);
        const __m512i high = _mm512_set_epi64(15, 14, 13, 12, 7, 6, 5, 4);
        out[0] = reinterpret_cast<D8>(_mm512_permutex2var_pd(u0, low, u2));
        out[1] = reinterpret_cast<D8>(_mm512_permutex2var_pd(u0, high, u2));
        out[2] = reinterpret_cast<D8>(_mm512_permutex2var_pd(u1, low, u3));
        if constexpr (C == 4) out[3] = reinterpret_cast<D8>(_mm512_permutex2var_pd(u1, high, u3));
        }
    }
    /// base[idx + c] = lane's in[c], c < 4, for the first `lanes` lanes: gather_rows'
    /// permutes run backwards (an 8x4 transpose), then one plain 4-double store per lane
    template <int C>
    static void scatter_rows(double* base, const std::int32_t* idx, const D8 (&in)[C], int lanes) {
        static_assert(C == 4 || C == 9);
        if constexpr (C == 9) {  // the 8x8 transpose, one 8-double store per lane, the ninth lane by lane
            __m512d r[8];
            for (int c = 0; c < 8; ++c) r[c] = reinterpret_cast<__m512d>(in[c]);
            transpose8(r);
            for (int l = 0; l < 8 && l < lanes; ++l) {
                _mm512_storeu_pd(base + idx[l], r[l]);
                base[idx[l] + 8] = in[8][l];
            }
            return;
        } else {
        const __m512d x = reinterpret_cast<__m512d>(in[0]), y = reinterpret_cast<__m512d>(in[1]),
                      z = reinterpret_cast<__m512d>(in[2]), w = reinterpret_cast<__m512d>(in[3]);
        const __m512i low = _mm512_set_epi64(11, 10, 9, 8, 3, 2, 1, 0);
        const __m512i high = _mm512_set_epi64(15, 14, 13, 12, 7, 6, 5, 4);
        const __m512d u0 = _mm512_permutex2var_pd(x, low, y);   // x0..x3 y0..y3
        const __m512d u1 = _mm512_permutex2var_pd(z, low, w);   // z0..z3 w0..w3
        const __m512d u2 = _mm512_permutex2var_pd(x, high, y);  // x4..x7 y4..y7
        const __m512d u3 = _mm512_permutex2var_pd(z, high, w);  // z4..z7 w4..w7
        const __m512i even = _mm512_set_epi64(13, 9, 5, 1, 12, 8, 4, 0);  // lanes 0, 1 of a half
        const __m512i odd = _mm512_set_epi64(15, 11, 7, 3, 14, 10, 6, 2);  // lanes 2, 3
        const __m512d pairs[4] = {_mm512_permutex2var_pd(u0, even, u1), _mm512_permutex2var_pd(u0, odd, u1),
                                  _mm512_permutex2var_pd(u2, even, u3), _mm512_permutex2var_pd(u2, odd, u3)};
        for (int k = 0; k < 4; ++k) {  // pairs[k] = lane 2k's (x y z w), lane 2k+1's
            if (2 * k < lanes) _mm256_storeu_pd(base + idx[2 * k], _mm512_castpd512_pd256(pairs[k]));
            if (2 * k + 1 < lanes) _mm256_storeu_pd(base + idx[2 * k + 1], _mm512_extractf64x4_pd(pairs[k], 1));
        }
        }
    }
};
#endif

/// K registers of W doubles: L = K W lanes (K > 1 issues independent instructions, which
/// hides the latency of the extraction's divide and square-root chain).
template <class D, int K>
struct Pack {
    D v[K];
    static constexpr int L = K * Reg<D>::W;
    Pack() = default;
    Pack(double x) {  // NOLINT: a broadcast, implicit on purpose (scalar constants mix in)
        for (int k = 0; k < K; ++k) v[k] = Reg<D>::splat(x);
    }
};
template <class D, int K>
struct PMask {
    typename Reg<D>::I v[K];
};

#define OPH_PACK_BINARY(op)                                           \
    template <class D, int K>                                         \
    inline Pack<D, K> operator op(const Pack<D, K>& a, const Pack<D, K>& b) { \
        Pack<D, K> r;                                                 \
        for (int k = 0; k < K; ++k) r.v[k] = a.v[k] op b.v[k];        \
        return r;                                                     \
    }
OPH_PACK_BINARY(+)
OPH_PACK_BINARY(-)
OPH_PACK_BINARY(*)
OPH_PACK_BINARY(/)
#undef OPH_PACK_BINARY

// comparisons give lane masks; like the scalar ones they are false where a lane is NaN
#define OPH_PACK_COMPARE(op)                                                \
    template <class D, int K>                                               \
    inline PMask<D, K> operator op(const Pack<D, K>& a, const Pack<D, K>& b) { \
        PMask<D, K> r;                                                      \
        for (int k = 0; k < K; ++k) r.v[k] = a.v[k] op b.v[k];              \
        return r;                                                           \
    }
OPH_PACK_COMPARE(<)
OPH_PACK_COMPARE(>)
OPH_PACK_COMPARE(<=)
OPH_PACK_COMPARE(>=)
#undef OPH_PACK_COMPARE

template <class D, int K>
inline Pack<D, K> operator-(const Pack<D, K>& a) {
    Pack<D, K> r;
    for (int k = 0; k < K; ++k) r.v[k] = -a.v[k];
    return r;
}
#define OPH_MASK_BINARY(op)                                                   \
    template <class D, int K>                                                 \
    inline PMask<D, K> operator op(const PMask<D, K>& a, const PMask<D, K>& b) { \
        PMask<D, K> r;                                                        \
        for (int k = 0; k < K; ++k) r.v[k] = a.v[k] op b.v[k];                \
        return r;                                                             \
    }
OPH_MASK_BINARY(&)
OPH_MASK_BINARY(|)
#undef OPH_MASK_BINARY
template <class D, int K>
inline PMask<D, K> operator!(const PMask<D, K>& a) {
    PMask<D, K> r;
    for (int k = 0; k < K; ++k) r.v[k] = ~a.v[k];
    return r;
}

/// Lane-wise m ? a : b, bitwise (NaN payloads pass through unchanged).
template <class D, int K>
inline Pack<D, K> select(const PMask<D, K>& m, const Pack<D, K>& a, const Pack<D, K>& b) {
    using I = typename Reg<D>::I;
    Pack<D, K> r;
    for (int k = 0; k < K; ++k)
        r.v[k] = reinterpret_cast<D>((m.v[k] & reinterpret_cast<I>(a.v[k])) | (~m.v[k] & reinterpret_cast<I>(b.v[k])));
    return r;
}
template <class D, int K>
inline PMask<D, K> select(const PMask<D, K>& m, const PMask<D, K>& a, const PMask<D, K>& b) {
    return (m & a) | ((!m) & b);
}
template <class D, int K>
inline bool any(const PMask<D, K>& m) {
    typename Reg<D>::I o = m.v[0];
    for (int k = 1; k < K; ++k) o |= m.v[k];
    I64 r = 0;
    for (int l = 0; l < Reg<D>::W; ++l) r |= o[l];
    return r != 0;
}
template <class D, int K>
inline bool all_lanes(const PMask<D, K>& m) {
    for (int k = 0; k < K; ++k)
        for (int l = 0; l < Reg<D>::W; ++l)
            if (m.v[k][l] == 0) return false;
    return true;
}
template <class D, int K>
inline Pack<D, K> sqrt_lanes(const Pack<D, K>& a) {
    Pack<D, K> r;
    for (int k = 0; k < K; ++k) r.v[k] = Reg<D>::sqrt(a.v[k]);
    return r;
}
/// |a|: clears the sign bit.
template <class D, int K>
inline Pack<D, K> abs_lanes(const Pack<D, K>& a) {
    using I = typename Reg<D>::I;
    Pack<D, K> r;
    for (int k = 0; k < K; ++k) r.v[k] = reinterpret_cast<D>(reinterpret_cast<I>(a.v[k]) & static_cast<I64>(0x7fffffffffffffffLL));
    return r;
}

// masks and values in memory (L consecutive lanes)
template <class T> struct Io;
template <class D, int K>
struct Io<Pack<D, K>> {
    using T = Pack<D, K>;
    using M = PMask<D, K>;
    static constexpr int L = T::L;
    static T load(const double* p) {
        T r;
        std::memcpy(r.v, p, sizeof r.v);
        return r;
    }
    static void store(double* p, const T& a) { std::memcpy(p, a.v, sizeof a.v); }
    static M load_mask(const I64* p) {
        M r;
        std::memcpy(r.v, p, sizeof r.v);
        return r;
    }
    static T gather(const double* base, const std::int32_t* idx) {
        T r;
        for (int k = 0; k < K; ++k) r.v[k] = Reg<D>::gather(base, idx + k * Reg<D>::W);
        return r;
    }
    template <int C>
    static void gather_rows(const double* base, const std::int32_t* idx, T (&out)[C]) {
        for (int k = 0; k < K; ++k) {
            D rows[C];
            Reg<D>::template gather_rows<C>(base, idx + k * Reg<D>::W, rows);
            for (int c = 0; c < C; ++c) out[c].v[k] = rows[c];
        }
    }
    /// base[idx + c] = lane's in[c], c < C, for the first `lanes` lanes
    template <int C>
    static void scatter_rows(double* base, const std::int32_t* idx, const T (&in)[C], int lanes) {
        for (int k = 0; k < K && k * Reg<D>::W < lanes; ++k) {
            D rows[C];
            for (int c = 0; c < C; ++c) rows[c] = in[c].v[k];
            Reg<D>::template scatter_rows<C>(base, idx + k * Reg<D>::W, rows, lanes - k * Reg<D>::W);
        }
    }
    /// out[c] = lanes' p[3 l + c]: L consecutive 3-vectors
    static void load_vectors3(const double* p, T (&out)[3]) {
        for (int k = 0; k < K; ++k) {
            D part[3];
            Reg<D>::load_vectors3(p + 3 * k * Reg<D>::W, part);
            for (int c = 0; c < 3; ++c) out[c].v[k] = part[c];
        }
    }
    /// p[3 l + c] = lane l's in[c], l < L
    static void store_vectors3(double* p, const T (&in)[3]) {
        for (int k = 0; k < K; ++k) {
            const D part[3] = {in[0].v[k], in[1].v[k], in[2].v[k]};
            Reg<D>::store_vectors3(p + 3 * k * Reg<D>::W, part);
        }
    }
    static bool lane(const M& m, int l) { return m.v[l / Reg<D>::W][l % Reg<D>::W] != 0; }
    static double value(const T& a, int l) { return a.v[l / Reg<D>::W][l % Reg<D>::W]; }
};

// ---- the same vocabulary for one lane ---------------------------------------------------
inline double select(bool m, double a, double b) { return m ? a : b; }
inline bool select(bool m, bool a, bool b) { return m ? a : b; }
inline bool any(bool m) { return m; }
inline bool all_lanes(bool m) { return m; }
inline double sqrt_lanes(double a) { return __builtin_sqrt(a); }
inline double abs_lanes(double a) { return __builtin_fabs(a); }
template <>
struct Io<double> {
    using T = double;
    using M = bool;
    static constexpr int L = 1;
    static double load(const double* p) { return *p; }
    static void store(double* p, double a) { *p = a; }
    static bool load_mask(const I64* p) { return *p != 0; }
    static double gather(const double* base, const std::int32_t* idx) { return base[*idx]; }
    template <int C>
    static void gather_rows(const double* base, const std::int32_t* idx, double (&out)[C]) {
        for (int c = 0; c < C; ++c) out[c] = base[*idx + c];
    }
    template <int C>
    static void scatter_rows(double* base, const std::int32_t* idx, const double (&in)[C], int lanes) {
        if (lanes > 0)
            for (int c = 0; c < C; ++c) base[*idx + c] = in[c];
    }
    static void load_vectors3(const double* p, double (&out)[3]) {
        for (int c = 0; c < 3; ++c) out[c] = p[c];
    }
    static void store_vectors3(double* p, const double (&in)[3]) {
        for (int c = 0; c < 3; ++c) p[c] = in[c];
    }
    static bool lane(bool m, int) { return m; }
    static double value(double a, int) { return a; }
};

template <class T> using Mask = typename Io<T>::M;

// sin, cos and atan by + - * / and sqrt, and the centres' turn (this path's own copy)
#include "engine/trig_series.inc"

/// Neither NaN nor infinite.
template <class T>
inline Mask<T> is_finite(const T& a) { return abs_lanes(a) <= T(1.7976931348623157e308); }
/// Lane-wise max(a, b) as (a < b ? b : a).
template <class T>
inline T max_lanes(const T& a, const T& b) { return select(a < b, b, a); }

// ---- rotation extraction (engine/rotation.hpp) ---------------------------------------------

// Relative regulariser of the iteration's denominator, on A scaled to max |entry| = 1.
constexpr double kRelativeEpsilon = 1e-9;

/// R(q) column-major into R[9], with q = (x, y, z, w): Eigen's toRotationMatrix, term by term.
template <class T>
inline void rotation_matrix(const T (&q)[4], T (&R)[9]) {
    const T tx = T(2.0) * q[0], ty = T(2.0) * q[1], tz = T(2.0) * q[2];
    const T twx = tx * q[3], twy = ty * q[3], twz = tz * q[3];
    const T txx = tx * q[0], txy = ty * q[0], txz = tz * q[0];
    const T tyy = ty * q[1], tyz = tz * q[1], tzz = tz * q[2];
    R[0] = T(1.0) - (tyy + tzz);  // (0,0)
    R[1] = txy + twz;             // (1,0)
    R[2] = txz - twy;             // (2,0)
    R[3] = txy - twz;             // (0,1)
    R[4] = T(1.0) - (txx + tzz);  // (1,1)
    R[5] = tyz + twx;             // (2,1)
    R[6] = txz + twy;             // (0,2)
    R[7] = tyz - twx;             // (1,2)
    R[8] = T(1.0) - (txx + tyy);  // (2,2)
}

/// Up to max_iterations warm-started steps on each lane (extract_rotation_iterative's
/// contract, lane by lane): A column-major, q = (x, y, z, w) updated in place; iterations
/// and converged per lane on return. A lane stops at its own exit condition; the loop runs
/// while any lane is still stepping. (The method: engine/rotation.hpp.)
template <class T>
inline void extraction_kernel(const T (&A)[9], T (&q)[4], int max_iterations, double tolerance_rad, T& iterations,
                              Mask<T>& converged) {
    // scale = max |A_jk|; a lane with a zero or non-finite A is left unchanged
    T scale = abs_lanes(A[0]);
    Mask<T> finite = is_finite(A[0]);
    for (int j = 1; j < 9; ++j) {
        scale = max_lanes(scale, abs_lanes(A[j]));
        finite = finite & is_finite(A[j]);
    }
    Mask<T> active = finite & (scale > T(0.0));
    iterations = T(0.0);
    converged = active & (!active);  // all false
    // Thresholds relative to A's size (A itself is not rescaled: H scales as s, its 2x2
    // minor as s², its determinant as s³).
    const T eps1 = T(kRelativeEpsilon) * scale;
    const T eps2 = eps1 * scale;
    const T eps3 = eps2 * scale;
    const double tol2 = tolerance_rad * tolerance_rad;
    for (int it = 0; it < max_iterations && any(active); ++it) {
        T R[9];
        rotation_matrix(q, R);
        // M = Rᵀ A (M_jk = column j of R · column k of A); f(δ) = tr(exp(-[δ]) M) ≈
        // tr M - δ·m - ½ δᵀ H δ with m the axial vector of M's antisymmetric part and
        // H = tr(M) I - sym(M). Dot products summed as (x0 y0 + x1 y1) + x2 y2 (the order of
        // Eigen's SSE2 reduction, which the first version of this code used).
        T M[3][3];
        for (int j = 0; j < 3; ++j)
            for (int k = 0; k < 3; ++k)
                M[j][k] = (R[3 * j] * A[3 * k] + R[3 * j + 1] * A[3 * k + 1]) + R[3 * j + 2] * A[3 * k + 2];
        const T m0 = M[1][2] - M[2][1], m1 = M[2][0] - M[0][2], m2 = M[0][1] - M[1][0];
        const T tr = M[0][0] + M[1][1] + M[2][2];
        const T h00 = tr - M[0][0], h11 = tr - M[1][1], h22 = tr - M[2][2];
        const T h01 = T(-0.5) * (M[0][1] + M[1][0]);
        const T h02 = T(-0.5) * (M[0][2] + M[2][0]);
        const T h12 = T(-0.5) * (M[1][2] + M[2][1]);
        // cofactors of the symmetric H: the Sylvester test and the inverse at once
        const T c00 = h11 * h22 - h12 * h12;
        const T c01 = h02 * h12 - h01 * h22;
        const T c02 = h01 * h12 - h02 * h11;
        const T c11 = h00 * h22 - h02 * h02;
        const T c12 = h01 * h02 - h00 * h12;
        const T c22 = h00 * h11 - h01 * h01;
        const T det = h00 * c00 + h01 * c01 + h02 * c02;
        // Newton's step -H⁻¹ m where H is positive definite (near the maximum: quadratic
        // convergence); elsewhere the gradient step of Mueller et al. (2016), -m / |tr M|.
        // Both are formed and one is selected per lane (the other may be inf/NaN, unused); one
        // divide serves both: -1 / det (H⁻¹ = adj(H) / det) or -1 / (|tr M| + eps).
        const Mask<T> newton = (h00 > eps1) & (c22 > eps2) & (det > eps3);
        const T f = T(-1.0) / select(newton, det, abs_lanes(tr) + eps1);
        const T d0 = select(newton, f * (c00 * m0 + c01 * m1 + c02 * m2), m0 * f);
        const T d1 = select(newton, f * (c01 * m0 + c11 * m1 + c12 * m2), m1 * f);
        const T d2 = select(newton, f * (c02 * m0 + c12 * m1 + c22 * m2), m2 * f);
        const T angle2 = (d0 * d0 + d1 * d1) + d2 * d2;
        iterations = select(active, T(it + 1.0), iterations);
        // a step below the tolerance (or NaN) is never applied: that lane is done
        const Mask<T> small = active & (!(angle2 >= T(tol2)));
        converged = select(small, is_finite(angle2), converged);
        const Mask<T> apply = active & (!small);
        // body-frame update R <- R rot(δ) with the quaternion (1, δ/2) normalised: a turn
        // about δ by 2 atan(|δ|/2), equal to exp([δ]) to O(|δ|³), so Newton's fixed point and
        // its quadratic convergence are kept, without a sine or cosine.
        // p = q ⊗ (δ/2, 1), in the operation order of Eigen's SSE2 quaternion product.
        const T bx = T(0.5) * d0, by = T(0.5) * d1, bz = T(0.5) * d2;
        const T ax = q[0], ay = q[1], az = q[2], aw = q[3];
        // (b_w = 1 exactly, so its products are the plain coefficients.)
        const T px = (aw * bx + ay * bz) - (az * by - ax);
        const T py = (aw * by + ay) + (az * bx - ax * bz);
        const T pz = (aw * bz - ay * bx) + (az + ax * by);
        const T pw = (aw - ay * by) - (az * bz + ax * bx);
        // normalised as Eigen does: p / sqrt(|p|²) when |p|² > 0
        const T n2 = (px * px + pz * pz) + (py * py + pw * pw);
        const T n = sqrt_lanes(n2);
        const Mask<T> update = apply & (n2 > T(0.0));
        q[0] = select(update, px / n, q[0]);
        q[1] = select(update, py / n, q[1]);
        q[2] = select(update, pz / n, q[2]);
        q[3] = select(update, pw / n, q[3]);
        // quadratic convergence: after a step of size s the error is about s², so a step below
        // sqrt(tolerance) leaves the answer converged without another pass
        const Mask<T> done = apply & newton & (angle2 < T(tolerance_rad));
        converged = converged | done;
        active = apply & (!done);
    }
}

/// count extractions, L at a time (the tail batch padded with zero matrices, skipped).
template <class T>
void extract_batches(int count, const double* A, double* q, int max_iterations, double tolerance_rad, int* iterations,
                     bool* converged) {
    constexpr int L = Io<T>::L;
    for (int g0 = 0; g0 < count; g0 += L) {
        double a[9][L], c[4][L], its[L];
        for (int l = 0; l < L; ++l) {
            const bool real = g0 + l < count;
            for (int j = 0; j < 9; ++j) a[j][l] = real ? A[9 * (g0 + l) + j] : 0.0;
            for (int j = 0; j < 4; ++j) c[j][l] = real ? q[4 * (g0 + l) + j] : (j == 3 ? 1.0 : 0.0);
        }
        T av[9], cv[4], it;
        for (int j = 0; j < 9; ++j) av[j] = Io<T>::load(a[j]);
        for (int j = 0; j < 4; ++j) cv[j] = Io<T>::load(c[j]);
        Mask<T> conv;
        extraction_kernel<T>(av, cv, max_iterations, tolerance_rad, it, conv);
        for (int j = 0; j < 4; ++j) Io<T>::store(c[j], cv[j]);
        Io<T>::store(its, it);
        for (int l = 0; l < L && g0 + l < count; ++l) {
            for (int j = 0; j < 4; ++j) q[4 * (g0 + l) + j] = c[j][l];
            iterations[g0 + l] = static_cast<int>(its[l]);
            converged[g0 + l] = Io<T>::lane(conv, l);
        }
    }
}

// ---- the group solve -------------------------------------------------------------------------

/// The ellipsoid moment A_i = R(q_i) moment_rest_i (method.md §1), column-major, with
/// moment_rest as mr: rows 0-1 summed (R_r0 v_0 + R_r1 v_1) + R_r2 v_2,
/// row 2 R_20 v_0 + (R_21 v_1 + R_22 v_2), the order of the Eigen code it replaced.
template <class T>
inline void moment_of(const T (&q)[4], const T (&mr)[9], T (&Ai)[9]) {
    T R[9];
    rotation_matrix(q, R);
    for (int j = 0; j < 3; ++j) {
        const T &v0 = mr[3 * j], &v1 = mr[3 * j + 1], &v2 = mr[3 * j + 2];
        Ai[3 * j] = (R[0] * v0 + R[3] * v1) + R[6] * v2;
        Ai[3 * j + 1] = (R[1] * v0 + R[4] * v1) + R[7] * v2;
        Ai[3 * j + 2] = R[2] * v0 + (R[5] * v1 + R[8] * v2);
    }
}

/// Every particle's A_i into moment (n x 9), which the group solve gathers for each member:
/// L consecutive particles at a time (the last block's spare lanes repeat its last particle,
/// not stored).
template <class T>
void particle_moments(int n, const double* q, const double* moment_rest, double* moment) {
    constexpr int L = Io<T>::L;
    for (int first = 0; first < n; first += L) {
        std::int32_t i4[L], i9[L];
        for (int l = 0; l < L; ++l) {
            const int i = first + l < n ? first + l : n - 1;
            i4[l] = 4 * i;
            i9[l] = 9 * i;
        }
        T qi[4], mr[9], Ai[9];
        Io<T>::template gather_rows<4>(q, i4, qi);
        Io<T>::template gather_rows<9>(moment_rest, i9, mr);
        moment_of(qi, mr, Ai);
        Io<T>::template scatter_rows<9>(moment, i9, Ai, n - first);
    }
}

/// e = v in the lanes where valid (every lane when the batch has no padding: kFull).
template <bool kFull, class T>
inline void keep_if(const Mask<T>& valid, T& e, const T& v) {
    if constexpr (kFull) {
        (void)valid;
        e = v;
    } else {
        e = select(valid, v, e);
    }
}

/// Batch b of the layout: c, A, R_G and the goals of its L groups (see group_kernel.hpp).
/// kFull: every slot of every lane holds a member (no padding to mask).
/// Returns the batch's extraction iterations.
template <class T, bool kFull>
long solve_batch(const GroupLayoutView& G, const GroupSolveArgs& a, int b) {
    using IO = Io<T>;
    constexpr int L = IO::L;
    const int s0 = G.batch_slots[b], s1 = G.batch_slots[b + 1];
    // c = Σ w_i p_i / M (m), member by member; the gathered p_i kept for the A pass
    T cx(0.0), cy(0.0), cz(0.0);
    for (int s = s0; s < s1; ++s) {
        const Mask<T> valid = IO::load_mask(G.valid + s * L);
        const std::int32_t* i3 = G.index3 + s * L;
        const T w = IO::load(G.weight + s * L);
        T p[3];
        IO::template gather_rows<3>(a.p, i3, p);
        double* cache = a.scratch + s * 3 * L;
        for (int d = 0; d < 3; ++d) IO::store(cache + d * L, p[d]);
        keep_if<kFull>(valid, cx, cx + w * p[0]);
        keep_if<kFull>(valid, cy, cy + w * p[1]);
        keep_if<kFull>(valid, cz, cz + w * p[2]);
    }
    const T M = IO::load(G.group_mass + b * L);
    cx = cx / M;
    cy = cy / M;
    cz = cz / M;
    // A column j, row r: Σ (A_i[r, j] + d_r x̄_j) with d = w_i (p_i - c), x̄ = x̄_i - c̄
    T A[9];
    for (T& e : A) e = T(0.0);
    for (int s = s0; s < s1; ++s) {
        const Mask<T> valid = IO::load_mask(G.valid + s * L);
        T Ai[9];
        IO::template gather_rows<9>(a.moment, G.index9 + s * L, Ai);
        const T w = IO::load(G.weight + s * L);
        const double* cache = a.scratch + s * 3 * L;
        const T d[3] = {w * (IO::load(cache) - cx), w * (IO::load(cache + L) - cy), w * (IO::load(cache + 2 * L) - cz)};
        for (int j = 0; j < 3; ++j) {
            const T r = IO::load(G.rest + (s * 3 + j) * L);
            for (int row = 0; row < 3; ++row) {
                T& e = A[3 * j + row];
                keep_if<kFull>(valid, e, e + (Ai[3 * j + row] + d[row] * r));
            }
        }
    }
    // R_G from A, warm-started from last projection's R_G
    const int g0 = b * L;
    double qa[4][L];
    for (int l = 0; l < L; ++l)
        for (int c = 0; c < 4; ++c) qa[c][l] = g0 + l < G.groups ? a.group_q[4 * (g0 + l) + c] : (c == 3 ? 1.0 : 0.0);
    T q[4];
    for (int c = 0; c < 4; ++c) q[c] = IO::load(qa[c]);
    T iterations;
    Mask<T> converged;
    extraction_kernel<T>(A, q, a.rotation_iterations, a.tolerance_rad, iterations, converged);
    T R[9];
    rotation_matrix(q, R);
    double its[L];
    IO::store(its, iterations);
    long total = 0;
    for (int c = 0; c < 4; ++c) IO::store(qa[c], q[c]);
    for (int l = 0; l < L && g0 + l < G.groups; ++l) {
        for (int c = 0; c < 4; ++c) a.group_q[4 * (g0 + l) + c] = qa[c][l];
        total += static_cast<long>(its[l]);
    }
    // goals g_i + c with g_i = R x̄: rows 0-1 summed (R_r0 x̄_0 + R_r1 x̄_1) + R_r2 x̄_2, row 2
    // as R_20 x̄_0 + (R_21 x̄_1 + R_22 x̄_2) (the orders of the Eigen code this replaced)
    for (int s = s0; s < s1; ++s) {
        const T r0 = IO::load(G.rest + (s * 3 + 0) * L);
        const T r1 = IO::load(G.rest + (s * 3 + 1) * L);
        const T r2 = IO::load(G.rest + (s * 3 + 2) * L);
        double* out = a.scratch + s * 3 * L;  // (over the slot's p cache, read above)
        IO::store(out + 0 * L, ((R[0] * r0 + R[3] * r1) + R[6] * r2) + cx);
        IO::store(out + 1 * L, ((R[1] * r0 + R[4] * r1) + R[7] * r2) + cy);
        IO::store(out + 2 * L, (R[2] * r0 + (R[5] * r1 + R[8] * r2)) + cz);
    }
    return total;
}

/// Every particle moved toward its goals, in particle order: their sum (its goals added in
/// group order onto zero, the order in which one group at a time would have added them: a
/// gather per particle, not a scatter per member, so no read-modify-write chains through
/// memory), then p_i + k' (ḡ_i - p_i) with ḡ_i = (1 / n_i) times the sum, component by
/// component.
inline void move_toward_goals(const GroupLayoutView& G, const GroupSolveArgs& a) {
    const int L = G.lanes;
    for (int i = 0; i < G.particles; ++i) {
        double x = 0.0, y = 0.0, z = 0.0;
        for (int k = G.goal_offsets[i]; k < G.goal_offsets[i + 1]; ++k) {
            const double* goal = a.scratch + G.goal_cells[k];  // (x, y, z) at stride L
            x = x + goal[0];
            y = y + goal[L];
            z = z + goal[2 * L];
        }
        const double inv = a.inv_group_count[i];
        double* p = a.p + 3 * i;
        p[0] = p[0] + a.k_lin * (inv * x - p[0]);
        p[1] = p[1] + a.k_lin * (inv * y - p[1]);
        p[2] = p[2] + a.k_lin * (inv * z - p[2]);
    }
}

template <class T>
long solve_groups(const GroupLayoutView& G, const GroupSolveArgs& a) {
    long total = 0;
    for (int b = 0; b < G.batches; ++b)
        total += G.batch_full[b] ? solve_batch<T, true>(G, a, b) : solve_batch<T, false>(G, a, b);
    move_toward_goals(G, a);
    return total;
}

// ---- the centres' turn ---------------------------------------------------------------------

/// out = a ⊗ b, (x, y, z, w), in the operation order of Eigen's SSE2 quaternion product.
template <class T>
inline void quat_product(const T (&a)[4], const T (&b)[4], T (&out)[4]) {
    const T &ax = a[0], &ay = a[1], &az = a[2], &aw = a[3];
    const T &bx = b[0], &by = b[1], &bz = b[2], &bw = b[3];
    out[0] = (aw * bx + ay * bz) - (az * by - ax * bw);
    out[1] = (aw * by + ay * bw) + (az * bx - ax * bz);
    out[2] = (aw * bz - ay * bx) + (az * bw + ax * by);
    out[3] = (aw * bw - ay * by) - (az * bz + ax * bx);
}

/// Groups g0 .. g0 + L - 1 (the tail repeats the last group, not stored): their centres'
/// q_c <- turn_short_arc(q_c, R_G ⊗ R̄_c, k') (engine/trig_series.inc: the normalised lerp
/// within 1.6 degrees, else the slerp), the product in the operation order of Eigen's SSE2
/// quaternion product, as step.cpp's scalar turn forms it.
template <class T>
void turn_batch(const CentreTurnArgs& a, int g0) {
    using IO = Io<T>;
    constexpr int L = IO::L;
    const int lanes = a.groups - g0 < L ? a.groups - g0 : L;
    std::int32_t cq[L], gq[L];
    for (int l = 0; l < L; ++l) {
        const int g = g0 + (l < lanes ? l : lanes - 1);
        cq[l] = 4 * a.centre[g];
        gq[l] = 4 * g;
    }
    bool shared = false;  // a lane reading the orientation another lane writes
    for (int l = 1; l < lanes; ++l)
        for (int e = 0; e < l; ++e) shared = shared || cq[l] == cq[e];
    if (shared) {
        for (int l = 0; l < lanes; ++l) a.scalar_turn(a.user, g0 + l);
        return;
    }
    T rg[4], rc[4], qc[4];
    IO::template gather_rows<4>(a.group_q, gq, rg);
    IO::template gather_rows<4>(a.rest_orientation, cq, rc);
    IO::template gather_rows<4>(a.orientation, cq, qc);
    T goal[4], out[4];
    quat_product(rg, rc, goal);
    turn_short_arc(qc, goal, a.k_lin, out);
    IO::template scatter_rows<4>(a.orientation, cq, out, lanes);
}

template <class T>
void turn_centres(const CentreTurnArgs& a) {
    for (int g0 = 0; g0 < a.groups; g0 += Io<T>::L) turn_batch<T>(a, g0);
}

// ---- the blend --------------------------------------------------------------------------

/// Block q of batch b, L vertices: p = Σ_k w_k (x_j + R_j o_k), slot by slot in the model's
/// order, each term as the scalar blend forms it (R_j o_k row by row as
/// (R_i0 o_0 + R_i1 o_1) + R_i2 o_2, then x_j + that, times w_k, added into p, which starts
/// at 0). kFull: no slot is padding.
template <class T, bool kFull>
void skin_block(const SkinLayoutView& S, const double* frames, double* positions, int b, int q) {
    using IO = Io<T>;
    constexpr int L = IO::L;
    const int first = b * S.stride + q * L;  // the block's first vertex
    T p[3] = {T(0.0), T(0.0), T(0.0)};
    for (int s = S.batch_slots[b]; s < S.batch_slots[b + 1]; ++s) {
        const int cell = s * S.stride + q * L;
        const std::int32_t* idx = S.index12 + cell;
        T f[12];  // R_j's columns, then x_j
        IO::template gather_rows<12>(frames, idx, f);
        const T* c0 = f;
        const T* c1 = f + 3;
        const T* c2 = f + 6;
        const T* x = f + 9;
        const T w = IO::load(S.weight + cell);
        const T o0 = IO::load(S.offset + (s * 3 + 0) * S.stride + q * L);
        const T o1 = IO::load(S.offset + (s * 3 + 1) * S.stride + q * L);
        const T o2 = IO::load(S.offset + (s * 3 + 2) * S.stride + q * L);
        for (int i = 0; i < 3; ++i) {
            const T t = (c0[i] * o0 + c1[i] * o1) + c2[i] * o2;
            const T term = w * (x[i] + t);
            if constexpr (kFull) {
                p[i] = p[i] + term;
            } else {
                p[i] = select(IO::load_mask(S.valid + cell), p[i] + term, p[i]);
            }
        }
    }
    if (first + L <= S.vertices) {
        IO::store_vectors3(positions + 3 * first, p);
        return;
    }
    for (int l = 0; l < L && first + l < S.vertices; ++l)
        for (int i = 0; i < 3; ++i) positions[3 * (first + l) + i] = IO::value(p[i], l);
}

template <class T>
void skin_vertices(const SkinLayoutView& S, const double* frames, double* positions) {
    constexpr int L = Io<T>::L;
    static_assert(L <= 8 && 8 % L == 0, "the skin layout's batches are 8 vertices (kSkinStride) wide");
    for (int b = 0; b < S.batches; ++b)
        for (int q = 0; q * L < S.stride && b * S.stride + q * L < S.vertices; ++q)
            S.batch_full[b] ? skin_block<T, true>(S, frames, positions, b, q)
                            : skin_block<T, false>(S, frames, positions, b, q);
}

/// n vectors in place, L at a time (the last block's spare lanes repeat its last vector and
/// are not stored).
template <class T>
void normalize_vectors(int n, double* v) {
    using IO = Io<T>;
    constexpr int L = IO::L;
    for (int first = 0; first < n; first += L) {
        const bool whole = first + L <= n;
        T c[3];
        if (whole) {
            IO::load_vectors3(v + 3 * first, c);
        } else {
            std::int32_t idx[L];
            for (int l = 0; l < L; ++l) idx[l] = 3 * (first + l < n ? first + l : n - 1);
            IO::template gather_rows<3>(v, idx, c);
        }
        const T len = sqrt_lanes((c[0] * c[0] + c[1] * c[1]) + c[2] * c[2]);
        const Mask<T> usable = (len > T(0.0)) & is_finite(len);
        const T out[3] = {select(usable, c[0] / len, T(0.0)), select(usable, c[1] / len, T(1.0)),
                          select(usable, c[2] / len, T(0.0))};
        if (whole) {
            IO::store_vectors3(v + 3 * first, out);
            continue;
        }
        for (int l = 0; l < L && first + l < n; ++l)
            for (int i = 0; i < 3; ++i) v[3 * (first + l) + i] = IO::value(out[i], l);
    }
}

// ---- the particles' prediction and integration ---------------------------------------------

/// L consecutive 3-vectors from p + 3 first (lanes past `lanes` repeat the last one).
template <class T>
inline void load_block3(const double* p, int first, int lanes, T (&out)[3]) {
    constexpr int L = Io<T>::L;
    if (lanes == L) return Io<T>::load_vectors3(p + 3 * first, out);
    std::int32_t idx[L];
    for (int l = 0; l < L; ++l) idx[l] = 3 * (first + (l < lanes ? l : lanes - 1));
    Io<T>::template gather_rows<3>(p, idx, out);
}
/// The first `lanes` of L consecutive 3-vectors into p + 3 first.
template <class T>
inline void store_block3(double* p, int first, int lanes, const T (&in)[3]) {
    if (lanes == Io<T>::L) return Io<T>::store_vectors3(p + 3 * first, in);
    for (int l = 0; l < lanes; ++l)
        for (int c = 0; c < 3; ++c) p[3 * (first + l) + c] = Io<T>::value(in[c], l);
}
/// The 4-double rows of particles first .. first + L - 1 (lanes past `lanes` repeat the last).
template <class T>
inline void block_rows4(int first, int lanes, std::int32_t (&idx)[Io<T>::L]) {
    for (int l = 0; l < Io<T>::L; ++l) idx[l] = 4 * (first + (l < lanes ? l : lanes - 1));
}

/// (x, y, z, w) normalised as Eigen's normalized(): q / sqrt(n2) where n2 = (x x + z z) +
/// (y y + w w) > 0, else unchanged.
template <class T>
inline void normalized_quat(T (&q)[4]) {
    const T n2 = (q[0] * q[0] + q[2] * q[2]) + (q[1] * q[1] + q[3] * q[3]);
    const T n = sqrt_lanes(n2);
    const auto scaled = n2 > T(0.0);
    for (T& c : q) c = select(scaled, c / n, c);
}

template <class T>
void predict_block(const ParticleMotionArgs& a, int first) {
    using IO = Io<T>;
    constexpr int L = IO::L;
    constexpr double kHalfPi = 1.5707963267948966;
    const int lanes = a.n - first < L ? a.n - first : L;
    const T h(a.h);
    T w[3];  // h ω
    load_block3(a.omega, first, lanes, w);
    for (T& c : w) c = h * c;
    const T half = T(0.5) * sqrt_lanes((w[0] * w[0] + w[1] * w[1]) + w[2] * w[2]);
    // a lane beyond the series' range (or NaN) is predicted again below by the scalar step
    const auto in_series = half <= T(kHalfPi);
    // quat_exp(h ω): the series' first terms below a half angle of 1e-4, else the series
    const T h2 = half * half;
    const auto first_terms = half < T(1e-4);
    T s = T(0.5) * (T(1.0) - h2 / T(6.0));
    T e[4];
    e[3] = (T(1.0) - h2 / T(2.0)) + (h2 * h2) / T(24.0);
    if (!all_lanes(first_terms)) {
        s = select(first_terms, s, T(0.5) * sinc_series(half));
        e[3] = select(first_terms, e[3], cos_series(half));
    }
    for (int c = 0; c < 3; ++c) e[c] = s * w[c];
    std::int32_t rows[L];
    block_rows4<T>(first, lanes, rows);
    T q[4], out[4];
    IO::template gather_rows<4>(a.q, rows, q);
    quat_product(e, q, out);
    normalized_quat(out);
    IO::template scatter_rows<4>(a.pq, rows, out, lanes);
    T x[3], v[3], p[3];
    load_block3(a.x, first, lanes, x);
    load_block3(a.v, first, lanes, v);
    for (int c = 0; c < 3; ++c) p[c] = x[c] + h * v[c];
    store_block3(a.p, first, lanes, p);
    // libm's sin and cos (quat_exp's far branch): the scalar step's own code, over this lane's
    // stores (each particle's prediction reads and writes its own entries only)
    for (int l = 0; l < lanes; ++l)
        if (!IO::lane(in_series, l)) a.scalar_predict(a.user, first + l);
}

template <class T>
void predict_particles(const ParticleMotionArgs& a) {
    for (int first = 0; first < a.n; first += Io<T>::L) predict_block<T>(a, first);
}

/// quat_log_short(r) (engine/math.hpp) lane by lane: the rotation vector of r on its short arc.
template <class T>
inline void log_short(T (&r)[4], T (&out)[3]) {
    const auto flip = r[3] < T(0.0);
    for (T& c : r) c = select(flip, -c, c);
    const T s = sqrt_lanes((r[0] * r[0] + r[1] * r[1]) + r[2] * r[2]);
    const auto tiny = s < T(1e-12);
    // angle ~ 2 s / w for a tiny s
    const T w_floor = select(r[3] < T(1e-300), T(1e-300), r[3]);
    // angle = 4 atan(z), z = s / (|r| + w), by the series' first terms below z = 1e-3
    const T z = s / (sqrt_lanes(s * s + r[3] * r[3]) + r[3]);
    const T z2 = z * z;
    const auto short_series = z < T(1e-3);
    T atan_z = z + (z * z2) * (T(-1.0 / 3.0) + z2 / T(5.0));
    if (!all_lanes(short_series | tiny)) atan_z = select(short_series, atan_z, atan_unit(z));
    const T factor = (T(4.0) * atan_z) / s;
    for (int c = 0; c < 3; ++c) out[c] = select(tiny, (T(2.0) * r[c]) / w_floor, r[c] * factor);
}

template <class T>
void integrate_block(const ParticleMotionArgs& a, int first) {
    using IO = Io<T>;
    constexpr int L = IO::L;
    const int lanes = a.n - first < L ? a.n - first : L;
    const T inv_h(a.inv_h);
    T x[3], p[3], v[3];
    load_block3(a.x, first, lanes, x);
    load_block3(a.p, first, lanes, p);
    for (int c = 0; c < 3; ++c) v[c] = (p[c] - x[c]) * inv_h;
    store_block3(a.v, first, lanes, v);
    store_block3(a.x, first, lanes, p);
    std::int32_t rows[L];
    block_rows4<T>(first, lanes, rows);
    T pq[4], q[4], r[4], omega[3];
    IO::template gather_rows<4>(a.pq, rows, pq);
    IO::template gather_rows<4>(a.q, rows, q);
    for (int c = 0; c < 3; ++c) q[c] = -q[c];  // q̄
    quat_product(pq, q, r);
    log_short(r, omega);
    for (T& c : omega) c = c * inv_h;
    store_block3(a.omega, first, lanes, omega);
    IO::template scatter_rows<4>(a.q, rows, pq, lanes);
}

template <class T>
void integrate_particles(const ParticleMotionArgs& a) {
    for (int first = 0; first < a.n; first += Io<T>::L) integrate_block<T>(a, first);
}

/// TTurn: the centres' turn's lane type (by default the solve's). kLaneMotion: the
/// prediction and integration on T's lanes (else none: the step's scalar loops, quicker than
/// lanes of one or two that form every branch).
template <class T, class TTurn = T, bool kLaneMotion = true>
constexpr GroupKernel make_kernel() {
    return GroupKernel{Io<T>::L,         &solve_groups<T>,  &extract_batches<T>,    &particle_moments<T>,
                       &skin_vertices<T>, &normalize_vectors<T>, &turn_centres<TTurn>,
                       kLaneMotion ? &predict_particles<T> : nullptr, kLaneMotion ? &integrate_particles<T> : nullptr};
}

}  // namespace oph::kernels::OPH_KERNEL_NS
