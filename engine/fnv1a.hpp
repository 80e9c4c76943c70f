// FNV-1a, 64 bits (Fowler, Noll, Vo): a fast, fixed, portable hash of bytes, for seeds and
// file fingerprints (not for security). Feed a long input in pieces by passing the last
// result as `h`.
#pragma once

#include <cstdint>
#include <string_view>

namespace oph {

inline constexpr std::uint64_t kFnv1aOffsetBasis = 14695981039346656037ull;
inline constexpr std::uint64_t kFnv1aPrime = 1099511628211ull;

constexpr std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t h = kFnv1aOffsetBasis) {
    for (const char c : bytes) {
        h ^= static_cast<unsigned char>(c);
        h *= kFnv1aPrime;
    }
    return h;
}

}  // namespace oph
