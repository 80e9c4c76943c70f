// Shared math types for the engine. Everything is SI (m, kg, s, N) and double:
// float32 runs out of precision with dt^2 at 1 kHz (method.md, preamble).
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace oph {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

/// Skew-symmetric cross-product matrix: skew(a) * b == a.cross(b).
inline Mat3 skew(const Vec3& a) {
    Mat3 m;
    m << 0.0, -a.z(), a.y(),
         a.z(), 0.0, -a.x(),
        -a.y(), a.x(), 0.0;
    return m;
}

/// The scalar copy of engine/trig_series.inc: sin, cos, atan and the short-arc turn by
/// + - * / and sqrt alone, the same bits on every CPU and on every SIMD path's lanes.
namespace trig {
inline double sqrt_lanes(double a) { return std::sqrt(a); }
inline double select(bool m, double a, double b) { return m ? a : b; }
inline bool all_lanes(bool m) { return m; }
#include "engine/trig_series.inc"
}  // namespace trig

/// Quaternion of the rotation vector w (axis * angle, rad): exp(w/2) as a unit quaternion.
/// Exact for all |w|: the series of engine/trig_series.inc up to a half angle of pi/2 (their
/// first terms below 1e-4 rad, where the rest is below 1e-18), libm's sin and cos beyond.
inline Quat quat_exp(const Vec3& w) {
    constexpr double kHalfPi = 1.5707963267948966;
    const double angle = w.norm();
    const double half = 0.5 * angle;
    if (half < 1e-4) {  // the series' first terms: truncation below 1e-18
        const double h2 = half * half;
        const double s = 0.5 * (1.0 - h2 / 6.0);  // sin(half) / angle
        return Quat(1.0 - h2 / 2.0 + h2 * h2 / 24.0, s * w.x(), s * w.y(), s * w.z());
    }
    if (half <= kHalfPi) {
        const double s = 0.5 * trig::sinc_series(half);  // sin(half) / angle
        return Quat(trig::cos_series(half), s * w.x(), s * w.y(), s * w.z());
    }
    const double s = std::sin(half) / angle;  // also where w is not finite: NaN
    return Quat(std::cos(half), s * w.x(), s * w.y(), s * w.z());
}

/// From a toward b by t in [0, 1] on the short arc, normalised: the normalised lerp within
/// about 1.6 degrees, else the slerp (trig::turn_short_arc; the SIMD paths' lanes give the
/// same bits).
inline Quat quat_toward(const Quat& a, const Quat& b, double t) {
    const double q[4] = {a.x(), a.y(), a.z(), a.w()};
    double g[4] = {b.x(), b.y(), b.z(), b.w()}, out[4];
    trig::turn_short_arc(q, g, t, out);
    return Quat(out[3], out[0], out[1], out[2]);
}

/// Rotation vector (axis * angle, rad) of a unit quaternion, taking the short arc:
/// q and -q are the same rotation, and the one with w >= 0 has angle <= pi
/// (method.md section 1, step 3).
inline Vec3 quat_log_short(Quat q) {
    if (q.w() < 0.0) q.coeffs() = -q.coeffs();
    const Vec3 v = q.vec();
    const double s = v.norm();
    if (s < 1e-12) return 2.0 * v / std::max(q.w(), 1e-300);  // angle ~ 2 s / w
    // angle = 2 atan2(s, w) = 4 atan(z), z = tan(angle / 4) = s / (|q| + w) in (0, 1]
    const double z = s / (std::sqrt(s * s + q.w() * q.w()) + q.w());
    const double z2 = z * z;
    const double atan_z = z < 1e-3 ? z + z * z2 * (-1.0 / 3.0 + z2 / 5.0)  // truncation < 2e-19 z
                                   : trig::atan_unit(z);
    return v * (4.0 * atan_z / s);
}

}  // namespace oph
