#include "engine/simd_path.hpp"

#include <cstdio>
#include <cstdlib>

#include "engine/group_kernel.hpp"

namespace oph {

namespace {

bool cpu_has(SimdPath path) {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_cpu_init();
    switch (path) {
        case SimdPath::Scalar: return true;
        case SimdPath::Sse2: return __builtin_cpu_supports("sse2");
        case SimdPath::Avx2: return __builtin_cpu_supports("avx2");
        case SimdPath::Avx512:
            // (-mavx512f implies AVX2 code too; a virtual machine may mask one without the other)
            return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
                   __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx2");
    }
    return false;
#else
    return path == SimdPath::Scalar;
#endif
}

std::string supported_list() {
    std::string s;
    for (SimdPath p : kSimdPaths)
        if (simd_path_supported(p)) s += (s.empty() ? "" : ", ") + std::string(simd_path_name(p));
    return s;
}

}  // namespace

const char* simd_path_name(SimdPath path) {
    switch (path) {
        case SimdPath::Scalar: return "scalar";
        case SimdPath::Sse2: return "sse2";
        case SimdPath::Avx2: return "avx2";
        case SimdPath::Avx512: return "avx512";
    }
    return "?";
}

std::optional<SimdPath> parse_simd_path(std::string_view name) {
    for (SimdPath p : kSimdPaths)
        if (name == simd_path_name(p)) return p;
    return std::nullopt;
}

bool simd_path_supported(SimdPath path) { return group_kernel(path).solve != nullptr && cpu_has(path); }

SimdPath widest_simd_path() {
    SimdPath widest = SimdPath::Scalar;
    for (SimdPath p : kSimdPaths)
        if (simd_path_supported(p)) widest = p;
    return widest;
}

std::string simd_env_problem_of(const char* value) {
    if (value == nullptr || *value == '\0') return {};
    const std::optional<SimdPath> p = parse_simd_path(value);
    const std::string head = "OPH_SIMD = '" + std::string(value) + "': ";
    if (!p) return head + "not a path (scalar, sse2, avx2, avx512)";
    if (!simd_path_supported(*p))
        return head + "this CPU or build cannot run it (supported: " + supported_list() + ")";
    return {};
}

std::string simd_env_problem() { return simd_env_problem_of(std::getenv("OPH_SIMD")); }

SimdPath default_simd_path() {
    static const SimdPath path = [] {
        const char* v = std::getenv("OPH_SIMD");
        if (const std::string problem = simd_env_problem_of(v); !problem.empty()) {
            // the programs stop on it at start-up; anything else (a test or benchmark binary)
            // says once, at its first step, that it runs another path than the one named
            std::fprintf(stderr, "warning: %s; using %s\n", problem.c_str(), simd_path_name(widest_simd_path()));
            return widest_simd_path();
        }
        if (v != nullptr && *v != '\0') return *parse_simd_path(v);
        return widest_simd_path();
    }();
    return path;
}

}  // namespace oph
