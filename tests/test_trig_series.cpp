// engine/trig_series.inc, the trigonometry by + - * / and sqrt that every SIMD path's lanes
// and the scalar step share (math.hpp's copy): each function against the C library's long
// double (x87, 64-bit mantissa) result over its whole stated range, and the short-arc turn
// and the quaternion exp and log against their defining formulas.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "engine/math.hpp"

namespace oph {
namespace {

constexpr double kUlp1 = 2.220446049250313e-16;  // one ulp at 1
constexpr double kHalfPi = 1.5707963267948966;

// Largest |f(x) - ref(x)| over n points evenly across [lo, hi], in units of `unit`.
template <class F, class R>
double worst_error(F f, R ref, double lo, double hi, int n, double unit) {
    double worst = 0.0;
    for (int i = 0; i <= n; ++i) {
        const double x = lo + (hi - lo) * i / n;
        worst = std::max(worst, static_cast<double>(std::fabs(static_cast<long double>(f(x)) - ref(x))) / unit);
    }
    return worst;
}

TEST(TrigSeries, SineAndCosineAreWithinTwoUlpOfOneAcrossTheirRange) {
    const auto sin_ref = [](double x) { return sinl(static_cast<long double>(x)); };
    const auto cos_ref = [](double x) { return cosl(static_cast<long double>(x)); };
    EXPECT_LE(worst_error([](double x) { return trig::sin_series(x); }, sin_ref, -kHalfPi, kHalfPi, 200001, kUlp1), 2.0);
    EXPECT_LE(worst_error([](double x) { return trig::cos_series(x); }, cos_ref, -kHalfPi, kHalfPi, 200001, kUlp1), 2.0);
    // sin(x)/x relative to its value, down to tiny x (the quaternion exp's sin(angle/2)/angle)
    for (double x : {1e-300, 1e-150, 1e-20, 1e-8, 1e-4, 0.01, 0.3, 1.0, kHalfPi}) {
        const long double want = x < 1e-8 ? 1.0L - static_cast<long double>(x) * x / 6.0L : sinl(static_cast<long double>(x)) / x;
        EXPECT_LE(std::fabs(static_cast<long double>(trig::sinc_series(x)) - want) / want, 2.0 * kUlp1) << x;
    }
    EXPECT_EQ(trig::sin_series(0.0), 0.0);
    EXPECT_EQ(trig::cos_series(0.0), 1.0);
}

TEST(TrigSeries, ArcTangentIsWithinAFewUlpOfItsValue) {
    // relative error over the first quadrant, both sides of the diagonal and near the axes
    double worst = 0.0;
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int i = 0; i < 200000; ++i) {
        const double y = i < 1000 ? 1e-9 * u(rng) : u(rng), x = i % 7 == 0 ? 1e-9 * u(rng) : u(rng);
        const long double want = atan2l(static_cast<long double>(y), static_cast<long double>(x));
        worst = std::max(worst, static_cast<double>(std::fabs(trig::atan2_first_quadrant(y, x) - want) / want));
    }
    EXPECT_LE(worst / kUlp1, 4.0);
    EXPECT_EQ(trig::atan2_first_quadrant(0.0, 1.0), 0.0);
    EXPECT_NEAR(trig::atan2_first_quadrant(1.0, 0.0), kHalfPi, 2 * kUlp1);
    EXPECT_NEAR(trig::atan_unit(1.0), kHalfPi / 2, kUlp1);
}

// The slerp by its definition, in long double: sin((1-t)θ)/sinθ a + sin(tθ)/sinθ b on the
// short arc, θ = acos(a·b).
Eigen::Vector4d slerp_reference(const Quat& a, Quat b, double t) {
    long double d = 0;
    for (int c = 0; c < 4; ++c) d += static_cast<long double>(a.coeffs()[c]) * b.coeffs()[c];
    if (d < 0) {
        b.coeffs() = -b.coeffs();
        d = -d;
    }
    const long double theta = acosl(std::min(d, 1.0L)), s = sinl(theta);
    Eigen::Vector4d r;
    for (int c = 0; c < 4; ++c)
        r[c] = static_cast<double>(sinl((1 - t) * theta) / s * a.coeffs()[c] + sinl(t * theta) / s * b.coeffs()[c]);
    return r.normalized();
}

TEST(TrigSeries, TheShortArcTurnIsTheSlerpFromTwoDegreesToHalfATurn) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    double worst = 0.0;
    int slerps = 0;
    for (int i = 0; i < 20000; ++i) {
        const Quat a = Quat(u(rng), u(rng), u(rng), u(rng)).normalized();
        // a turn of 2 to 360 degrees (a quaternion 1 to 180 degrees from a, so both arcs)
        const double angle = 0.035 + (2 * M_PI - 0.035) * (0.5 + 0.5 * u(rng));
        const Quat b = (Quat(Eigen::AngleAxisd(angle, Vec3(u(rng), u(rng), u(rng)).normalized())) * a).normalized();
        const double t = 0.5 + 0.5 * u(rng);
        if (std::abs(a.dot(b)) > 0.9999) continue;
        ++slerps;
        const Quat got = quat_toward(a, b, t);
        worst = std::max(worst, (got.coeffs() - slerp_reference(a, b, t)).cwiseAbs().maxCoeff());
        EXPECT_NEAR(got.norm(), 1.0, 2 * kUlp1);
    }
    EXPECT_GT(slerps, 19000);
    EXPECT_LE(worst, 8 * kUlp1);
    // the ends: t = 0 is a, t = 1 is b on a's arc
    const Quat a = quat_exp(Vec3(0.3, -0.2, 0.1)), b = quat_exp(Vec3(-1.0, 2.0, 0.5));
    EXPECT_LE((quat_toward(a, b, 0.0).coeffs() - a.coeffs()).cwiseAbs().maxCoeff(), 2 * kUlp1);
    EXPECT_LE((quat_toward(a, b, 1.0).coeffs() - (a.dot(b) < 0 ? -b.coeffs() : b.coeffs())).cwiseAbs().maxCoeff(), 4 * kUlp1);
    // within the lerp's range, and at the goal itself: no division by sin θ = 0
    EXPECT_TRUE(quat_toward(a, a, 0.4).coeffs().allFinite());
    EXPECT_LE((quat_toward(a, a, 0.4).coeffs() - a.coeffs()).cwiseAbs().maxCoeff(), 2 * kUlp1);
}

TEST(TrigSeries, QuaternionExpAndLogAreInverseAndMatchTheirFormulas) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    double worst_exp = 0.0, worst_log = 0.0;
    for (int i = 0; i < 20000; ++i) {
        const Vec3 axis = Vec3(u(rng), u(rng), u(rng)).normalized();
        // below pi (the log's short arc), many on both sides of the log's switch at z = 1e-3
        const double angle = (i % 4 == 0 ? 1e-6 : i % 4 == 1 ? 0.008 : M_PI) * std::abs(u(rng));
        const Vec3 w = angle * axis;
        const Quat q = quat_exp(w);
        const long double half = 0.5L * angle;
        const long double s = angle > 0 ? sinl(half) / angle : 0.5L;
        worst_exp = std::max({worst_exp, std::fabs(static_cast<double>(q.w() - cosl(half))),
                              (q.vec() - Vec3(static_cast<double>(s * w.x()), static_cast<double>(s * w.y()), static_cast<double>(s * w.z()))).cwiseAbs().maxCoeff()});
        worst_log = std::max(worst_log, (quat_log_short(q) - w).norm() / std::max(angle, 1e-300));
    }
    EXPECT_LE(worst_exp, 4 * kUlp1);
    EXPECT_LE(worst_log, 8 * kUlp1);
    // beyond a half angle of pi/2 (a turn of more than pi) the exp takes libm's sin and cos
    const Quat far = quat_exp(Vec3(0, 0, 5.0));
    EXPECT_NEAR(far.w(), std::cos(2.5), 2 * kUlp1);
    EXPECT_NEAR(far.z(), std::sin(2.5), 2 * kUlp1);
    EXPECT_NEAR(quat_log_short(far).z(), 5.0 - 2 * M_PI, 1e-14);  // the short arc: 5 - 2 pi
    EXPECT_TRUE(quat_exp(Vec3(0, 0, std::nan(""))).coeffs().hasNaN());  // NaN stays visible
}

}  // namespace
}  // namespace oph
