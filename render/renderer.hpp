// The OpenGL 3.3 core renderer: draws a DrawList (render/draw_list.hpp) into the bound
// framebuffer. The same code serves the window (libGL) and the snapshots (libOSMesa).
//   - the blended surface, smooth shaded (per-vertex normals, Blinn-Phong, two-sided), in one
//     colour or in per-vertex colours (DrawList::surface_colors); translucent when particles
//     or groups are shown so they are visible inside it;
//   - particles as ellipsoids, group links as lines, the proxy sphere, the device point,
//     the force arrow, SPIDAR strings and the coupling spring, each behind a ShowFlags toggle;
//   - the teaching marks: each group's goal positions, the contact normal, the ground plane
//     in soft shadows (render/ground.hpp) and the proxy's drop line to it.
#pragma once

#include <cstdint>
#include <memory>

#include "render/camera.hpp"
#include "render/draw_list.hpp"

namespace oph::render {

class GroundPass;

/// Background colour of the view (linear RGB in [0, 1]).
inline constexpr float kBackground[3] = {0.92f, 0.93f, 0.95f};

class Renderer {
public:
    /// Needs a current GL 3.3 core context. Throws std::runtime_error naming the shader and
    /// the compiler's log when a shader does not build.
    Renderer();
    ~Renderer();
    Renderer(const Renderer&) = delete;
    Renderer& operator=(const Renderer&) = delete;

    /// Clears the whole framebuffer (width x height pixels) to the background.
    void clear(int width_px, int height_px);
    /// Clears the viewport at (x, y) (from the bottom left) of width x height pixels and
    /// draws `list` seen by `camera` into it.
    void draw(const DrawList& list, const OrbitCamera& camera, int x_px, int y_px, int width_px, int height_px);

private:
    struct Mesh {
        unsigned vao = 0, vbo = 0, ebo = 0;
        int index_count = 0;
    };
    void draw_lit(const Mesh& mesh, const Eigen::Matrix4f& model, const Eigen::Matrix3f& normal_matrix,
                  const float rgba[4]);
    void draw_segments(const std::vector<Segment>& segments, const float rgba[4]);
    void draw_surface(const DrawList& list, const float rgba[4]);
    void draw_sphere(const F3& center, float radius_m, const float rgba[4]);
    void draw_spring(const DrawList& list, float coil_radius_m, const float rgba[4], const float device_rgba[4]);
    /// Two spheres and the cylinder between them (m).
    void draw_capsule(const Capsule& capsule, const float rgba[4]);
    /// A 6-DOF tool's two poses (DrawList::tool_at_proxy solid, tool_at_device a ghost).
    void draw_tool(const DrawList& list, const float proxy_rgba[4], const float device_rgba[4]);
    /// An arrow from `from` along `vector` (its length in m), the shaft `shaft_m` in radius.
    void draw_arrow(const F3& from, const Eigen::Vector3f& vector, float shaft_m, const float rgba[4]);
    void draw_teaching_marks(const DrawList& list);  ///< goals, the contact normal, the drop line

    unsigned lit_program_ = 0, colored_program_ = 0, line_program_ = 0;
    int colored_view_projection_ = -1, colored_eye_ = -1, colored_color_ = -1;
    int lit_view_projection_ = -1, lit_model_ = -1, lit_normal_ = -1, lit_eye_ = -1, lit_color_ = -1;
    int line_view_projection_ = -1, line_color_ = -1;
    Mesh sphere_, arrow_, cylinder_;
    std::unique_ptr<GroundPass> ground_;
    unsigned surface_vao_ = 0, surface_positions_ = 0, surface_normals_ = 0, surface_colors_ = 0, surface_ebo_ = 0;
    unsigned line_vao_ = 0, line_vbo_ = 0;
};

}  // namespace oph::render
