#include "app/trials/seeded_rng.hpp"

#include <limits>
#include <stdexcept>

#include "engine/fnv1a.hpp"

namespace oph::trials {

std::uint64_t session_seed(const std::string& study, const std::string& participant, int session) {
    return fnv1a64(study + "/" + participant + "/" + std::to_string(session));
}

std::uint64_t SeededRng::below(std::uint64_t n) {
    if (n == 0) throw std::invalid_argument("SeededRng::below(0)");
    // the largest multiple of n that fits: draws at or above it are redrawn
    const std::uint64_t limit = std::numeric_limits<std::uint64_t>::max() - std::numeric_limits<std::uint64_t>::max() % n;
    for (;;) {
        const std::uint64_t x = engine_();
        if (x < limit) return x % n;
    }
}

double SeededRng::unit() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

}  // namespace oph::trials
