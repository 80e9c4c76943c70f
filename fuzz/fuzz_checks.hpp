// The bodies of the fuzz targets (docs/fuzzing.md): one check per reader of outside input.
// Each takes the raw bytes of one input and returns "" when the reader kept its contract,
// else what it broke. The contract of every reader: it returns a valid result (every number
// finite, sizes consistent, the reader's own invariants) or throws its documented error type,
// naming the input; any other exception, a crash, undefined behaviour or a hang is a finding.
// The same functions run under libFuzzer (fuzz/fuzz_<name>.cpp, built with OPH_FUZZ=ON) and
// over every committed corpus file in the normal test suite (Fuzz.CorpusReplays).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace oph::fuzz {

using Bytes = std::span<const std::uint8_t>;
using Check = std::string (*)(Bytes input);

/// A scene file as TOML text, read as a haptic program reads it (load_haptic_scene_text:
/// the engine's tables and [coupling], [device], [record]). Named as a file in
/// assets/scenes/, so its meshes, trajectories and frames are found beside the shipped ones.
/// Contract: a HapticScene whose every object has a valid surface and finite, in-range
/// settings, or SceneError naming the file.
std::string check_scene(Bytes input);

/// A mesh file's bytes (OBJ; PLY when they start with "ply"; OFF when the first word ends in
/// "OFF"), read by load_mesh_from_memory. Contract: a welded triangle mesh (mesh_problem()
/// empty, every index below the vertex count, every vertex used, unit or (0, 1, 0) normals,
/// counts that add up), or MeshError naming the mesh.
std::string check_mesh(Bytes input);

/// A trajectory CSV file (parse_trajectory_csv). Contract: at least two rows of finite
/// values at strictly increasing times, whose samples and TrajectoryDevice readings are
/// finite, or std::runtime_error naming the file.
std::string check_trajectory(Bytes input);

/// A SPIDAR-G6 frame file (load_spidar_frame_text). Contract: a frame validate() accepts,
/// with finite string lengths, structure matrix and voltage limits at the centre pose and a
/// finite pose solve there, or SceneError naming the file.
std::string check_spidar_frame(Bytes input);

/// Bytes on the boards' return line, as the UART driver reads them. The first byte picks the
/// boards (bit i: board id i; none: id 0), the second the speed bound (max_count_step, one
/// of eight); then operations: 0xFF k d0..d7 feeds a well-formed reply of board k moving
/// motor m by d_m (scaled to the bound); 0xFE is a reconnect (starting a tick, as the
/// driver makes one); any other byte n is a chunk of the n & 0x7f bytes that follow, read at
/// once, ending the tick when bit 7 is set. Every BOARD_INFO header in the input is also
/// decoded as the probe would. Contract: never throws; after each chunk the reader keeps
/// less than a whole reply (the start of one) and has room; no count moves more than
/// the speed bound allows; a well-formed reply after a dropped partial is always taken with
/// exactly its counts.
std::string check_uart_reply(Bytes input);

struct Target {
    const char* name;  ///< fuzz/fuzz_<name>.cpp, fuzz/corpus/<name>/
    Check check;
};

/// Every target, in a fixed order.
const std::vector<Target>& targets();

/// check(input), with any exception it lets out turned into a finding ("threw TYPE: what").
std::string run_check(Check check, Bytes input);

/// For the libFuzzer entry points: runs the check and aborts with the finding, if any, on
/// stderr (libFuzzer then keeps the input as a crash reproducer).
int fuzz_one(const char* target, Check check, const std::uint8_t* data, std::size_t size);

}  // namespace oph::fuzz
