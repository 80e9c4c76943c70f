// The SIMD paths of the engine's hot kernels (engine/group_kernel.hpp): the one a process
// uses is chosen once, at start-up, from what the CPU reports (CPUID), never from the
// compiler flags of the build (which target the x86-64 baseline). Every path performs the
// same IEEE operations in the same order, lane by lane, so all give bit-identical states.
// OPH_SIMD=scalar|sse2|avx2|avx512 forces one (tests, comparisons).
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace oph {

enum class SimdPath {
    Scalar,  ///< one group at a time, plain double
    Sse2,    ///< two groups in one SSE2 register (the x86-64 baseline)
    Avx2,    ///< four groups in one 256-bit register, gathers
    Avx512,  ///< eight groups in one 512-bit register (AVX-512 F, DQ, VL)
};

/// Every path, narrowest first.
inline constexpr SimdPath kSimdPaths[] = {SimdPath::Scalar, SimdPath::Sse2, SimdPath::Avx2, SimdPath::Avx512};

/// "scalar", "sse2", "avx2", "avx512".
const char* simd_path_name(SimdPath path);
/// The path a name gives, or nothing.
std::optional<SimdPath> parse_simd_path(std::string_view name);
/// This build compiled the path and this CPU can run it.
bool simd_path_supported(SimdPath path);
/// The widest supported path.
SimdPath widest_simd_path();

/// The path a Workspace takes unless told otherwise: OPH_SIMD's, when it names a supported
/// path, else the widest. Read once per process.
SimdPath default_simd_path();
/// Empty, or why OPH_SIMD cannot be followed ("OPH_SIMD = 'avx512': this CPU or build cannot
/// run it (supported: scalar, sse2, avx2)"). op-haptics-cli and op-haptics print it and stop at
/// start-up; elsewhere default_simd_path() prints it once as a warning and takes the widest.
std::string simd_env_problem();
/// The same check of a given value (nullptr: unset).
std::string simd_env_problem_of(const char* value);

}  // namespace oph
