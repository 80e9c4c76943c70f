// The study's randomness: every random decision of a session (trial order, interval order)
// comes from one generator seeded from (study, participant, session), so the same three
// always give the same plan on every machine. std::mt19937_64's output is fixed by the C++
// standard; std::shuffle and std::uniform_int_distribution are not, so the draws below are
// our own: Fisher-Yates with unbiased bounded integers by rejection.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace oph::trials {

/// FNV-1a 64 of "study/participant/session": the session's seed.
std::uint64_t session_seed(const std::string& study, const std::string& participant, int session);

class SeededRng {
public:
    explicit SeededRng(std::uint64_t seed) : engine_(seed) {}
    /// Uniform in [0, n), n >= 1, without modulo bias.
    std::uint64_t below(std::uint64_t n);
    /// Uniform in [0, 1) from 53 bits.
    double unit();
    /// Fisher-Yates: every permutation equally likely.
    template <class T>
    void shuffle(std::vector<T>& v) {
        for (std::size_t i = v.size(); i > 1; --i) {
            const std::size_t j = static_cast<std::size_t>(below(i));
            std::swap(v[i - 1], v[j]);
        }
    }

private:
    std::mt19937_64 engine_;
};

}  // namespace oph::trials
