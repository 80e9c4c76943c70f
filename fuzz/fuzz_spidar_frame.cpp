// libFuzzer entry point for the SPIDAR-G6 frame reader (load_spidar_frame_text).
// The body, and the contract it checks, is oph::fuzz::check_spidar_frame (fuzz/fuzz_checks.hpp).
#include "fuzz/fuzz_checks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    return oph::fuzz::fuzz_one("spidar_frame", oph::fuzz::check_spidar_frame, data, size);
}
