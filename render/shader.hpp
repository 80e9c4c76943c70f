// Shader programs from GLSL source (a current GL 3.3 core context needed).
#pragma once

namespace oph::render {

/// A flat program: positions (location 0) by `u_view_projection`, every fragment `u_color`
/// (the renderer's lines, the ground's footprint).
extern const char* const kFlatVertex;
extern const char* const kFlatFragment;

/// The program of these two stages; std::runtime_error naming `name` and the compiler's or
/// linker's log when a stage does not build.
unsigned link_program(const char* vertex, const char* fragment, const char* name);

}  // namespace oph::render
