// The orbit camera of the view and the mapping of mouse motion to a device target: a drag
// moves the grip in the camera plane (the plane through the target facing the camera), the
// wheel moves it along the viewing direction. No GL: plain matrices (column-major, OpenGL's
// clip conventions) so the snapshot, the window and the tests share it.
#pragma once

#include <Eigen/Core>

namespace oph::render {

struct OrbitCamera {
    Eigen::Vector3f target_m = Eigen::Vector3f::Zero();  ///< the point orbited
    float yaw_rad = 0.6f;        ///< about +y, 0 = looking along -z
    float pitch_rad = 0.35f;     ///< above the horizon, clamped to (-1.5, 1.5)
    float distance_m = 0.25f;    ///< eye to target
    float fov_y_rad = 0.7f;      ///< vertical field of view
    float aspect = 4.0f / 3.0f;  ///< width / height

    Eigen::Vector3f eye() const;
    /// Unit vectors of the camera frame in world coordinates.
    Eigen::Vector3f forward() const;
    Eigen::Vector3f right() const;
    Eigen::Vector3f up() const;
    Eigen::Matrix4f view() const;
    Eigen::Matrix4f projection() const;

    /// Frames an axis-aligned box (m): target at its centre, distance so it fills the view.
    void frame(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi);
    /// Orbits by pixel deltas (0.01 rad per pixel).
    void orbit(float dx_px, float dy_px);
    /// Zooms: distance scaled by 0.9^steps.
    void zoom(float steps);

    /// World metres per pixel in the camera plane through the target, for a viewport of
    /// height_px pixels.
    float metres_per_pixel(float height_px) const;
    /// The world displacement of a drag by (dx, dy) pixels (screen y grows downward) in the
    /// camera plane.
    Eigen::Vector3f drag_displacement(float dx_px, float dy_px, float height_px) const;
    /// The world displacement of `steps` wheel steps: along forward(), 2 % of the distance
    /// per step (positive = away from the camera).
    Eigen::Vector3f wheel_displacement(float steps) const;
    /// The turn of a modifier drag by (dx, dy) pixels, as a rotation vector in world
    /// coordinates (rad; 0.01 rad per pixel, as orbit()): a trackball grabbed on its near side,
    /// which follows the mouse: dx about up(), dy (screen y down) about right(). Applied on the
    /// left of the grip's orientation (a world-frame turn).
    Eigen::Vector3f drag_turn(float dx_px, float dy_px) const;
};

}  // namespace oph::render
