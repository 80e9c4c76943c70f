// The SPIDAR-G6 motor-board UART protocol (shared/docs/spidar-uart.md): header bytes, command
// ids, the board models, the B5M packet lengths, and the little-endian field codecs. Shared by
// the Linux driver (spidar_uart) and the board emulator (spidar_board_emulator), so both sides
// read the same numbers from one place.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>

namespace oph::haptics::uart {

/// Command ids, bits 3..7 of a header byte (spidar-uart.md section 2).
enum Command : std::uint8_t {
    kNone = 0,
    kBoardInfo = 1,
    kSetCmdLen = 2,
    kAll = 3,
    kSensor = 4,
    kDirect = 5,
    kCurrent = 6,
    kInterpolate = 7,
    kForceControl = 8,
    kSetParam = 9,
    kResetSensor = 10,
    kGetParam = 11,
};
inline constexpr int kCommandCount = 12;  ///< CI_NCOMMAND
inline constexpr int kMaxBoards = 8;      ///< ids 0..7 (3 bits)

/// Header byte: (commandId << 3) | boardId.
constexpr std::uint8_t header(int command, int board_id) {
    return static_cast<std::uint8_t>((command << 3) | (board_id & 7));
}
constexpr int header_board(std::uint8_t h) { return h & 7; }
constexpr int header_command(std::uint8_t h) { return h >> 3; }
/// Between packets a board skips 0x00 and every byte >= 0x60 (command id >= 12).
constexpr bool may_start_packet(std::uint8_t b) { return b != 0 && b < 0x60; }

/// Packet lengths in bytes, header included, indexed by command id.
using LengthTable = std::array<std::uint8_t, kCommandCount>;
/// B5M (model 7), checked by compiling the firmware's headers (spidar-uart.md section 2).
inline constexpr LengthTable kB5mCommandLength = {1, 1, 13, 85, 1, 33, 17, 20, 84, 34, 3, 2};
inline constexpr LengthTable kB5mReplyLength = {0, 7, 0, 45, 25, 33, 41, 20, 20, 0, 0, 34};

inline constexpr int kBoardInfoReplyLength = 7;  ///< header + model, nTarget, nMotor, nCurrent, nForce, nTouch
inline constexpr int kB5mModel = 7;
inline constexpr int kB5mMotors = 8;
inline constexpr int kB5mForces = 4;

/// One board model as the host knows it (spidar-uart.md section 4). Channel counts are the
/// host's table, not the board's reply: a B5M reports nCurrent = 0 but drives 8 D/A outputs.
struct BoardModel {
    int model = 0;
    const char* name = "";
    int motors = 0;    ///< encoder counters
    int currents = 0;  ///< D/A (PWM) outputs
    int forces = 0;    ///< A/D inputs
    /// Whether this driver has verified packet lengths for the model (B5M only).
    bool lengths_known = false;
};

inline constexpr std::array<BoardModel, 7> kBoardModels = {{
    {1, "B1M", 4, 0, 0, false},
    {2, "B1F", 3, 0, 2, false},
    {3, "B2M", 4, 0, 0, false},
    {4, "B2F", 3, 0, 2, false},
    {5, "B3M", 4, 4, 0, false},
    {6, "B3F", 3, 3, 2, false},
    {7, "B5M", 8, 8, 4, true},
}};

/// The host's entry for a model number, or nullptr for a model it does not know.
constexpr const BoardModel* find_model(int model) {
    for (const BoardModel& m : kBoardModels)
        if (m.model == model) return &m;
    return nullptr;
}

/// Zeros the host sends after a command so the reply ends before the next header on the
/// shared open-drain return line: max(5, replyLen - cmdLen + 20) (44 for a B5M CURRENT).
constexpr int padding_after(int command_length, int reply_length) {
    return std::max(5, reply_length - command_length + 20);
}

/// Enumeration probe: 40 zeros, the BOARD_INFO header, 26 zeros (spidar-uart.md section 3).
inline constexpr int kProbeLeadingZeros = 40;
inline constexpr int kProbeTrailingZeros = 26;
/// Zeros after the back-to-back SET_CMDLEN packets.
inline constexpr int kNegotiationTrailingZeros = 5;

/// Volts -> SDEC duty digits: the host scale is 4096 digits per 3.3 V; the board saturates
/// at 1024 (100 % duty, 10 fraction bits), so the driver clamps there, not at 4095.
inline constexpr double kDigitsPerVolt = 4096.0 / 3.3;
inline constexpr int kMaxCurrentDigits = 1024;

/// CI_CURRENT reply field offsets for a B5M (bytes, after the 1-byte header).
inline constexpr int kCurrentReplyPosOffset = 1;   ///< int16 pos[8]
inline constexpr int kCurrentReplyVelOffset = 17;  ///< int16 vel[8]
inline constexpr int kCurrentReplyForceOffset = 33;  ///< int16 force[4]

/// SET_PARAM for the encoder flags (spidar-uart.md section 4, as PCController sends it):
/// byte 1 = 7 (the parameter type), bytes 2..5 = uint32 little-endian mask of the motors
/// counted from quadrature encoders (bit i = motor i); the rest of the 34 bytes are 0.
inline constexpr std::uint8_t kParamEncoderFlags = 7;

inline void put_u32(std::uint8_t* p, std::uint32_t v) {
    for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline std::uint32_t get_u32(const std::uint8_t* p) {
    return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
           (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

inline void put_i16(std::uint8_t* p, std::int16_t v) {
    const auto u = static_cast<std::uint16_t>(v);
    p[0] = static_cast<std::uint8_t>(u & 0xFF);
    p[1] = static_cast<std::uint8_t>(u >> 8);
}
inline std::int16_t get_i16(const std::uint8_t* p) {
    return static_cast<std::int16_t>(static_cast<std::uint16_t>(p[0] | (p[1] << 8)));
}

}  // namespace oph::haptics::uart
