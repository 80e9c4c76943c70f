// libFuzzer entry point for the haptic scene reader (load_haptic_scene_text).
// The body, and the contract it checks, is oph::fuzz::check_scene (fuzz/fuzz_checks.hpp).
#include "fuzz/fuzz_checks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    return oph::fuzz::fuzz_one("scene", oph::fuzz::check_scene, data, size);
}
