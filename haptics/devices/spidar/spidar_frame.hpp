// SPIDAR-G6 frame geometry as data (method.md section 7): eight motors at the corners of a
// box frame, each winding one string to an attachment point on the grip. The shipped frames
// are assets/spidar/X3.toml, X4.toml and X5.toml; a user adds one by writing a file of the
// same form (docs/spidar.md lists the keys).
//
// Coordinates: the frame's own, origin at its centre (where calibration puts the grip), y up,
// metres. Grip points are in the grip's body frame (origin at the grip centre).
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "engine/math.hpp"
#include "engine/mesh.hpp"

namespace oph::haptics {

inline constexpr int kSpidarMotors = 8;

/// One motor, its encoder and its string.
struct SpidarMotor {
    Vec3 position_m = Vec3::Zero();    ///< m_i: where the string leaves the frame (frame coords)
    Vec3 grip_point_m = Vec3::Zero();  ///< a_i: where it is tied to the grip (grip coords)
    /// Signed string length per encoder count (m/count): the length grows by this much for
    /// every count the encoder adds (X5R: negative on even motors, spidar-uart.md section 6).
    double metres_per_count = 0.0;
    /// Signed command per newton of tension (V/N): volts = tension x this (X5R: positive on
    /// even motors, negative on odd).
    double volts_per_newton = 0.0;
};

struct SpidarFrame {
    std::string name;
    std::string description;
    std::string source_path;           ///< the file it came from
    std::array<SpidarMotor, kSpidarMotors> motors;
    double tension_min_N = 0.3;        ///< every string is kept at least this taut (N)
    double tension_max_N = 6.0;        ///< and never pulled harder (N)
    double volt_limit_V = 1e9;         ///< |command| per motor never exceeds this (V)

    /// The box spanned by the motor positions (frame coords, m).
    Aabb box_m() const;
    /// The largest |command| motor i may receive (V): min(volt_limit, t_max |V/N|).
    double max_volts(int motor) const;
};

/// validate() refuses a motor position or grip point farther than this from the frame centre
/// along any axis (m): a SPIDAR-G6 frame is well under a metre, and the string lengths and
/// the structure matrix must stay finite.
inline constexpr double kMaxFrameCoordinate_m = 10.0;
/// validate() refuses a grip whose points all lie closer than this to its centre (m).
inline constexpr double kMinGripRadius_m = 1e-3;
/// and a structure matrix at the centre (torque rows / grip radius) whose smallest singular
/// value is below this fraction of its largest (rank < 6).
inline constexpr double kMinRelativeSingularValue = 1e-6;

/// Empty when the frame is usable, else what is wrong (naming the motor and field): bad
/// numbers, a grip point outside the motors' box, a grip with no size, or a structure matrix
/// of rank < 6 at the centre pose.
std::string validate(const SpidarFrame& frame);

/// Reads a frame file. Throws SceneError "FILE:LINE: key = value: problem" for a missing
/// file, bad TOML, an unknown key, a missing or out-of-range value, or a frame validate()
/// rejects.
SpidarFrame load_spidar_frame_file(const std::string& path);

/// The same for frame text held in memory; `path` names it in messages (no file is opened).
SpidarFrame load_spidar_frame_text(std::string_view text, const std::string& path);

/// Names of the frames shipped in assets/spidar/ (file stems), sorted.
std::vector<std::string> shipped_spidar_frames();

/// A shipped frame by name ("X5"), or any frame file by path (containing '/' or ending in
/// .toml). Throws SceneError listing the shipped names for an unknown one.
SpidarFrame find_spidar_frame(const std::string& name_or_path);

}  // namespace oph::haptics
