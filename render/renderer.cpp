#include "render/renderer.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "render/gl.hpp"
#include "render/ground.hpp"
#include "render/shader.hpp"

namespace oph::render {

namespace {

const char* kLitVertex = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
uniform mat4 u_view_projection;
uniform mat4 u_model;
uniform mat3 u_normal_matrix;
out vec3 v_normal;
out vec3 v_world;
void main() {
    vec4 w = u_model * vec4(a_position, 1.0);
    v_world = w.xyz;
    v_normal = u_normal_matrix * a_normal;
    gl_Position = u_view_projection * w;
}
)";

// Blinn-Phong with a fixed key light from above and a head light; two-sided, so the inside
// of a dent or a translucent surface's far side is lit too. Shared by both lit programs.
const char* kShade = R"(
vec4 shade(vec3 base, float alpha, vec3 normal, vec3 world, vec3 eye) {
    vec3 n = normalize(normal);
    vec3 v = normalize(eye - world);
    if (dot(n, v) < 0.0) n = -n;
    vec3 key = normalize(vec3(0.35, 1.0, 0.45));
    vec3 h = normalize(key + v);
    float diffuse = 0.55 * max(dot(n, key), 0.0) + 0.35 * max(dot(n, v), 0.0);
    float specular = 0.22 * pow(max(dot(n, h), 0.0), 48.0);
    return vec4(base * (0.18 + diffuse) + vec3(specular), alpha);
}
)";

// one colour for the whole mesh
const std::string kLitFragment = std::string(R"(#version 330 core
in vec3 v_normal;
in vec3 v_world;
uniform vec3 u_eye;
uniform vec4 u_color;
out vec4 o_color;
)") + kShade + R"(
void main() { o_color = shade(u_color.rgb, u_color.a, v_normal, v_world, u_eye); }
)";

// a colour per vertex (the surface coloured by a field), the alpha from u_color
const char* kColoredVertex = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec3 a_color;
uniform mat4 u_view_projection;
out vec3 v_normal;
out vec3 v_world;
out vec3 v_color;
void main() {
    v_world = a_position;
    v_normal = a_normal;
    v_color = a_color;
    gl_Position = u_view_projection * vec4(a_position, 1.0);
}
)";

const std::string kColoredFragment = std::string(R"(#version 330 core
in vec3 v_normal;
in vec3 v_world;
in vec3 v_color;
uniform vec3 u_eye;
uniform vec4 u_color;
out vec4 o_color;
)") + kShade + R"(
void main() { o_color = shade(v_color, u_color.a, v_normal, v_world, u_eye); }
)";

// interleaved position + normal
struct MeshData {
    std::vector<float> vertices;
    std::vector<std::uint32_t> indices;
    void add(const Eigen::Vector3f& p, const Eigen::Vector3f& n) {
        vertices.insert(vertices.end(), {p.x(), p.y(), p.z(), n.x(), n.y(), n.z()});
    }
};

// unit sphere, latitude/longitude grid
MeshData make_sphere(int stacks, int slices) {
    MeshData m;
    const float pi = 3.14159265358979f;
    for (int i = 0; i <= stacks; ++i) {
        const float th = pi * static_cast<float>(i) / static_cast<float>(stacks);
        for (int j = 0; j <= slices; ++j) {
            const float ph = 2.0f * pi * static_cast<float>(j) / static_cast<float>(slices);
            const Eigen::Vector3f p(std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph));
            m.add(p, p);
        }
    }
    const auto at = [slices](int i, int j) { return static_cast<std::uint32_t>(i * (slices + 1) + j); };
    for (int i = 0; i < stacks; ++i)
        for (int j = 0; j < slices; ++j) {
            m.indices.insert(m.indices.end(), {at(i, j), at(i + 1, j), at(i + 1, j + 1)});
            m.indices.insert(m.indices.end(), {at(i, j), at(i + 1, j + 1), at(i, j + 1)});
        }
    return m;
}

// unit arrow along +z from 0 to 1: a shaft of radius 1 to z = 0.75, a cone of radius 2.2
MeshData make_arrow(int slices) {
    MeshData m;
    const float pi = 3.14159265358979f;
    const auto ring = [&](float r, float z, float nz, float nr) {
        const auto base = static_cast<std::uint32_t>(m.vertices.size() / 6);
        for (int j = 0; j <= slices; ++j) {
            const float ph = 2.0f * pi * static_cast<float>(j) / static_cast<float>(slices);
            const Eigen::Vector3f d(std::cos(ph), std::sin(ph), 0.0f);
            m.add(Eigen::Vector3f(r * d.x(), r * d.y(), z), Eigen::Vector3f(nr * d.x(), nr * d.y(), nz).normalized());
        }
        return base;
    };
    const auto band = [&](std::uint32_t a, std::uint32_t b) {
        for (int j = 0; j < slices; ++j) {
            const auto u = static_cast<std::uint32_t>(j);
            m.indices.insert(m.indices.end(), {a + u, b + u, b + u + 1, a + u, b + u + 1, a + u + 1});
        }
    };
    band(ring(1.0f, 0.0f, 0.0f, 1.0f), ring(1.0f, 0.75f, 0.0f, 1.0f));
    // the cone's side normal: (h, r) for height 0.25 and radius 2.2
    band(ring(2.2f, 0.75f, 2.2f, 0.25f), ring(0.0f, 1.0f, 2.2f, 0.25f));
    band(ring(0.0f, 0.75f, -1.0f, 0.0f), ring(2.2f, 0.75f, -1.0f, 0.0f));
    return m;
}

// unit cylinder along +z from 0 to 1, radius 1, open ends (a capsule's side: its ends are spheres)
MeshData make_cylinder(int slices) {
    MeshData m;
    const float pi = 3.14159265358979f;
    for (int j = 0; j <= slices; ++j) {
        const float ph = 2.0f * pi * static_cast<float>(j) / static_cast<float>(slices);
        const Eigen::Vector3f d(std::cos(ph), std::sin(ph), 0.0f);
        m.add(d, d);
        m.add(d + Eigen::Vector3f::UnitZ(), d);
    }
    for (int j = 0; j < slices; ++j) {
        const auto a = static_cast<std::uint32_t>(2 * j);
        m.indices.insert(m.indices.end(), {a, a + 2, a + 3, a, a + 3, a + 1});
    }
    return m;
}

void set_color(int location, const float rgba[4]) { glUniform4f(location, rgba[0], rgba[1], rgba[2], rgba[3]); }

}  // namespace

Renderer::Renderer() {
    lit_program_ = link_program(kLitVertex, kLitFragment.c_str(), "lit");
    colored_program_ = link_program(kColoredVertex, kColoredFragment.c_str(), "colored");
    line_program_ = link_program(kFlatVertex, kFlatFragment, "line");
    lit_view_projection_ = glGetUniformLocation(lit_program_, "u_view_projection");
    lit_model_ = glGetUniformLocation(lit_program_, "u_model");
    lit_normal_ = glGetUniformLocation(lit_program_, "u_normal_matrix");
    lit_eye_ = glGetUniformLocation(lit_program_, "u_eye");
    lit_color_ = glGetUniformLocation(lit_program_, "u_color");
    colored_view_projection_ = glGetUniformLocation(colored_program_, "u_view_projection");
    colored_eye_ = glGetUniformLocation(colored_program_, "u_eye");
    colored_color_ = glGetUniformLocation(colored_program_, "u_color");
    line_view_projection_ = glGetUniformLocation(line_program_, "u_view_projection");
    line_color_ = glGetUniformLocation(line_program_, "u_color");

    const auto upload = [](const MeshData& d) {
        Mesh m;
        glGenVertexArrays(1, &m.vao);
        glBindVertexArray(m.vao);
        glGenBuffers(1, &m.vbo);
        glBindBuffer(GL_ARRAY_BUFFER, m.vbo);
        glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(d.vertices.size() * sizeof(float)), d.vertices.data(),
                     GL_STATIC_DRAW);
        glGenBuffers(1, &m.ebo);
        glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, m.ebo);
        glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(d.indices.size() * sizeof(std::uint32_t)),
                     d.indices.data(), GL_STATIC_DRAW);
        glEnableVertexAttribArray(0);
        glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
        glEnableVertexAttribArray(1);
        glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                              reinterpret_cast<const void*>(3 * sizeof(float)));
        m.index_count = static_cast<int>(d.indices.size());
        glBindVertexArray(0);
        return m;
    };
    sphere_ = upload(make_sphere(16, 24));
    arrow_ = upload(make_arrow(20));
    cylinder_ = upload(make_cylinder(24));
    ground_ = std::make_unique<GroundPass>();

    glGenVertexArrays(1, &surface_vao_);
    glBindVertexArray(surface_vao_);
    glGenBuffers(1, &surface_positions_);
    glBindBuffer(GL_ARRAY_BUFFER, surface_positions_);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
    glGenBuffers(1, &surface_normals_);
    glBindBuffer(GL_ARRAY_BUFFER, surface_normals_);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
    glGenBuffers(1, &surface_colors_);
    glBindBuffer(GL_ARRAY_BUFFER, surface_colors_);
    glVertexAttribPointer(2, 3, GL_FLOAT, GL_FALSE, 0, nullptr);  // enabled only while colouring
    glGenBuffers(1, &surface_ebo_);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, surface_ebo_);

    glGenVertexArrays(1, &line_vao_);
    glBindVertexArray(line_vao_);
    glGenBuffers(1, &line_vbo_);
    glBindBuffer(GL_ARRAY_BUFFER, line_vbo_);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
    glBindVertexArray(0);
}

Renderer::~Renderer() {
    for (Mesh* m : {&sphere_, &arrow_, &cylinder_}) {
        glDeleteBuffers(1, &m->vbo);
        glDeleteBuffers(1, &m->ebo);
        glDeleteVertexArrays(1, &m->vao);
    }
    const unsigned buffers[] = {surface_positions_, surface_normals_, surface_colors_, surface_ebo_, line_vbo_};
    glDeleteBuffers(5, buffers);
    const unsigned arrays[] = {surface_vao_, line_vao_};
    glDeleteVertexArrays(2, arrays);
    glDeleteProgram(lit_program_);
    glDeleteProgram(colored_program_);
    glDeleteProgram(line_program_);
}

void Renderer::draw_lit(const Mesh& mesh, const Eigen::Matrix4f& model, const Eigen::Matrix3f& normal_matrix,
                        const float rgba[4]) {
    glUniformMatrix4fv(lit_model_, 1, GL_FALSE, model.data());
    glUniformMatrix3fv(lit_normal_, 1, GL_FALSE, normal_matrix.data());
    set_color(lit_color_, rgba);
    glBindVertexArray(mesh.vao);
    glDrawElements(GL_TRIANGLES, mesh.index_count, GL_UNSIGNED_INT, nullptr);
}

void Renderer::draw_sphere(const F3& c, float radius_m, const float rgba[4]) {
    Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
    m.topLeftCorner<3, 3>() *= radius_m;
    m.block<3, 1>(0, 3) = Eigen::Vector3f(c[0], c[1], c[2]);
    draw_lit(sphere_, m, Eigen::Matrix3f::Identity(), rgba);
}

void Renderer::draw_surface(const DrawList& list, const float rgba[4]) {
    glBindVertexArray(surface_vao_);
    glBindBuffer(GL_ARRAY_BUFFER, surface_positions_);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(list.surface_positions_m.size() * sizeof(float)),
                 list.surface_positions_m.data(), GL_STREAM_DRAW);
    glBindBuffer(GL_ARRAY_BUFFER, surface_normals_);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(list.surface_normals.size() * sizeof(float)),
                 list.surface_normals.data(), GL_STREAM_DRAW);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(list.surface_triangles.size() * sizeof(std::uint32_t)),
                 list.surface_triangles.data(), GL_STREAM_DRAW);
    const GLsizei indices = static_cast<GLsizei>(list.surface_triangles.size());
    if (list.surface_colors.size() == list.surface_positions_m.size()) {
        glBindBuffer(GL_ARRAY_BUFFER, surface_colors_);
        glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(list.surface_colors.size() * sizeof(float)),
                     list.surface_colors.data(), GL_STREAM_DRAW);
        glEnableVertexAttribArray(2);
        glUseProgram(colored_program_);
        set_color(colored_color_, rgba);
        glDrawElements(GL_TRIANGLES, indices, GL_UNSIGNED_INT, nullptr);
        glDisableVertexAttribArray(2);
        glUseProgram(lit_program_);
        return;
    }
    glUniformMatrix4fv(lit_model_, 1, GL_FALSE, Eigen::Matrix4f::Identity().eval().data());
    glUniformMatrix3fv(lit_normal_, 1, GL_FALSE, Eigen::Matrix3f::Identity().eval().data());
    set_color(lit_color_, rgba);
    glDrawElements(GL_TRIANGLES, indices, GL_UNSIGNED_INT, nullptr);
}

void Renderer::draw_spring(const DrawList& list, float coil_radius_m, const float rgba[4], const float device_rgba[4]) {
    // a helix about the axis u -> l: straight leads over the first and last 15 %, kTurns
    // turns between them
    static constexpr int kTurns = 6, kPerTurn = 16;
    static constexpr float kLead = 0.15f;
    const Eigen::Vector3f u(list.device_m[0], list.device_m[1], list.device_m[2]);
    const Eigen::Vector3f l(list.proxy_m[0], list.proxy_m[1], list.proxy_m[2]);
    const Eigen::Vector3f axis = l - u;
    glDisable(GL_DEPTH_TEST);
    if (axis.norm() > 1e-7f) {
        const Eigen::Vector3f z = axis.normalized();
        const Eigen::Vector3f helper = std::abs(z.y()) < 0.9f ? Eigen::Vector3f::UnitY() : Eigen::Vector3f::UnitX();
        const Eigen::Vector3f x = helper.cross(z).normalized(), y = z.cross(x);
        const auto f3 = [](const Eigen::Vector3f& p) { return F3{p.x(), p.y(), p.z()}; };
        std::vector<Segment> coil;
        Eigen::Vector3f last = u + kLead * axis;
        coil.push_back({f3(u), f3(last)});
        const int n = kTurns * kPerTurn;
        for (int i = 1; i <= n; ++i) {
            const float s = static_cast<float>(i) / static_cast<float>(n);
            const float phase = 6.2831853f * static_cast<float>(kTurns) * s;
            // the radius grows in over the first and out over the last half turn: no kink
            const float taper = std::min({1.0f, 2.0f * static_cast<float>(kTurns) * s, 2.0f * static_cast<float>(kTurns) * (1.0f - s)});
            const Eigen::Vector3f p = u + (kLead + (1.0f - 2.0f * kLead) * s) * axis +
                                      taper * coil_radius_m * (std::cos(phase) * x + std::sin(phase) * y);
            coil.push_back({f3(last), f3(p)});
            last = p;
        }
        coil.push_back({f3(last), f3(l)});
        draw_segments(coil, rgba);
    }
    draw_sphere(list.device_m, 0.7f * list.marker_m, device_rgba);
    glEnable(GL_DEPTH_TEST);
}

void Renderer::draw_arrow(const F3& from, const Eigen::Vector3f& vector, float shaft, const float rgba[4]) {
    const float length = vector.norm();
    if (!(length > 0.0f)) return;
    const Eigen::Vector3f z = vector / length;
    const Eigen::Vector3f helper = std::abs(z.y()) < 0.9f ? Eigen::Vector3f::UnitY() : Eigen::Vector3f::UnitX();
    const Eigen::Vector3f x = helper.cross(z).normalized(), y = z.cross(x);
    Eigen::Matrix3f r;
    r << x, y, z;
    Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
    m.topLeftCorner<3, 3>() = r * Eigen::Vector3f(shaft, shaft, length).asDiagonal();
    m.block<3, 1>(0, 3) = Eigen::Vector3f(from[0], from[1], from[2]);
    const Eigen::Matrix3f nm = r * Eigen::Vector3f(1.0f / shaft, 1.0f / shaft, 1.0f / length).asDiagonal();
    draw_lit(arrow_, m, nm, rgba);
}

void Renderer::draw_capsule(const Capsule& c, const float rgba[4]) {
    draw_sphere(c.a_m, c.radius_m, rgba);
    if (c.b_m == c.a_m) return;
    draw_sphere(c.b_m, c.radius_m, rgba);
    const Eigen::Vector3f a(c.a_m[0], c.a_m[1], c.a_m[2]), b(c.b_m[0], c.b_m[1], c.b_m[2]);
    const float length = (b - a).norm();
    if (!(length > 0.0f) || !(c.radius_m > 0.0f)) return;
    const Eigen::Vector3f z = (b - a) / length;
    const Eigen::Vector3f helper = std::abs(z.y()) < 0.9f ? Eigen::Vector3f::UnitY() : Eigen::Vector3f::UnitX();
    const Eigen::Vector3f x = helper.cross(z).normalized(), y = z.cross(x);
    Eigen::Matrix3f r;
    r << x, y, z;
    Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
    m.topLeftCorner<3, 3>() = r * Eigen::Vector3f(c.radius_m, c.radius_m, length).asDiagonal();
    m.block<3, 1>(0, 3) = a;
    const Eigen::Matrix3f nm = r * Eigen::Vector3f(1.0f / c.radius_m, 1.0f / c.radius_m, 1.0f / length).asDiagonal();
    draw_lit(cylinder_, m, nm, rgba);
}

void Renderer::draw_tool(const DrawList& list, const float proxy_rgba[4], const float device_rgba[4]) {
    const ShowFlags& show = list.show;
    if (show.proxy)
        for (const Capsule& c : list.tool_at_proxy) draw_capsule(c, proxy_rgba);
    if (!show.device || list.tool_at_device.empty()) return;
    // the device's pose as a translucent ghost: depth-tested, not written, so the solid tool
    // and the surface show through it
    const float ghost[4] = {device_rgba[0], device_rgba[1], device_rgba[2], 0.3f};
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    glDepthMask(GL_FALSE);
    for (const Capsule& c : list.tool_at_device) draw_capsule(c, ghost);
    glDepthMask(GL_TRUE);
    glDisable(GL_BLEND);
}

void Renderer::draw_teaching_marks(const DrawList& list) {
    static constexpr float kGoal[4] = {0.80f, 0.10f, 0.65f, 1.0f};
    static constexpr float kNormal[4] = {0.10f, 0.62f, 0.25f, 1.0f};
    static constexpr float kDrop[4] = {0.35f, 0.35f, 0.38f, 1.0f};
    const ShowFlags& show = list.show;
    if (show.goals) {
        draw_segments(list.goal_links, kGoal);
        for (const F3& g : list.goals) draw_sphere(g, 0.3f * list.marker_m, kGoal);
    }
    if (show.normal && list.has_contact_normal) {
        const Eigen::Vector3f n(list.contact_normal[0], list.contact_normal[1], list.contact_normal[2]);
        draw_arrow(list.contact_point_m, n * list.normal_length_m, 0.18f * list.marker_m, kNormal);
    }
    if (show.ground && list.has_ground && list.has_proxy && list.proxy_m[1] > list.ground_y_m) {
        const F3 foot{list.proxy_m[0], list.ground_y_m, list.proxy_m[2]};
        draw_segments({{list.proxy_m, foot}}, kDrop);
        draw_sphere(foot, 0.35f * list.marker_m, kDrop);
    }
}

void Renderer::draw_segments(const std::vector<Segment>& segments, const float rgba[4]) {
    if (segments.empty()) return;
    glUseProgram(line_program_);
    set_color(line_color_, rgba);
    glBindVertexArray(line_vao_);
    glBindBuffer(GL_ARRAY_BUFFER, line_vbo_);
    // Segment is two F3s: six packed floats
    static_assert(sizeof(Segment) == 6 * sizeof(float));
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(segments.size() * sizeof(Segment)), segments.data(),
                 GL_STREAM_DRAW);
    glDrawArrays(GL_LINES, 0, static_cast<GLsizei>(2 * segments.size()));
    glUseProgram(lit_program_);
}

void Renderer::clear(int width_px, int height_px) {
    glDisable(GL_SCISSOR_TEST);
    glViewport(0, 0, width_px, height_px);
    glClearColor(kBackground[0], kBackground[1], kBackground[2], 1.0f);
    glClearDepth(1.0);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
}

void Renderer::draw(const DrawList& list, const OrbitCamera& camera_in, int x_px, int y_px, int width_px,
                    int height_px) {
    OrbitCamera camera = camera_in;
    camera.aspect = static_cast<float>(width_px) / static_cast<float>(std::max(height_px, 1));
    const Eigen::Matrix4f vp = camera.projection() * camera.view();
    const Eigen::Vector3f eye = camera.eye();

    // the viewport only: two views share a framebuffer in the compare view
    glEnable(GL_SCISSOR_TEST);
    glScissor(x_px, y_px, width_px, height_px);
    glClearColor(kBackground[0], kBackground[1], kBackground[2], 1.0f);
    glClearDepth(1.0);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glDisable(GL_SCISSOR_TEST);
    glViewport(x_px, y_px, width_px, height_px);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
    glDisable(GL_BLEND);
    glDisable(GL_CULL_FACE);

    glUseProgram(line_program_);
    glUniformMatrix4fv(line_view_projection_, 1, GL_FALSE, vp.data());
    glUseProgram(colored_program_);
    glUniformMatrix4fv(colored_view_projection_, 1, GL_FALSE, vp.data());
    glUniform3f(colored_eye_, eye.x(), eye.y(), eye.z());
    glUseProgram(lit_program_);
    glUniformMatrix4fv(lit_view_projection_, 1, GL_FALSE, vp.data());
    glUniform3f(lit_eye_, eye.x(), eye.y(), eye.z());

    const ShowFlags& show = list.show;
    const bool see_inside = show.particles || show.groups || show.goals;
    if (show.ground) {
        ground_->draw(list, vp.data());
        glUseProgram(lit_program_);
    }
    static constexpr float kSurface[4] = {0.86f, 0.62f, 0.45f, 1.0f};
    static constexpr float kSurfaceSeeThrough[4] = {0.86f, 0.62f, 0.45f, 0.32f};
    static constexpr float kParticle[4] = {0.30f, 0.50f, 0.90f, 1.0f};
    static constexpr float kGroup[4] = {0.05f, 0.45f, 0.20f, 1.0f};
    static constexpr float kString[4] = {0.15f, 0.15f, 0.15f, 1.0f};
    static constexpr float kProxyFree[4] = {0.95f, 0.80f, 0.15f, 1.0f};
    static constexpr float kProxyContact[4] = {0.95f, 0.30f, 0.10f, 1.0f};
    static constexpr float kDevice[4] = {0.75f, 0.10f, 0.55f, 1.0f};
    static constexpr float kForce[4] = {0.10f, 0.60f, 0.85f, 1.0f};

    if (show.surface && !see_inside && !list.surface_triangles.empty()) draw_surface(list, kSurface);

    if (show.particles)
        for (const Ellipsoid& e : list.particles) {
            Eigen::Matrix3f r;
            for (int k = 0; k < 9; ++k) r.data()[k] = e.rotation[static_cast<std::size_t>(k)];
            const Eigen::Vector3f radii(std::max(e.radii_m[0], 1e-7f), std::max(e.radii_m[1], 1e-7f),
                                        std::max(e.radii_m[2], 1e-7f));
            Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
            m.topLeftCorner<3, 3>() = r * radii.asDiagonal();
            m.block<3, 1>(0, 3) = Eigen::Vector3f(e.center_m[0], e.center_m[1], e.center_m[2]);
            // normals transform by the inverse transpose of R S: R S^-1
            const Eigen::Matrix3f nm = r * radii.cwiseInverse().asDiagonal();
            draw_lit(sphere_, m, nm, kParticle);
        }
    if (show.groups) draw_segments(list.group_links, kGroup);
    if (show.strings) draw_segments(list.strings, kString);
    const float* proxy_rgba = list.contact ? kProxyContact : kProxyFree;
    const bool tool = !list.tool_at_proxy.empty();  // a 6-DOF tool is drawn instead of the proxy sphere
    if (show.proxy && list.has_proxy && !tool) draw_sphere(list.proxy_m, list.proxy_radius_m, proxy_rgba);
    if (show.device && list.has_device) draw_sphere(list.device_m, 0.7f * list.marker_m, kDevice);
    if (show.force && list.has_proxy) {
        const Eigen::Vector3f f(list.force_N[0], list.force_N[1], list.force_N[2]);
        if (f.norm() * list.force_scale_m_per_N > 0.5f * list.marker_m)
            draw_arrow(list.proxy_m, f * list.force_scale_m_per_N, 0.25f * list.marker_m, kForce);
    }
    draw_teaching_marks(list);

    // The proxy's true radius (1 mm on the bunny) is about a pixel: a translucent shell of at
    // least kProxyShellMarkers * marker_m and kProxyShellPx pixels (in the camera plane through
    // the target) around it keeps it visible. Depth-tested against the surface and drawn
    // without writing depth, so in contact only the cap outside the surface shows, sitting in
    // the dent (its colour says contact), and the device point inside still shows when free.
    static constexpr float kProxyShellMarkers = 0.9f;  // radius in marker sizes (device point: 0.7)
    static constexpr float kProxyShellPx = 6.0f;       // minimum on-screen radius (pixels)
    const float shell_m = std::max(kProxyShellMarkers * list.marker_m,
                                   kProxyShellPx * camera.metres_per_pixel(static_cast<float>(height_px)));
    if (show.proxy && list.has_proxy && !tool && list.proxy_radius_m < shell_m) {
        const float shell[4] = {proxy_rgba[0], proxy_rgba[1], proxy_rgba[2], 0.55f};
        glEnable(GL_BLEND);
        glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
        glDepthMask(GL_FALSE);
        draw_sphere(list.proxy_m, shell_m, shell);
        glDepthMask(GL_TRUE);
        glDisable(GL_BLEND);
    }

    if (tool) draw_tool(list, proxy_rgba, kDevice);

    // the spring over everything, after the surface and the proxy: its coil a few pixels
    // wide whatever the zoom
    if (show.spring && list.has_proxy && list.has_device)
        draw_spring(list, std::max(0.5f * list.marker_m, 4.0f * camera.metres_per_pixel(static_cast<float>(height_px))),
                    list.spring_rgba, kDevice);

    if (show.surface && see_inside && !list.surface_triangles.empty()) {
        // translucent last, without writing depth, so what is inside shows through
        glEnable(GL_BLEND);
        glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
        glDepthMask(GL_FALSE);
        glEnable(GL_CULL_FACE);
        glCullFace(GL_BACK);
        draw_surface(list, kSurfaceSeeThrough);
        glDisable(GL_CULL_FACE);
        glDepthMask(GL_TRUE);
        glDisable(GL_BLEND);
    }
    glBindVertexArray(0);
    glUseProgram(0);
}

}  // namespace oph::render
