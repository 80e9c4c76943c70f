#include "render/camera.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace oph::render {

Eigen::Vector3f OrbitCamera::forward() const {
    // from the eye towards the target
    const float cp = std::cos(pitch_rad);
    return Eigen::Vector3f(-cp * std::sin(yaw_rad), -std::sin(pitch_rad), -cp * std::cos(yaw_rad));
}

Eigen::Vector3f OrbitCamera::right() const { return forward().cross(Eigen::Vector3f::UnitY()).normalized(); }

Eigen::Vector3f OrbitCamera::up() const { return right().cross(forward()); }

Eigen::Vector3f OrbitCamera::eye() const { return target_m - distance_m * forward(); }

Eigen::Matrix4f OrbitCamera::view() const {
    const Eigen::Vector3f f = forward(), r = right(), u = up(), e = eye();
    Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
    m.block<1, 3>(0, 0) = r.transpose();
    m.block<1, 3>(1, 0) = u.transpose();
    m.block<1, 3>(2, 0) = -f.transpose();
    m(0, 3) = -r.dot(e);
    m(1, 3) = -u.dot(e);
    m(2, 3) = f.dot(e);
    return m;
}

Eigen::Matrix4f OrbitCamera::projection() const {
    // near/far follow the distance so millimetre and metre scenes both keep depth precision
    const float n = 0.01f * distance_m, fa = 100.0f * distance_m;
    const float t = 1.0f / std::tan(0.5f * fov_y_rad);
    Eigen::Matrix4f p = Eigen::Matrix4f::Zero();
    p(0, 0) = t / aspect;
    p(1, 1) = t;
    p(2, 2) = (fa + n) / (n - fa);
    p(2, 3) = 2.0f * fa * n / (n - fa);
    p(3, 2) = -1.0f;
    return p;
}

void OrbitCamera::frame(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
    target_m = 0.5f * (lo + hi);
    const float radius = std::max(0.5f * (hi - lo).norm(), 1e-6f);
    distance_m = 1.05f * radius / std::sin(0.5f * fov_y_rad);
}

void OrbitCamera::orbit(float dx_px, float dy_px) {
    yaw_rad -= 0.01f * dx_px;
    pitch_rad = std::clamp(pitch_rad + 0.01f * dy_px, -1.5f, 1.5f);
}

void OrbitCamera::zoom(float steps) { distance_m *= std::pow(0.9f, steps); }

float OrbitCamera::metres_per_pixel(float height_px) const {
    return 2.0f * distance_m * std::tan(0.5f * fov_y_rad) / std::max(height_px, 1.0f);
}

Eigen::Vector3f OrbitCamera::drag_displacement(float dx_px, float dy_px, float height_px) const {
    const float s = metres_per_pixel(height_px);
    return s * (dx_px * right() - dy_px * up());
}

Eigen::Vector3f OrbitCamera::wheel_displacement(float steps) const { return 0.02f * distance_m * steps * forward(); }

Eigen::Vector3f OrbitCamera::drag_turn(float dx_px, float dy_px) const {
    constexpr float kRadPerPixel = 0.01f;
    return kRadPerPixel * (dx_px * up() + dy_px * right());
}

}  // namespace oph::render
