// libFuzzer entry point for the trajectory CSV reader (parse_trajectory_csv).
// The body, and the contract it checks, is oph::fuzz::check_trajectory (fuzz/fuzz_checks.hpp).
#include "fuzz/fuzz_checks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    return oph::fuzz::fuzz_one("trajectory", oph::fuzz::check_trajectory, data, size);
}
