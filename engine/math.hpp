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

/// Quaternion of the rotation vector w (axis * angle, rad): exp(w/2) as a unit quaternion.
/// Exact for all |w|; uses the series near zero so no threshold depends on units.
inline Quat quat_exp(const Vec3& w) {
    const double angle = w.norm();
    const double half = 0.5 * angle;
    // sin(half)/angle, with its Taylor series below 1e-4 rad (error < 1e-17).
    const double s = angle < 1e-4 ? 0.5 - angle * angle / 48.0 : std::sin(half) / angle;
    return Quat(std::cos(half), s * w.x(), s * w.y(), s * w.z());
}

/// Rotation vector (axis * angle, rad) of a unit quaternion, taking the short arc:
/// q and -q are the same rotation, and the one with w >= 0 has angle <= pi
/// (method.md section 1, step 3).
inline Vec3 quat_log_short(Quat q) {
    if (q.w() < 0.0) q.coeffs() = -q.coeffs();
    const Vec3 v = q.vec();
    const double s = v.norm();
    if (s < 1e-12) return 2.0 * v / std::max(q.w(), 1e-300);  // angle ~ 2 s / w
    const double angle = 2.0 * std::atan2(s, q.w());
    return v * (angle / s);
}

}  // namespace oph
