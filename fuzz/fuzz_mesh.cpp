// libFuzzer entry point for the mesh loader (load_mesh_from_memory: OBJ, PLY, OFF).
// The body, and the contract it checks, is oph::fuzz::check_mesh (fuzz/fuzz_checks.hpp).
#include "fuzz/fuzz_checks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    return oph::fuzz::fuzz_one("mesh", oph::fuzz::check_mesh, data, size);
}
