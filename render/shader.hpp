// Shader programs from GLSL source (a current GL 3.3 core context needed).
#pragma once

namespace oph::render {

/// The program of these two stages; std::runtime_error naming `name` and the compiler's or
/// linker's log when a stage does not build.
unsigned link_program(const char* vertex, const char* fragment, const char* name);

}  // namespace oph::render
