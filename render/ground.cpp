#include "render/ground.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "render/gl.hpp"
#include "render/shader.hpp"

namespace oph::render {

namespace {

const char* kGroundVertex = R"(#version 330 core
layout(location = 0) in vec3 a_position;
uniform mat4 u_view_projection;
uniform mat4 u_light_vp;
out vec3 v_world;
out vec3 v_light;  // the shadow map's coordinates in [0, 1]
void main() {
    v_world = a_position;
    v_light = (u_light_vp * vec4(a_position, 1.0)).xyz * 0.5 + 0.5;
    gl_Position = u_view_projection * vec4(a_position, 1.0);
}
)";

// the map holds the object's footprint seen from above (1 where surface is above, 0 where
// none), with its mipmaps: a level L is the footprint averaged over 2^L texels, a soft blur
const char* kGroundFragment = R"(#version 330 core
in vec3 v_world;
in vec3 v_light;
uniform sampler2D u_map;
uniform float u_soft_lod;  // the level whose texels are the shadow's reach
uniform float u_grid;
uniform vec3 u_center;
uniform float u_half;
out vec4 o_color;
void main() {
    // a dark core close to the footprint under a wide, faint skirt
    float core = textureLod(u_map, v_light.xy, u_soft_lod - 1.0).r;
    float skirt = textureLod(u_map, v_light.xy, u_soft_lod + 0.5).r;
    float lit = (1.0 - 0.6 * smoothstep(0.0, 0.5, core)) * (1.0 - 0.45 * smoothstep(0.0, 0.35, skirt));
    // grid lines about a pixel wide whatever the distance
    vec2 g = abs(fract(v_world.xz / u_grid - 0.5) - 0.5) / fwidth(v_world.xz / u_grid);
    float line = 1.0 - min(min(g.x, g.y), 1.0);
    vec3 base = mix(vec3(0.84, 0.85, 0.87), vec3(0.66, 0.67, 0.70), line);
    vec2 off = abs(v_world.xz - u_center.xz);
    float edge = 1.0 - smoothstep(0.6 * u_half, u_half, max(off.x, off.y));
    o_color = vec4(base * lit, edge);
}
)";

// The shadow's light: nearly overhead, leaning as the shading's key light does (renderer.cpp's
// kShade, (0.35, 1, 0.45)) but a third as far, so the shadow lies about the object's foot
// where the default camera sees it, a little away from the key light.
constexpr float kLightX = 0.12f, kLightZ = 0.16f;  // per unit of height (y = 1)

// Column-major: an oblique projection along that light onto the ground plane y = y0 over
// x, z in c ± half (a point at height t above the ground lands t (kLightX, kLightZ) away
// from its foot), depth 0 at y = top to 1 at y = top - range.
void light_view_projection(float cx, float cz, float half, float y0, float top, float range, float out[16]) {
    std::fill(out, out + 16, 0.0f);
    out[0] = 1.0f / half;  // clip x = (x - kLightX (y - y0) - cx) / half
    out[4] = -kLightX / half;
    out[12] = (kLightX * y0 - cx) / half;
    out[9] = 1.0f / half;  // clip y = (z - kLightZ (y - y0) - cz) / half
    out[5] = -kLightZ / half;
    out[13] = (kLightZ * y0 - cz) / half;
    out[6] = -2.0f / range;  // clip z = -1 + 2 (top - y) / range
    out[14] = -1.0f + 2.0f * top / range;
    out[15] = 1.0f;
}

}  // namespace

GroundPass::GroundPass() {
    program_ = link_program(kGroundVertex, kGroundFragment, "ground");
    view_projection_ = glGetUniformLocation(program_, "u_view_projection");
    light_vp_ = glGetUniformLocation(program_, "u_light_vp");
    map_ = glGetUniformLocation(program_, "u_map");
    soft_lod_ = glGetUniformLocation(program_, "u_soft_lod");
    grid_ = glGetUniformLocation(program_, "u_grid");
    center_ = glGetUniformLocation(program_, "u_center");
    half_ = glGetUniformLocation(program_, "u_half");
    cover_program_ = link_program(kFlatVertex, kFlatFragment, "ground footprint");
    cover_light_vp_ = glGetUniformLocation(cover_program_, "u_view_projection");
    cover_color_ = glGetUniformLocation(cover_program_, "u_color");
    for (auto [vao, vbo] : {std::pair{&vao_, &vbo_}, std::pair{&cover_vao_, &cover_vbo_}}) {
        glGenVertexArrays(1, vao);
        glBindVertexArray(*vao);
        glGenBuffers(1, vbo);
        glBindBuffer(GL_ARRAY_BUFFER, *vbo);
        glEnableVertexAttribArray(0);
        glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
    }
    glGenBuffers(1, &cover_ebo_);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, cover_ebo_);  // part of cover_vao_
    glBindVertexArray(0);

    glGenTextures(1, &footprint_);
    glBindTexture(GL_TEXTURE_2D, footprint_);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_R8, kFootprintPx, kFootprintPx, 0, GL_RED, GL_UNSIGNED_BYTE, nullptr);
    glGenerateMipmap(GL_TEXTURE_2D);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_BORDER);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_BORDER);
    const float empty[4] = {0.0f, 0.0f, 0.0f, 0.0f};  // beyond the map: nothing above
    glTexParameterfv(GL_TEXTURE_2D, GL_TEXTURE_BORDER_COLOR, empty);
    glBindTexture(GL_TEXTURE_2D, 0);
    GLint previous = 0;
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &previous);
    glGenFramebuffers(1, &fbo_);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, footprint_, 0);
    const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    glBindFramebuffer(GL_FRAMEBUFFER, static_cast<GLuint>(previous));
    if (status != GL_FRAMEBUFFER_COMPLETE)
        throw std::runtime_error("renderer: the ground's footprint framebuffer is incomplete (status " + std::to_string(status) + ")");
}

GroundPass::~GroundPass() {
    const unsigned buffers[] = {vbo_, cover_vbo_, cover_ebo_};
    glDeleteBuffers(3, buffers);
    const unsigned arrays[] = {vao_, cover_vao_};
    glDeleteVertexArrays(2, arrays);
    glDeleteFramebuffers(1, &fbo_);
    glDeleteTextures(1, &footprint_);
    glDeleteProgram(program_);
    glDeleteProgram(cover_program_);
}

void GroundPass::render_footprint(const DrawList& list, const float* light_vp) {
    GLint previous = 0, viewport[4] = {};
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &previous);
    glGetIntegerv(GL_VIEWPORT, viewport);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glViewport(0, 0, kFootprintPx, kFootprintPx);
    glDisable(GL_SCISSOR_TEST);
    glDisable(GL_DEPTH_TEST);
    glClearColor(0.0f, 0.0f, 0.0f, 0.0f);
    glClear(GL_COLOR_BUFFER_BIT);
    if (!list.surface_triangles.empty()) {
        glUseProgram(cover_program_);
        glUniformMatrix4fv(cover_light_vp_, 1, GL_FALSE, light_vp);
        glUniform4f(cover_color_, 1.0f, 1.0f, 1.0f, 1.0f);  // covered
        glBindVertexArray(cover_vao_);
        glBindBuffer(GL_ARRAY_BUFFER, cover_vbo_);
        glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(list.surface_positions_m.size() * sizeof(float)),
                     list.surface_positions_m.data(), GL_STREAM_DRAW);
        glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(list.surface_triangles.size() * sizeof(std::uint32_t)),
                     list.surface_triangles.data(), GL_STREAM_DRAW);
        glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(list.surface_triangles.size()), GL_UNSIGNED_INT, nullptr);
    }
    glBindTexture(GL_TEXTURE_2D, footprint_);
    glGenerateMipmap(GL_TEXTURE_2D);
    glBindTexture(GL_TEXTURE_2D, 0);
    glEnable(GL_DEPTH_TEST);
    glBindFramebuffer(GL_FRAMEBUFFER, static_cast<GLuint>(previous));
    glViewport(viewport[0], viewport[1], viewport[2], viewport[3]);
}

void GroundPass::draw(const DrawList& list, const float* view_projection) {
    if (!list.has_ground) return;
    const float cx = list.ground_center_m[0], cz = list.ground_center_m[2], y = list.ground_y_m, h = list.ground_half_m;
    const float range = 2.0f * h;  // the map sees the ground up to 2 half sides above it
    float light_vp[16];
    light_view_projection(cx, cz, h, y, y + range, range, light_vp);
    render_footprint(list, light_vp);

    const float quad[18] = {cx - h, y, cz - h, cx + h, y, cz - h, cx + h, y, cz + h,
                            cx - h, y, cz - h, cx + h, y, cz + h, cx - h, y, cz + h};
    // the skirt's reach: kSoftReach of the half side, in the map's texels (2 h across)
    const float reach_px = kSoftReach * h / (2.0f * h) * static_cast<float>(kFootprintPx);
    glUseProgram(program_);
    glUniformMatrix4fv(view_projection_, 1, GL_FALSE, view_projection);
    glUniformMatrix4fv(light_vp_, 1, GL_FALSE, light_vp);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, footprint_);
    glUniform1i(map_, 0);
    glUniform1f(soft_lod_, std::log2(std::max(reach_px, 1.0f)));
    glUniform1f(grid_, std::max(list.ground_grid_m, 1e-6f));
    glUniform3f(center_, cx, y, cz);
    glUniform1f(half_, h);
    glBindVertexArray(vao_);
    glBindBuffer(GL_ARRAY_BUFFER, vbo_);
    glBufferData(GL_ARRAY_BUFFER, sizeof quad, quad, GL_STREAM_DRAW);
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    glDepthMask(GL_FALSE);  // the fading edge must not hide what lies beyond it
    glDrawArrays(GL_TRIANGLES, 0, 6);
    glDepthMask(GL_TRUE);
    glDisable(GL_BLEND);
    glBindTexture(GL_TEXTURE_2D, 0);
    glBindVertexArray(0);
}

}  // namespace oph::render
