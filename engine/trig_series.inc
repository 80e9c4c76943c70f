// Trigonometry by + - * / and sqrt alone, written once over a lane type T (double, or a
// SIMD path's Pack of lanes), so that every lane performs the same IEEE operations in the
// same order as the scalar code and gives its bits. libm's sin, acos and atan2 are neither
// lane-wise nor sure to agree between CPUs (glibc picks an FMA or a plain variant at load time);
// these are, and agree with libm to a few ulp (tests/test_trig_series.cpp).
//
// Included INSIDE a namespace, once per translation unit (no include guard, no includes):
// each SIMD path's kernel namespace (engine/group_kernel_impl.hpp) gets its own copy compiled
// with its flags, and engine/math.hpp's scalar copy lives in oph::trig, so no inline function
// compiled for a wide path can stand in for a baseline one at link time. The enclosing
// namespace provides sqrt_lanes(T) (correctly rounded) and select(mask, T, T), where mask is
// what T's comparisons give. Its translation units must not contract a * b + c into FMA
// (CMakeLists.txt: -ffp-contract=off).

/// (-1)^k / n! for n = 2k or 2k + 1 (n! is exact up to 18!, and the few roundings above
/// that move only terms below 1e-17).
constexpr double signed_inverse_factorial(int n) {
    double f = 1.0;
    for (int i = 2; i <= n; ++i) f *= static_cast<double>(i);
    return ((n / 2) % 2 == 0 ? 1.0 : -1.0) / f;
}

/// The series' coefficients, formed at compile time: sin's (-1)^k / (2k+1)!, cos's
/// (-1)^k / (2k)! and atan's (-1)^k / (2k+1), k from 0.
struct TrigSeriesCoefficients {
    double sin[11], cos[12], atan[20];
};
constexpr TrigSeriesCoefficients trig_series_coefficients() {
    TrigSeriesCoefficients c{};
    for (int k = 0; k < 11; ++k) c.sin[k] = signed_inverse_factorial(2 * k + 1);
    for (int k = 0; k < 12; ++k) c.cos[k] = signed_inverse_factorial(2 * k);
    for (int k = 0; k < 20; ++k) c.atan[k] = (k % 2 == 0 ? 1.0 : -1.0) / (2 * k + 1);
    return c;
}
inline constexpr TrigSeriesCoefficients kTrigSeries = trig_series_coefficients();

/// Σ_{k<N} c[k] y^k by Estrin's scheme (pairs c0 + c1 y, then pairs of pairs times y², ...),
/// so its chain of dependent operations grows with log2 N, not N as Horner's does; pow2[j]
/// holds y^(2^j). A fixed order of operations: every lane and the scalar code give its bits.
constexpr int largest_power_of_two_below(int n) {
    int h = 1;
    while (2 * h < n) h *= 2;
    return h;
}
constexpr int log2_exact(int h) { return h <= 1 ? 0 : 1 + log2_exact(h / 2); }
template <int N, class T>
inline T estrin(const double* c, const T* pow2) {
    if constexpr (N == 1) {
        return T(c[0]);
    } else {
        constexpr int H = largest_power_of_two_below(N);
        return estrin<H>(c, pow2) + pow2[log2_exact(H)] * estrin<N - H>(c + H, pow2);
    }
}
/// Σ_{k<N} c[k] y^k, the powers y, y², y⁴, ... formed first.
template <int N, class T>
inline T estrin_polynomial(const double* c, const T& y) {
    T pow2[5] = {y, y, y, y, y};
    for (int j = 1; j < 5 && (1 << j) < N; ++j) pow2[j] = pow2[j - 1] * pow2[j - 1];
    return estrin<N>(c, pow2);
}

// Each series below is its first term plus the rest as one small correction, c0 + y Q(y):
// the last rounding is then that of the first term, and Q's own roundings scale with y.

/// sin(x) / x for |x| <= pi/2: the Taylor series to x^20 in y = x² (truncation below
/// 1.3e-18 at pi/2). 1 at x = 0, so it also serves where x is tiny.
template <class T>
inline T sinc_series(const T& x) {
    const T y = x * x;
    return T(1.0) + y * estrin_polynomial<10>(kTrigSeries.sin + 1, y);
}

/// sin(x) for |x| <= pi/2: x + x³ Q(x²).
template <class T>
inline T sin_series(const T& x) {
    const T y = x * x;
    return x + (x * y) * estrin_polynomial<10>(kTrigSeries.sin + 1, y);
}

/// cos(x) for |x| <= pi/2: the Taylor series to x^22 in x² (truncation below 1e-19 at pi/2).
template <class T>
inline T cos_series(const T& x) {
    const T y = x * x;
    return T(1.0) + y * estrin_polynomial<11>(kTrigSeries.cos + 1, y);
}

/// atan(u) for |u| <= tan(pi/8) = 0.414: the Taylor series to u^39 (truncation below 1.3e-17
/// of the result).
template <class T>
inline T atan_series(const T& u) {
    const T y = u * u;
    return u + (u * y) * estrin_polynomial<19>(kTrigSeries.atan + 1, y);
}

/// atan(z) for z in [0, 1]: the angle halved, tan(a/2) = z / (1 + sqrt(1 + z²)), so the
/// series runs on tan(atan(z) / 2) <= tan(pi/8).
template <class T>
inline T atan_unit(const T& z) {
    const T one(1.0);
    const T half = z / (one + sqrt_lanes(one + z * z));
    return T(2.0) * atan_series(half);
}

/// atan2(y, x) for x >= 0, y >= 0, not both 0, in [0, pi/2]: twice the atan of
/// tan(angle / 2) = y / (|(x, y)| + x), which is at most 1.
template <class T>
inline T atan2_first_quadrant(const T& y, const T& x) {
    const T r = sqrt_lanes(x * x + y * y);
    return T(2.0) * atan_unit(y / (r + x));
}

/// out = from q toward g by t in [0, 1] on the short arc, normalised (method.md §1, the
/// centre's turn by k'): the normalised lerp (1 - t) q + t g where q · g (taken >= 0)
/// exceeds 0.9999 (within about 1.6 degrees, where it equals the slerp to 1e-8 of the
/// angle), else the slerp's sin((1 - t) θ) q + sin(t θ) g, whose common factor 1 / sin θ the
/// normalisation takes out. θ = 4 atan(tan(θ/4)), tan(θ/4) = sin(θ/2) / (1 + cos(θ/2)) from
/// the half angle's sqrt((1 ∓ cos θ) / 2): two independent roots and one divide. Quaternions
/// are (x, y, z, w); the dot product and the norm pair their terms as Eigen's SSE2 code does
/// ((x x' + z z') + (y y' + w w')). g is flipped in place onto q's arc.
template <class T>
inline void turn_short_arc(const T (&q)[4], T (&g)[4], double t, T (&out)[4]) {
    T d = (q[0] * g[0] + q[2] * g[2]) + (q[1] * g[1] + q[3] * g[3]);
    const auto flip = d < T(0.0);
    for (int c = 0; c < 4; ++c) g[c] = select(flip, -g[c], g[c]);
    d = select(flip, -d, d);
    const auto near = d > T(0.9999);
    T a(1.0 - t), b(t);  // the lerp's weights
    if (!all_lanes(near)) {
        const T one(1.0), half(0.5);
        const T ds = select(near, T(0.0), d);  // the near lanes keep the lerp: any cos θ serves
        const T sin_half = sqrt_lanes((one - ds) * half), cos_half = sqrt_lanes((one + ds) * half);
        const T theta = T(4.0) * atan_series(sin_half / (one + cos_half));  // θ <= pi/2
        a = select(near, a, sin_series(T(1.0 - t) * theta));
        b = select(near, b, sin_series(T(t) * theta));
    }
    T r[4];
    for (int c = 0; c < 4; ++c) r[c] = a * q[c] + b * g[c];
    const T n2 = (r[0] * r[0] + r[2] * r[2]) + (r[1] * r[1] + r[3] * r[3]);
    const T inverse_norm = T(1.0) / sqrt_lanes(n2);
    const auto scaled = n2 > T(0.0);
    for (int c = 0; c < 4; ++c) out[c] = select(scaled, r[c] * inverse_norm, r[c]);
}
