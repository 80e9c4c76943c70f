// The renderer's input: plain data copied out of the simulation (single precision, metres).
// The renderer sees nothing else of the engine or the haptic loop, so drawing a DrawList
// never touches a lock or a live simulation buffer.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace oph::render {

using F3 = std::array<float, 3>;

/// One particle drawn as its ellipsoid: centre, rotation (column-major 3x3: body -> world)
/// and semi-axes (m).
struct Ellipsoid {
    F3 center_m{};
    std::array<float, 9> rotation{1, 0, 0, 0, 1, 0, 0, 0, 1};
    F3 radii_m{};
};

/// A straight segment (m).
struct Segment {
    F3 a{};
    F3 b{};
};

/// A capsule: the points within radius_m of the segment a_m-b_m (a sphere when a == b), m.
struct Capsule {
    F3 a_m{};
    F3 b_m{};
    float radius_m = 0.0f;
};

/// What to draw; the toggles of the view.
struct ShowFlags {
    bool surface = true;
    bool particles = false;  ///< particles as ellipsoids
    bool groups = false;     ///< shape-matching groups: centre particle to each member
    bool proxy = true;       ///< the proxy sphere
    bool device = true;      ///< the device end-point u
    bool force = true;       ///< the rendered force as an arrow at the proxy
    bool strings = true;     ///< SPIDAR strings (when the device has them)
    /// The coupling spring k_f from the device end-point u to the proxy l, as a coil drawn
    /// over everything (u is inside the object while it presses), with u marked at its end.
    bool spring = false;
    /// The surface coloured by each vertex's displacement from rest (the app fills
    /// DrawList::surface_colors), from 0 to displacement_scale_m and the darkest beyond.
    bool displacement = false;
    float displacement_scale_m = 0.005f;
    /// The contact normal: an arrow from the contact point along the surface's push.
    bool normal = true;
    /// Each group's goal positions g_i = R_G (x̄_i - c̄) + c (shape matching, method.md
    /// section 1), with a line from each member particle to its goal.
    bool goals = false;
    /// A ground plane under the object in its soft shadow from a light above
    /// (render/ground.hpp), and a drop line from the proxy to the ground: depth cues.
    bool ground = true;
};


struct DrawList {
    // the blended surface: xyz per vertex, unit normals per vertex, three indices per triangle
    std::vector<float> surface_positions_m;
    std::vector<float> surface_normals;
    std::vector<std::uint32_t> surface_triangles;
    /// Per-vertex colours, rgb in [0, 1] (3 per vertex, as many vertices as the positions):
    /// the surface lit in these instead of its one colour (a field on it, a displacement).
    /// Empty: the one colour.
    std::vector<float> surface_colors;
    std::vector<Ellipsoid> particles;
    std::vector<Segment> group_links;
    std::vector<Segment> strings;  ///< SPIDAR strings, motor eyelet -> grip attachment
    std::vector<Segment> goal_links;  ///< member particle -> its goal (ShowFlags::goals)
    std::vector<F3> goals;            ///< the goal positions themselves
    bool has_contact_normal = false;  ///< in contact: contact_point_m and contact_normal are set
    F3 contact_point_m{};
    F3 contact_normal{};              ///< unit
    float normal_length_m = 0.01f;    ///< the normal arrow's length
    bool has_ground = false;
    float ground_y_m = 0.0f;          ///< the plane y = ground_y_m
    F3 ground_center_m{};             ///< the square's centre (on the plane)
    float ground_half_m = 0.1f;       ///< its half side
    float ground_grid_m = 0.01f;      ///< grid line spacing (m)

    bool has_proxy = false;
    F3 proxy_m{};
    float proxy_radius_m = 0.0f;
    /// A 6-DOF tool (issue 17): its parts at the proxy's pose, drawn solid in the proxy's
    /// colours instead of the proxy sphere (ShowFlags::proxy), and at the device's pose, drawn
    /// as a translucent ghost (ShowFlags::device): the gap between the two is the coupling's
    /// stretch and turn. Empty with the 3-DOF sphere.
    std::vector<Capsule> tool_at_proxy;
    std::vector<Capsule> tool_at_device;
    bool has_device = false;
    F3 device_m{};
    F3 force_N{};                  ///< drawn at the proxy, scaled by force_scale_m_per_N
    float force_scale_m_per_N = 0.01f;
    bool contact = false;          ///< the proxy touches the surface (proxy drawn highlighted)
    float marker_m = 0.001f;       ///< size of the device point and the arrow's shaft (m)
    /// The coupling spring's colour (ShowFlags::spring): the app's is its stretch's.
    float spring_rgba[4] = {0.92f, 0.42f, 0.05f, 1.0f};
    ShowFlags show;

    /// Number of surface vertices.
    std::size_t vertex_count() const { return surface_positions_m.size() / 3; }
};

}  // namespace oph::render
