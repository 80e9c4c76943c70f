// The orbit camera and the mouse-to-grip mapping (render/camera): checked against the
// projection itself, so a drag of N pixels moves the grip by what shows as N pixels.
#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Geometry>

#include "render/camera.hpp"

namespace {

using oph::render::OrbitCamera;

// screen position (pixels, y down) of a world point for a viewport of w x h
Eigen::Vector2f to_screen(const OrbitCamera& c, const Eigen::Vector3f& p, float w, float h) {
    const Eigen::Vector4f clip = c.projection() * c.view() * Eigen::Vector4f(p.x(), p.y(), p.z(), 1.0f);
    const Eigen::Vector3f ndc = clip.head<3>() / clip.w();
    return {0.5f * (ndc.x() + 1.0f) * w, 0.5f * (1.0f - ndc.y()) * h};
}

OrbitCamera camera() {
    OrbitCamera c;
    c.target_m = Eigen::Vector3f(0.01f, 0.04f, -0.02f);
    c.yaw_rad = 0.8f;
    c.pitch_rad = 0.4f;
    c.distance_m = 0.3f;
    c.aspect = 800.0f / 600.0f;
    return c;
}

TEST(RenderCamera, ViewPutsTheEyeAtTheOriginLookingDownMinusZ) {
    const OrbitCamera c = camera();
    const Eigen::Matrix4f v = c.view();
    const Eigen::Vector4f eye = v * c.eye().homogeneous();
    EXPECT_NEAR(eye.head<3>().norm(), 0.0f, 1e-6f);
    const Eigen::Vector4f t = v * c.target_m.homogeneous();
    EXPECT_NEAR(t.x(), 0.0f, 1e-6f);
    EXPECT_NEAR(t.y(), 0.0f, 1e-6f);
    EXPECT_NEAR(t.z(), -0.3f, 1e-6f);
    // an orthonormal, right-handed frame
    EXPECT_NEAR(c.right().dot(c.up()), 0.0f, 1e-6f);
    EXPECT_NEAR(c.right().dot(c.forward()), 0.0f, 1e-6f);
    EXPECT_NEAR((c.right().cross(c.up()) + c.forward()).norm(), 0.0f, 1e-6f);
    EXPECT_GT(c.up().y(), 0.0f);
}

TEST(RenderCamera, DragMovesTheGripByTheDraggedPixelsInTheCameraPlane) {
    const OrbitCamera c = camera();
    const float w = 800.0f, h = 600.0f;
    const Eigen::Vector2f before = to_screen(c, c.target_m, w, h);
    EXPECT_NEAR(before.x(), 400.0f, 1e-3f);
    EXPECT_NEAR(before.y(), 300.0f, 1e-3f);
    const Eigen::Vector3f d = c.drag_displacement(37.0f, -12.0f, h);
    EXPECT_NEAR(d.dot(c.forward()), 0.0f, 1e-7f);  // in the camera plane: depth unchanged
    const Eigen::Vector2f after = to_screen(c, c.target_m + d, w, h);
    EXPECT_NEAR(after.x() - before.x(), 37.0f, 1e-2f);
    EXPECT_NEAR(after.y() - before.y(), -12.0f, 1e-2f);
    // one pixel at the target's depth: 2 d tan(fov/2) / h
    EXPECT_NEAR(c.metres_per_pixel(h), 2.0f * 0.3f * std::tan(0.35f) / 600.0f, 1e-9f);
}

TEST(RenderCamera, WheelMovesAlongTheViewAndOrbitKeepsTheDistance) {
    OrbitCamera c = camera();
    const Eigen::Vector3f d = c.wheel_displacement(2.0f);
    EXPECT_NEAR(d.normalized().dot(c.forward()), 1.0f, 1e-6f);
    EXPECT_NEAR(d.norm(), 0.02f * 0.3f * 2.0f, 1e-7f);
    c.orbit(100.0f, 1000.0f);
    EXPECT_NEAR((c.eye() - c.target_m).norm(), 0.3f, 1e-5f);
    EXPECT_FLOAT_EQ(c.pitch_rad, 1.5f);  // clamped short of the pole
    c.zoom(1.0f);
    EXPECT_NEAR(c.distance_m, 0.27f, 1e-6f);
}

TEST(RenderCamera, FrameFitsTheBoxInTheView) {
    OrbitCamera c = camera();
    const Eigen::Vector3f lo(-0.04f, 0.0f, -0.03f), hi(0.04f, 0.08f, 0.03f);
    c.frame(lo, hi);
    EXPECT_NEAR((c.target_m - 0.5f * (lo + hi)).norm(), 0.0f, 1e-7f);
    // every corner projects inside the viewport
    for (int k = 0; k < 8; ++k) {
        const Eigen::Vector3f p((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(), (k & 4) ? hi.z() : lo.z());
        const Eigen::Vector2f s = to_screen(c, p, 800.0f, 600.0f);
        EXPECT_GT(s.x(), 0.0f);
        EXPECT_LT(s.x(), 800.0f);
        EXPECT_GT(s.y(), 0.0f);
        EXPECT_LT(s.y(), 600.0f);
    }
}

}  // namespace

namespace {

// A shift drag turns the grip like a trackball grabbed on its near side: that side follows
// the mouse (right with dx > 0, down on the screen with dy > 0), 0.01 rad per pixel.
TEST(RenderCamera, DragTurnMovesTheGripsNearSideWithTheMouse) {
    const OrbitCamera c = camera();
    const Eigen::Vector3f across = c.drag_turn(25.0f, 0.0f), down = c.drag_turn(0.0f, 25.0f);
    EXPECT_NEAR(across.norm(), 0.25f, 1e-6f);
    EXPECT_NEAR(across.normalized().dot(c.up()), 1.0f, 1e-6f);
    EXPECT_NEAR(down.normalized().dot(c.right()), 1.0f, 1e-6f);
    const Eigen::Vector3f near_side = -c.forward();  // the grip's side facing the camera
    const auto turned = [&](const Eigen::Vector3f& w) {
        return Eigen::Vector3f(Eigen::AngleAxisf(w.norm(), w.normalized()) * near_side);
    };
    EXPECT_GT(turned(across).dot(c.right()), 0.2f) << "dragged right: the near side moves right";
    EXPECT_LT(turned(down).dot(c.up()), -0.2f) << "dragged down: the near side moves down";
    EXPECT_NEAR((c.drag_turn(-7.0f, 3.0f) + c.drag_turn(7.0f, -3.0f)).norm(), 0.0f, 1e-7f) << "a drag back undoes it";
}

}  // namespace
